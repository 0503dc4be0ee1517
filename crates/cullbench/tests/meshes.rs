//! `cullbench stats` on small meshes with known answers, the committed stand-ins against their
//! manifest and the paper's figures, and the generator's determinism.

mod common;
use common::*;

use serde_json::Value;

fn stats_json(files: &[&str]) -> Vec<Value> {
    let o = bin().arg("stats").args(files).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice::<Vec<Value>>(&o.stdout).unwrap()
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} in {v}"))
}

#[test]
fn stats_are_exact_on_small_meshes() {
    let d = tmpdir("small");
    let w = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    // Unit cube: 8 vertices, 6 quads -> 12 triangles; longest side of each is the face diagonal.
    let cube = w(
        "cube.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
         f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n",
    );
    // Regular tetrahedron with edge sqrt(2).
    let tet = w("tet.obj", "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n");
    // A 2 x 1 quad split in two triangles.
    let quad = w("quad.obj", "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n");
    // One good triangle, one degenerate (collinear) face, one unused vertex, one duplicate position.
    let odd = w("odd.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 9 9 9\nv 0 0 0\nf 1 2 3\nf 1 2 4\n");
    let s = stats_json(&[&cube, &tet, &quad, &odd]);

    assert_eq!(s[0]["triangles"], 12);
    assert_eq!(s[0]["vertices"], 8);
    assert!((f(&s[0], "longest_side_avg") - 2f64.sqrt()).abs() < 1e-6);
    assert!((f(&s[0], "neighbors_avg") - 4.5).abs() < 1e-12);
    assert_eq!(s[0]["bbox_min"], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(s[0]["bbox_max"], serde_json::json!([1.0, 1.0, 1.0]));
    assert_eq!(s[0]["degenerate"], 0);

    assert_eq!(s[1]["triangles"], 4);
    assert!((f(&s[1], "longest_side_avg") - 8f64.sqrt()).abs() < 1e-6);
    assert!((f(&s[1], "neighbors_avg") - 3.0).abs() < 1e-12);

    assert_eq!(s[2]["triangles"], 2);
    assert!((f(&s[2], "longest_side_avg") - 5f64.sqrt()).abs() < 1e-6);
    assert!((f(&s[2], "neighbors_avg") - 1.5).abs() < 1e-12);

    // The zero-area face is dropped by the loader (and counted): one triangle is left.
    assert_eq!(s[3]["triangles"], 1);
    assert_eq!(s[3]["vertices"], 6);
    assert_eq!(s[3]["degenerate"], 1);
    assert_eq!(s[3]["unreferenced"], 2, "vertices 5 and 6 are unused");
    assert_eq!(s[3]["duplicate_positions"], 1);
    assert!((f(&s[3], "neighbors_avg") - 0.5).abs() < 1e-12);
    assert!((f(&s[3], "longest_side_avg") - 2f64.sqrt()).abs() < 1e-6);
    for key in
        ["file", "triangles", "vertices", "longest_side_avg", "neighbors_avg", "bbox_min", "bbox_max", "degenerate"]
    {
        assert!(s[0].get(key).is_some(), "key {key}");
    }
}

/// The paper's figures for each stand-in: (file, triangles, neighbors_avg, longest_side_avg).
const PAPER: [(&str, u64, f64, f64); 7] = [
    ("mesh-1344.obj", 1344, 5.9822, 48.5245),
    ("sunflower.obj", 3966, 3.48813, 27.5898),
    ("mesh-11002.obj", 11002, 5.7322, 38.6012),
    ("dolphin.obj", 1692, 5.93684, 34.0231),
    ("apel.obj", 1704, 5.89619, 24.8147),
    ("r_falke.obj", 3574, 5.75215, 54.1973),
    ("teapot.obj", 3751, 5.69484, 0.22526),
];

#[test]
fn committed_stand_ins_match_the_manifest_and_the_paper() {
    let meshes = repo().join("meshes");
    let files: Vec<String> = PAPER.iter().map(|p| meshes.join(p.0).display().to_string()).collect();
    let refs: Vec<&str> = files.iter().map(String::as_str).collect();
    let s = stats_json(&refs);
    let mut manifest = csv::Reader::from_path(meshes.join("manifest.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = manifest.records().map(Result::unwrap).collect();
    let headers = manifest.headers().unwrap().clone();
    let col = |row: &csv::StringRecord, name: &str| row[headers.iter().position(|h| h == name).unwrap()].to_string();
    assert_eq!(rows.len(), PAPER.len());
    for ((file, tris, nb, ls), st) in PAPER.iter().zip(&s) {
        assert_eq!(st["triangles"].as_u64(), Some(*tris), "{file}: triangle count must be exact");
        let n = f(st, "neighbors_avg");
        assert!((n - nb).abs() <= 0.1, "{file}: neighbors_avg {n} vs paper {nb}");
        let l = f(st, "longest_side_avg");
        assert!((l - ls).abs() <= 0.05 * ls, "{file}: longest_side_avg {l} vs paper {ls}");
        let row = rows.iter().find(|r| col(r, "file") == *file).unwrap_or_else(|| panic!("{file} not in manifest"));
        assert_eq!(col(row, "triangles").parse::<u64>().unwrap(), *tris);
        assert_eq!(col(row, "vertices").parse::<u64>().unwrap(), st["vertices"].as_u64().unwrap(), "{file}");
        // (serde_json's default float parser may be 1 ulp off; the CSV is exact.)
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(close(col(row, "neighbors_avg").parse::<f64>().unwrap(), n), "{file}");
        assert!(close(col(row, "longest_side_avg").parse::<f64>().unwrap(), l), "{file}");
        assert_eq!(st["degenerate"], 0, "{file}");
        assert_eq!(st["unreferenced"], 0, "{file}");
    }
}

#[test]
fn meshgen_reproduces_the_committed_files_byte_for_byte() {
    let (a, b) = (tmpdir("gen-a"), tmpdir("gen-b"));
    for d in [&a, &b] {
        let o = bin().args(["meshgen", "--out"]).arg(d).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let committed = repo().join("meshes");
    for name in PAPER.iter().map(|p| p.0).chain(["manifest.csv", "README.md"]) {
        let x = std::fs::read(a.join(name)).unwrap();
        assert_eq!(x, std::fs::read(b.join(name)).unwrap(), "{name}: two runs differ");
        assert!(x == std::fs::read(committed.join(name)).unwrap(), "{name}: differs from meshes/{name}; run meshgen");
    }
}

#[test]
fn generated_specs_load_wherever_a_path_does() {
    let s = stats_json(&["generated:sphere:100", "generated:sphere:3967", "generated:sphere:1_000_000"]);
    assert_eq!(s[0]["triangles"], 100);
    assert_eq!(s[1]["triangles"], 3967);
    assert_eq!(s[2]["triangles"], 1_000_000);
    let o = bin().args(["stats", "generated:sphere:50"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("generated:sphere:50"));
    let o = bin().args(["stats", "generated:cube:10"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    // And `render` takes a spec too.
    let out = tmpdir("spec").join("s.png");
    let o = bin()
        .args(["render", "--mesh", "generated:sphere:200", "--width", "16", "--height", "12", "--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["triangles"], 200);
}
