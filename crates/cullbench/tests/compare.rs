//! `cullbench compare` and `run --baseline`: equal runs compare clean; a changed counter, a
//! changed image, a slower cell (its ratio, or its time: a reference, a shared slowdown, a short
//! render) and a missing cell are each reported and exit 1; no cell reads "ok" unjudged.

mod common;
use common::*;

use std::path::Path;

fn smoke(out: &Path, baseline: Option<&Path>) -> std::process::Output {
    let exp = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/smoke.toml");
    let mut c = bin();
    c.arg("run").arg(exp).arg("--out").arg(out);
    if let Some(b) = baseline {
        c.arg("--baseline").arg(b);
    }
    c.output().unwrap()
}

fn compare(a: &Path, b: &Path, extra: &[&str]) -> (Option<i32>, String) {
    let o = bin().arg("compare").arg(a).arg(b).args(extra).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stdout).to_string())
}

/// Multiplies one cell's raw samples by `factor` (a constant-factor slowdown of that cell).
fn scale_raw(dir: &Path, mode: &str, factor: f64) {
    common::scale_raw(dir, &|m| m == mode, factor);
}

#[test]
fn raw_samples_decide_timing_verdicts_and_classes() {
    let _serial = timing_lock();
    let d = tmpdir("raw");
    let exp = d.join("five.toml");
    let mesh = repo().join("meshes/dolphin.obj");
    std::fs::write(
        &exp,
        format!(
            "meshes = [\"{}\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}, \
             {{ mode = \"angle\", angle_deg = [30] }}]\nwidth = 128\nheight = 96\nrepetitions = 5\nwarmup = 1\n",
            mesh.display()
        ),
    )
    .unwrap();
    let a = d.join("a");
    let o = bin().arg("run").arg(&exp).arg("--out").arg(&a).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // An A/A copy: nothing changed, exit 0, every cell judged.
    let same = d.join("same");
    assert!(bin().arg("merge").arg(&a).arg("--out").arg(&same).status().unwrap().success());
    let (code, out) = compare(&a, &same, &["--require-judged"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("judged 3 of 3 cells: 0 slower, 0 faster"), "{out}");
    // One cell's raw samples 3x slower: a constant-factor regression of that cell.
    let slow = d.join("slow");
    assert!(bin().arg("merge").arg(&a).arg("--out").arg(&slow).status().unwrap().success());
    scale_raw(&slow, "distance", 3.0);
    let (code, out) = compare(&a, &slow, &["--format", "json"]);
    assert_eq!(code, Some(1), "{out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let cells = v["cells"].as_array().unwrap();
    let distance = cells.iter().find(|c| c["mode"] == "distance").unwrap();
    assert_eq!(distance["verdict"], "slower", "{out}");
    assert_eq!(distance["class"], "constant-factor");
    assert!((distance["ratio"]["change_pct"].as_f64().unwrap() - 200.0).abs() < 1.0, "{out}");
    assert_eq!(distance["ratio"]["verdict"], "slower");
    let angle = cells.iter().find(|c| c["mode"] == "angle-30").unwrap();
    assert_eq!(angle["class"], "noise", "{out}");
    // --no-timing does not judge it, and says so.
    let (code, out) = compare(&a, &slow, &["--no-timing"]);
    assert_eq!(code, Some(0));
    assert!(out.contains("not judged (--no-timing)") && out.contains("judged 0 of 3 cells"), "{out}");
    let (code, _) = compare(&a, &slow, &["--no-timing", "--require-judged"]);
    assert_eq!(code, Some(1));
    // A run that kept the fastest of two passes a round measured another quantity: its times
    // are not judged against a run of one pass (the fastest of two reads faster by itself).
    let two = d.join("two-passes");
    assert!(bin().arg("merge").arg(&a).arg("--out").arg(&two).status().unwrap().success());
    let p = two.join("raw.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let (head, rows) = text.split_once('\n').unwrap();
    assert!(head.ends_with(",passes"), "{head}");
    let rows: String = rows.lines().map(|l| format!("{},2\n", l.strip_suffix(",1").unwrap())).collect();
    std::fs::write(&p, format!("{head}\n{rows}")).unwrap();
    let (code, out) = compare(&a, &two, &["--require-judged"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("timed with 1 and 2 passes a round") && out.contains("judged 0 of 3 cells"), "{out}");
}

#[test]
fn a_reference_a_shared_and_a_short_render_slowdown_exit_1() {
    let _serial = timing_lock();
    // Each of these read `ok` on 4de85c0: a reference's time was never judged, code every mode
    // shares left every ratio as it was, and renders under 10 ms were not judged at all.
    let d = tmpdir("unseen");
    let exp = d.join("t.toml");
    let mesh = repo().join("meshes/dolphin.obj");
    std::fs::write(
        &exp,
        format!(
            "meshes = [\"{}\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}, {{ mode = \"bvh\" }}]\n\
             width = 64\nheight = 48\nrepetitions = 9\nwarmup = 1\n",
            mesh.display()
        ),
    )
    .unwrap();
    let a = d.join("a");
    assert!(bin().arg("run").arg(&exp).arg("--out").arg(&a).status().unwrap().success());
    let verdict = |b: &Path, mode: &str| {
        let (code, out) = compare(&a, b, &["--format", "json"]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let c = v["cells"].as_array().unwrap().iter().find(|c| c["mode"] == mode).unwrap().clone();
        (code, c["verdict"].as_str().unwrap().to_string(), out)
    };
    // x2: a 64x48 render on this shared machine moves up to 15 % from round to round (and a
    // round beside another process's burst by 2x: a 5-round run read a shared x2 of the 5 ms
    // distance render as inconclusive in a CI rehearsal), so 9 rounds; the test asserts that these cells are judged at
    // all (tests/gate.rs and the simulations in analysis/compare/tests.rs measure how finely).
    let b = slowed_copy(&d, &a, "ref", &|m| m == "none" || m == "none-control", 2.0);
    let (code, v, out) = verdict(&b, "none");
    assert_eq!((code, v.as_str()), (Some(1), "slower"), "a reference's slowdown: {out}");
    // Its cells' ratios halved, their own times untouched: not faster, and each says why (JSON,
    // CSV and the table).
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    for mode in ["distance", "bvh"] {
        let c = json["cells"].as_array().unwrap().iter().find(|c| c["mode"] == mode).unwrap();
        assert_eq!(c["ratio"]["verdict"], "faster", "{mode}: the ratio itself halved: {out}");
        assert!(c["verdict"] != "faster" && c["verdict"] != "slower", "{mode}: {out}");
        assert!((c["reference_moved_pct"].as_f64().unwrap() - 100.0).abs() < 1e-6, "{mode}: {out}");
    }
    let (_, csv) = compare(&a, &b, &["--format", "csv"]);
    assert!(csv.lines().next().unwrap().contains("reference_moved_pct"), "{csv}");
    let (_, md) = compare(&a, &b, &[]);
    let why = ["only because its reference moved +100.0 %", "what its reference's move of +100.0 % alone gives"];
    assert!(why.iter().any(|w| md.contains(w)), "{md}");
    let b = slowed_copy(&d, &a, "shared", &|_| true, 2.0);
    for mode in ["none", "distance", "bvh"] {
        let (code, v, out) = verdict(&b, mode);
        assert_eq!((code, v.as_str()), (Some(1), "slower"), "a shared slowdown, {mode}: {out}");
    }
    let b = slowed_copy(&d, &a, "short", &|m| m == "bvh", 2.0);
    let (code, v, out) = verdict(&b, "bvh");
    assert_eq!((code, v.as_str()), (Some(1), "slower"), "a short render's slowdown: {out}");
}

#[test]
fn an_experiments_shared_change_is_printed_and_a_slower_one_exits_1() {
    let _serial = timing_lock();
    // Three meshes (a shared change needs three groups timed apart); every render 50 % slower in a
    // copy of the run, so every cell's shift is the same and the plumbing, not the noise, is tested
    // (analysis/compare/tests.rs measures what the test sees on noisy runs).
    let d = tmpdir("shared");
    let exp = d.join("t.toml");
    let meshes: Vec<String> =
        ["dolphin", "teapot", "apel"].iter().map(|m| format!("{:?}", repo().join(format!("meshes/{m}.obj")))).collect();
    std::fs::write(
        &exp,
        format!(
            "meshes = [{}]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\nwidth = 32\nheight = 24\n\
             repetitions = 3\nwarmup = 0\nmin_sample_s = 0.005\n",
            meshes.join(", ")
        ),
    )
    .unwrap();
    let a = d.join("a");
    assert!(bin().arg("run").arg(&exp).arg("--out").arg(&a).status().unwrap().success());
    let b = slowed_copy(&d, &a, "all", &|_| true, 1.5);
    let o = bin().arg("compare").arg(&a).arg(&b).args(["--format", "json"]).output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(1), "{out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let s = &v["shared"][0];
    assert_eq!(
        (s["experiment"].as_str(), s["meshes"].as_u64(), s["verdict"].as_str()),
        (Some("t"), Some(3), Some("slower"))
    );
    assert!(s["change_pct"].as_f64().is_some_and(|p| (p - 50.0).abs() < 0.01), "{s}");
    assert!(err.contains("shared change: t: +") && err.contains("over 3 meshes (6 cells): slower"), "{err}");
    let (_, md) = compare(&a, &b, &[]);
    assert!(md.contains("**Shared change**") && md.contains("- t: +"), "{md}");
}

#[test]
fn a_copy_without_renders_compares_images_by_their_digests() {
    let _serial = timing_lock();
    // results/ keeps no renders: summary.csv's image_sha256 stands in for them.
    let d = tmpdir("digests");
    let exp = d.join("t.toml");
    std::fs::write(
        &exp,
        format!(
            "meshes = [{:?}]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\nwidth = 16\nheight = 12\n\
             repetitions = 2\nwarmup = 0\nmin_sample_s = 0.001\n",
            repo().join("meshes/dolphin.obj")
        ),
    )
    .unwrap();
    let a = d.join("a");
    // From the experiment's folder: `report --renders` finds the file by the path the run recorded.
    assert!(bin().current_dir(&d).args(["run", "t.toml", "--out", "a"]).status().unwrap().success());
    let lean = |name: &str| {
        let c = d.join(name);
        assert!(bin().arg("merge").arg(&a).arg("--out").arg(&c).status().unwrap().success());
        std::fs::remove_dir_all(c.join("images")).unwrap();
        c
    };
    let digests = |dir: &Path| -> Vec<String> {
        let mut r = csv::Reader::from_path(dir.join("summary.csv")).unwrap();
        let i = r.headers().unwrap().iter().position(|h| h == "image_sha256").unwrap();
        r.records().map(|x| x.unwrap()[i].to_string()).collect()
    };
    assert!(digests(&a).iter().all(|h| h.len() == 64), "{:?}", digests(&a));
    let b = lean("b");
    let (code, out) = compare(&a, &b, &["--no-timing"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(!out.contains("IMAGE") && out.contains("| 0 |"), "{out}");
    // Another digest: the image changed.
    let set = |dir: &Path, f: &dyn Fn(usize) -> String| {
        let p = dir.join("summary.csv");
        let mut r = csv::Reader::from_path(&p).unwrap();
        let h = r.headers().unwrap().clone();
        let i = h.iter().position(|c| c == "image_sha256").unwrap();
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&h).unwrap();
        for (k, rec) in r.records().enumerate() {
            let mut v: Vec<String> = rec.unwrap().iter().map(str::to_string).collect();
            v[i] = f(k).replace('*', &v[i]);
            w.write_record(&v).unwrap();
        }
        std::fs::write(&p, w.into_inner().unwrap()).unwrap();
    };
    let c = lean("c");
    set(&c, &|k| if k == 1 { "0".repeat(64) } else { "*".into() });
    let (code, out) = compare(&a, &c, &["--no-timing"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("| dolphin | distance | IMAGE CHANGED"), "{out}");
    // A render that is not the one its digest names, against the lean copy: the PNG counts.
    let e = d.join("e");
    assert!(bin().arg("merge").arg(&a).arg("--out").arg(&e).status().unwrap().success());
    image::RgbImage::new(16, 12).save(e.join("images/dolphin__distance.png")).unwrap();
    let (code, out) = compare(&b, &e, &["--no-timing"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("IMAGE CHANGED, IMAGE AND ITS DIGEST IN SUMMARY.CSV DISAGREE"), "{out}");
    // A copy made before digests: unreadable, and the note says how to draw them again; then
    // `report --renders` does, and records the digests.
    let old = lean("old");
    set(&old, &|_| String::new());
    let (code, out) = compare(&a, &old, &["--no-timing"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("IMAGE UNREADABLE") && out.contains("report --renders"), "{out}");
    assert!(bin().current_dir(&d).args(["report", "old", "--renders"]).status().unwrap().success());
    assert_eq!(digests(&old), digests(&a));
    assert_eq!(compare(&a, &old, &["--no-timing"]).0, Some(0));
    // A digest that is not one is refused, naming the column.
    set(&old, &|_| "x; rm -rf".into());
    let o = bin().arg("compare").arg(&a).arg(&old).arg("--no-timing").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("image_sha256"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn compare_reports_each_kind_of_change() {
    let _serial = timing_lock();
    let d = tmpdir("kinds");
    let (a, b) = (d.join("a"), d.join("b"));
    assert!(smoke(&a, None).status.success());
    // A second run compared in one step: counters and images equal; wide tolerance for timing.
    let o = smoke(&b, Some(&a));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("| smoke | dolphin | distance |"), "{out}");
    assert!(!out.contains("COUNTERS CHANGED") && !out.contains("IMAGE CHANGED"), "{out}");
    let (code, out) = compare(&a, &b, &["--min-effect", "9"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("judged 4 of 4 cells") && out.contains("0 with a difference in the work"), "{out}");
    // Copies of the second run (as `merge` writes them), changed one way each below.
    let (b3, b4) = (d.join("b3"), d.join("b4"));
    for c in [&b3, &b4] {
        assert!(bin().arg("merge").arg(&b).arg("--out").arg(c).status().unwrap().success());
    }

    // A changed counter is reported with both values.
    // (`object_tests`: a total of full tests must match its parts by ray kind, or the row is corrupt.)
    edit_summary(&b, "distance", "object_tests", "12345");
    let (code, out) = compare(&a, &b, &["--min-effect", "9"]);
    assert_eq!(code, Some(1));
    assert!(out.contains("COUNTERS CHANGED") && out.contains("object_tests") && out.contains("-> 12345"), "{out}");
    let (_, out) = compare(&a, &b, &["--min-effect", "9", "--format", "csv"]);
    assert!(out.contains(",algorithmic,"), "{out}");

    // A changed image.
    let img = b3.join("images/dolphin__none.png");
    let mut i = image::open(&img).unwrap().to_rgb8();
    i.put_pixel(3, 3, image::Rgb([255, 0, 255]));
    i.save(&img).unwrap();
    let (code, out) = compare(&a, &b3, &["--min-effect", "9", "--format", "csv"]);
    assert_eq!(code, Some(1));
    assert!(out.contains("image changed"), "{out}");
    assert!(out.lines().next().unwrap().starts_with("experiment,mesh,mode,verdict,differences"), "{out}");

    // A cell missing from the new run is listed, never skipped.
    let text = std::fs::read_to_string(b4.join("summary.csv")).unwrap();
    let kept: Vec<&str> = text.lines().filter(|l| !l.contains(",angle-45,")).collect();
    std::fs::write(b4.join("summary.csv"), kept.join("\n") + "\n").unwrap();
    let (code, out) = compare(&a, &b4, &["--min-effect", "9"]);
    assert_eq!(code, Some(1));
    assert!(out.contains("| angle-45 | MISSING IN NEW, not judged"), "{out}");

    // Not a run folder: exit 2 with the path.
    let o = bin().arg("compare").arg(&a).arg(d.join("nothing")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing"));
}

/// CI's regression gate: a fresh smoke run has exactly the committed baseline's counters and
/// images (results/baseline/smoke, see its README). Timing is not judged (`--no-timing`).
#[test]
fn committed_smoke_baseline_still_holds() {
    let _serial = timing_lock();
    let d = tmpdir("baseline");
    let new = d.join("smoke");
    assert!(smoke(&new, None).status.success());
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/baseline/smoke");
    let (code, out) = compare(&base, &new, &["--no-timing"]);
    assert_eq!(code, Some(0), "the smoke run moved away from results/baseline/smoke:\n{out}");
    assert!(out.contains("times are not judged: \\--no-timing"), "{out}");
    assert!(out.contains("judged 0 of 4 cells") && out.contains("0 with a difference in the work"), "{out}");
    // And the same comparison through `run --baseline`.
    let again = d.join("again");
    let exp = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/smoke.toml");
    let o = bin()
        .arg("run")
        .arg(exp)
        .arg("--out")
        .arg(&again)
        .arg("--baseline")
        .arg(&base)
        .arg("--no-timing")
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `run --metric instructions` records each cell's count; `compare --metric instructions` judges
/// the counts: equal counts the same, an injected 1 % more (or 0.5 %) slower with exit 1, 0.05 %
/// (within the 0.1 % minimum effect) the same, a run without counts not judged.
#[test]
fn instruction_counts_are_recorded_and_a_one_percent_change_is_reported() {
    if !have_valgrind() {
        return;
    }
    let _serial = timing_lock();
    let d = tmpdir("counts");
    let exp = d.join("tiny.toml");
    std::fs::write(
        &exp,
        format!(
            "meshes = [{:?}]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\nwidth = 24\nheight = 18\n\
             repetitions = 3\nwarmup = 1\n",
            repo().join("meshes/dolphin.obj").display().to_string()
        ),
    )
    .unwrap();
    let a = d.join("a");
    let o = bin().arg("run").arg(&exp).arg("--out").arg(&a).args(["--metric", "instructions"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = read_rows(&a.join("summary.csv"));
    for r in &rows {
        let n: u64 = r["instructions"].parse().unwrap_or_else(|_| panic!("no count: {r:?}"));
        assert!(n > 100_000, "{r:?}");
    }
    assert!(!a.join("instructions").exists(), "the counted run's folder is removed");
    let count =
        |mode: &str| -> u64 { rows.iter().find(|r| r["mode"] == mode).unwrap()["instructions"].parse().unwrap() };
    let copy = |name: &str, scale: f64| {
        let c = d.join(name);
        assert!(bin().arg("merge").arg(&a).arg("--out").arg(&c).status().unwrap().success());
        let scaled = (count("distance") as f64 * scale).round() as u64;
        edit_summary(&c, "distance", "instructions", &scaled.to_string());
        c
    };
    let same = copy("same", 1.0);
    let (code, out) = compare(&a, &same, &["--metric", "instructions", "--require-judged"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("judged 2 of 2 cells: 0 slower, 0 faster"), "{out}");
    for (name, scale, verdict, exit) in [
        ("one", 1.01, "slower", 1),
        ("half", 1.005, "slower", 1),
        ("tiny", 1.0005, "same", 0),
        ("less", 0.99, "faster", 0),
    ] {
        let c = copy(name, scale);
        let (code, out) = compare(&a, &c, &["--metric", "instructions", "--format", "json"]);
        assert_eq!(code, Some(exit), "{name}: {out}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let got: Vec<(String, String)> = verdicts(&v);
        assert!(got.contains(&("distance".into(), verdict.into())), "{name}: {got:?}\n{out}");
        assert!(got.contains(&("none".into(), "same".into())), "{name}: {got:?}");
    }
    // A run without counts: its cells are not judged, and --require-judged says so.
    let plain = d.join("plain");
    assert!(bin().arg("run").arg(&exp).arg("--out").arg(&plain).status().unwrap().success());
    let (code, out) = compare(&a, &plain, &["--metric", "instructions", "--require-judged"]);
    assert_eq!(code, Some(1), "{out}");
    assert!(out.contains("no instruction count in both runs"), "{out}");
}
