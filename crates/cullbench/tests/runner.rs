//! The experiment runner end to end: the smoke experiment's outputs, resume, shards and merge,
//! and experiment-file errors.

mod common;
use common::*;

use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

type Row = HashMap<String, String>;

fn cell<'a>(rows: &'a [Row], mesh: &str, mode: &str) -> &'a Row {
    rows.iter().find(|r| r["mesh"] == mesh && r["mode"] == mode).unwrap_or_else(|| panic!("no cell {mesh} {mode}"))
}

/// The columns that must be identical between two runs of the same experiment (no timings).
const DETERMINISTIC: [&str; 17] = [
    "triangles",
    "vertices",
    "rays_total",
    "rays_primary",
    "rays_shadow",
    "rays_reflection",
    "rays_refraction",
    "cull_tests",
    "triangle_tests",
    "triangle_hits",
    "object_tests",
    "tests_ratio_vs_ref",
    "pixels_differing",
    "max_abs_diff",
    "psnr_db",
    "hit_id_mismatches",
    "corrupted",
];

fn run(args: &[&str]) -> std::process::Output {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.code() == Some(0), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// The figures of a smoke run: SVG with its size in inches and its text as outlines (no font
/// needed), PNG at 300 dpi and 3.5 or 7 in wide; captions naming run, commit and command; the
/// corrupted cell's difference enlarged; REPORT.html self-contained and passing the browser check.
fn assert_figures(out: &Path) {
    for (p, width_in) in [("smoke_ratios", 7.0), ("smoke_times", 7.0), ("tests_vs_time", 3.5), ("colour_scales", 3.5)] {
        let svg = std::fs::read_to_string(out.join(format!("plots/{p}.svg"))).unwrap();
        assert!(svg.contains(&format!("<svg width=\"{width_in}in\"")), "{p}.svg is {width_in} in wide");
        assert!(!svg.contains("<text"), "{p}.svg: text left as <text> needs a font to show");
        assert!(svg.contains("aria-label=\""), "{p}.svg: outlined text keeps its words");
        let bytes = std::fs::read(out.join(format!("plots/{p}.png"))).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap();
        let info = dec.info();
        assert_eq!(info.width, (width_in * 300.0) as u32, "{p}.png");
        let dims = info.pixel_dims.expect("pHYs");
        assert_eq!((dims.xppu, dims.unit), (11811, png::Unit::Meter), "{p}.png at 300 dpi");
    }
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    let commit = String::from_utf8(bin().arg("version").output().unwrap().stdout).unwrap();
    let commit = commit.split(['(', ',', ')']).nth(1).unwrap().to_string();
    assert!(report.contains("*Figure 1. "), "{report}");
    for line in report.lines().filter(|l| l.starts_with("*Figure ")) {
        assert!(line.contains("Run `") && line.contains(&commit[..10]) && line.contains("run "), "{line}");
    }
    let zoom: Vec<_> = std::fs::read_dir(out.join("plots/zoom")).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(zoom.iter().any(|n| n.to_string_lossy().contains("angle-5")), "{zoom:?}");
    assert!(report.contains("](plots/zoom/smoke__dolphin__angle-5__diff_x"), "the grid shows the enlarged difference");
    let html = std::fs::read_to_string(out.join("REPORT.html")).unwrap();
    assert!(html.contains("<table class=\"sortable\">") && html.contains("class=\"zoom\""));
    assert!(!html.contains("src=\"plots/") && !html.contains("src=\"images/"), "every image inline");
    assert_eq!(html.matches("<img ").count(), report.matches("![").count(), "the same images as REPORT.md");
    browser_check(&out.join("REPORT.html"), "report-smoke");
}

#[test]
fn smoke_experiment_end_to_end() {
    let out = tmpdir("smoke");
    let exp = repo().join("experiments/smoke.toml");
    run(&["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    for f in ["manifest.toml", "raw.csv", "summary.csv", "smoke.md", "smoke_table.csv", "claims.md", "REPORT.md"] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    assert_figures(&out);
    let manifest: toml::Table = toml::from_str(&std::fs::read_to_string(out.join("manifest.toml")).unwrap()).unwrap();
    for k in [
        "commit",
        "dirty",
        "rustc",
        "profile",
        "target_features",
        "cpu_model",
        "cores",
        "threads",
        "experiment_file",
        "experiment_sha256",
        "command_line",
        "started",
        "finished",
    ] {
        assert!(manifest.contains_key(k), "manifest key {k}");
    }
    let rows = read_rows(&out.join("summary.csv"));
    assert_eq!(rows.len(), 4, "none, angle-5, angle-45, distance");
    let raw = read_rows(&out.join("raw.csv"));
    assert_eq!(raw.len(), (4 + 1 + 1) * 2, "every sample kept: 4 cells, the A/A control, the yardstick, 2 rounds");
    for r in &rows {
        for k in [
            "time_median_s",
            "time_min_s",
            "time_max_s",
            "time_mad_s",
            "ratio_vs_ref",
            "ratio_ci_low",
            "ratio_ci_high",
            "preprocess_s",
        ] {
            let v: f64 = r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]));
            assert!(v.is_finite() && v >= 0.0, "{k} = {v}");
        }
        assert!(out.join(&r["image"]).is_file());
        assert!(out.join(&r["tests_image"]).is_file());
    }
    let dist = cell(&rows, "dolphin", "distance");
    assert_eq!(dist["pixels_differing"], "0");
    assert_eq!(dist["hit_id_mismatches"], "0");
    assert_eq!(dist["corrupted"], "false");
    let a5 = cell(&rows, "dolphin", "angle-5");
    assert_eq!(a5["corrupted"], "true", "angle 5 degrees must lose triangles");
    assert!(out.join(&a5["diff_image"]).is_file());
    let none = cell(&rows, "dolphin", "none");
    assert_eq!(none["ratio_vs_ref"], "1.0");

    // `report` rewrites the tables, claims, plots and report from the CSVs alone.
    let before = std::fs::read_to_string(out.join("smoke.md")).unwrap();
    for f in ["REPORT.md", "smoke.md", "claims.md", "plots/tests_vs_time.png"] {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    run(&["report", out.to_str().unwrap()]);
    assert_eq!(std::fs::read_to_string(out.join("smoke.md")).unwrap(), before);
    assert!(
        out.join("REPORT.md").is_file()
            && out.join("claims.md").is_file()
            && out.join("plots/tests_vs_time.png").is_file()
    );

    // The summary's counters equal the tracer's for the same cell (through `render`).
    for (mode, args) in
        [("distance", vec!["--mode", "distance"]), ("angle-5", vec!["--mode", "angle", "--angle-deg", "5"])]
    {
        let png = out.join("check.png");
        let mut cmd = vec!["render", "--mesh"];
        let mesh = repo().join("meshes/dolphin.obj");
        cmd.push(mesh.to_str().unwrap());
        cmd.extend(["--width", "64", "--height", "48", "--json", "--out", png.to_str().unwrap()]);
        cmd.extend(args.iter());
        let o = run(&cmd);
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        let row = cell(&rows, "dolphin", mode);
        for k in [
            "rays_primary",
            "rays_shadow",
            "rays_reflection",
            "rays_refraction",
            "cull_tests",
            "triangle_tests",
            "triangle_hits",
        ] {
            assert_eq!(v["counters"][k].as_u64().unwrap().to_string(), row[k], "{mode} {k}");
        }
        // And the run's saved render is the same picture.
        assert_eq!(image::open(&png).unwrap().to_rgb8(), image::open(out.join(&row["image"])).unwrap().to_rgb8());
    }
}

#[test]
fn passes_keep_one_sample_per_slot_and_round_and_say_so() {
    let dir = tmpdir("passes");
    let text = format!(
        "meshes = [\"{}\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\n\
         width = 16\nheight = 12\nrepetitions = 3\nwarmup = 0\nmin_sample_s = 0\npasses = 3\n",
        repo().join("meshes/dolphin.obj").display()
    );
    let exp = dir.join("passes.toml");
    std::fs::write(&exp, text).unwrap();
    let out = dir.join("out");
    run(&["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let raw = read_rows(&out.join("raw.csv"));
    // 2 cells, the control and the yardstick, 3 rounds: each slot's fastest pass, not every pass.
    assert_eq!(raw.len(), 4 * 3, "{raw:?}");
    assert!(raw.iter().all(|r| r["passes"] == "3" && r["iterations"] == "1"), "{raw:?}");
    for rep in 0..3 {
        let mut pos: Vec<u32> =
            raw.iter().filter(|r| r["repetition"] == rep.to_string()).map(|r| r["position"].parse().unwrap()).collect();
        pos.sort();
        assert_eq!(pos, [0, 1, 2, 3], "round {rep}");
    }
}

/// A two-mesh experiment small enough for tests.
fn two_mesh_experiment(dir: &Path) -> PathBuf {
    let m = repo().join("meshes");
    let text = format!(
        "meshes = [\"{}\", \"{}\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}, \
         {{ mode = \"angle\", angle_deg = [20] }}]\n\
         width = 24\nheight = 18\nrepetitions = 1\nwarmup = 0\n",
        m.join("dolphin.obj").display(),
        m.join("apel.obj").display()
    );
    let p = dir.join("two.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn assert_same_cells(a: &[Row], b: &[Row]) {
    assert_eq!(a.len(), b.len());
    for r in a {
        let s = cell(b, &r["mesh"], &r["mode"]);
        for k in DETERMINISTIC {
            assert_eq!(r[k], s[k], "{} {} {k}", r["mesh"], r["mode"]);
        }
    }
}

#[test]
fn resume_finishes_only_the_missing_cells() {
    let d = tmpdir("resume");
    let exp = two_mesh_experiment(&d);
    let (full, part) = (d.join("full"), d.join("part"));
    run(&["run", exp.to_str().unwrap(), "--out", full.to_str().unwrap()]);
    run(&["run", exp.to_str().unwrap(), "--out", part.to_str().unwrap()]);
    // Simulate a run stopped after the first mesh: keep only its rows.
    let rows = read_rows(&part.join("summary.csv"));
    let text = std::fs::read_to_string(part.join("summary.csv")).unwrap();
    let header = text.lines().next().unwrap();
    let kept: Vec<&str> = text.lines().skip(1).filter(|l| l.split(',').nth(1) == Some("dolphin")).collect();
    assert_eq!(kept.len(), 3);
    std::fs::write(part.join("summary.csv"), format!("{header}\n{}\n", kept.join("\n"))).unwrap();
    let first_dolphin_time = cell(&rows, "dolphin", "none")["time_median_s"].clone();
    let o = run(&["run", exp.to_str().unwrap(), "--out", part.to_str().unwrap(), "--resume"]);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(!log.contains("dolphin (1692"), "the finished mesh ran again: {log}");
    let resumed = read_rows(&part.join("summary.csv"));
    assert_same_cells(&read_rows(&full.join("summary.csv")), &resumed);
    // The finished cells were kept as they were, not re-measured, and nothing is duplicated.
    assert_eq!(cell(&resumed, "dolphin", "none")["time_median_s"], first_dolphin_time);
    assert_eq!(resumed.len(), 6);
    // Resuming a folder made by another experiment file is refused.
    let other = d.join("other.toml");
    std::fs::write(&other, std::fs::read_to_string(&exp).unwrap().replace("width = 24", "width = 26")).unwrap();
    let o = bin().args(["run", other.to_str().unwrap(), "--out", part.to_str().unwrap(), "--resume"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot resume"));
}

/// Rows in a summary.csv that may be mid-rename: a missing file counts as 0 rows.
fn rows_now(p: &Path) -> usize {
    std::fs::read_to_string(p).map(|t| t.lines().count().saturating_sub(1)).unwrap_or(0)
}

/// A sweep killed with SIGKILL at several points (before any cell, right after a mesh's cells were
/// written, in the middle of a mesh) and resumed each time ends with every cell exactly once, the
/// same deterministic values as an uninterrupted run, finished cells kept as they were, and CSVs
/// that parse after every kill.
#[test]
fn sigkill_at_several_points_then_resume_loses_and_duplicates_nothing() {
    let d = tmpdir("sigkill");
    let exp = d.join("four.toml");
    std::fs::write(
        &exp,
        "meshes = [\"generated:sphere:600\", \"generated:sphere:1200\", \"generated:sphere:2400\", \
         \"generated:sphere:4800\"]\nmodes = [{ mode = \"none\" }, { mode = \"distance\" }]\nwidth = 40\nheight = 30\n\
         repetitions = 3\nwarmup = 1\n",
    )
    .unwrap();
    let e = exp.to_str().unwrap();
    let (full, part) = (d.join("full"), d.join("part"));
    run(&["run", e, "--out", full.to_str().unwrap()]);
    let summary = part.join("summary.csv");
    // (rows to wait for before killing, extra delay): at the start; just after the first mesh's
    // two cells; 40 ms into the third mesh.
    let points: [(usize, u64); 3] = [(0, 30), (2, 0), (4, 40)];
    let mut kept: Vec<Row> = Vec::new();
    for (i, &(rows, delay_ms)) in points.iter().enumerate() {
        let mut args = vec!["run", e, "--out", part.to_str().unwrap()];
        if i > 0 {
            args.push("--resume");
        }
        let mut child = bin().args(&args).stderr(std::process::Stdio::null()).spawn().unwrap();
        let t0 = std::time::Instant::now();
        while rows_now(&summary) < rows && t0.elapsed() < std::time::Duration::from_secs(60) {
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL on Unix: no destructor, no flush, no clean-up runs.
        child.wait().unwrap();
        // Whatever was on disk at the kill parses, holds each cell at most once, and keeps every
        // cell an earlier attempt had finished, with the same measured time.
        if summary.exists() {
            let now = read_rows(&summary);
            let mut seen = std::collections::HashSet::new();
            for r in &now {
                assert!(seen.insert((r["mesh"].clone(), r["mode"].clone())), "duplicate cell after kill {i}");
            }
            for old in &kept {
                assert_eq!(cell(&now, &old["mesh"], &old["mode"])["time_median_s"], old["time_median_s"], "kill {i}");
            }
            let mut raw = csv::Reader::from_path(part.join("raw.csv")).unwrap();
            assert!(raw.records().all(|r| r.is_ok()), "raw.csv after kill {i}");
            kept = now;
        }
    }
    assert!(kept.len() < 8, "the sweep finished before the last kill: the test did not interrupt it");
    // What a kill between an atomic write's write and rename leaves behind is cleaned up.
    std::fs::write(part.join("summary.csv.tmp999999"), "half a file").unwrap();
    run(&["run", e, "--out", part.to_str().unwrap(), "--resume"]);
    assert!(!part.join("summary.csv.tmp999999").exists(), "a stale temporary file was left");
    let resumed = read_rows(&summary);
    assert_same_cells(&read_rows(&full.join("summary.csv")), &resumed);
    for old in &kept {
        assert_eq!(cell(&resumed, &old["mesh"], &old["mode"])["time_median_s"], old["time_median_s"]);
    }
    let raw: Vec<Row> = read_rows(&part.join("raw.csv"));
    assert_eq!(raw.len(), (8 + 4 + 4) * 3, "one raw row per cell (and each mesh's control and yardstick) and round");
}

#[test]
fn shards_merge_into_the_full_run() {
    let d = tmpdir("shards");
    let exp = two_mesh_experiment(&d);
    let e = exp.to_str().unwrap();
    let (full, s1, s2, merged) = (d.join("full"), d.join("s1"), d.join("s2"), d.join("merged"));
    run(&["run", e, "--out", full.to_str().unwrap()]);
    run(&["run", e, "--out", s1.to_str().unwrap(), "--shard", "1/2"]);
    run(&["run", e, "--out", s2.to_str().unwrap(), "--shard", "2/2"]);
    assert_eq!(read_rows(&s1.join("summary.csv")).len(), 3, "shard 1 holds the first mesh's cells");
    run(&["merge", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", merged.to_str().unwrap()]);
    assert_same_cells(&read_rows(&full.join("summary.csv")), &read_rows(&merged.join("summary.csv")));
    assert!(merged.join("REPORT.md").is_file());
    let o = bin().args(["run", e, "--shard", "3/2"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

fn expect_error(text: &str, must_mention: &[&str]) {
    let d = tmpdir("errors");
    let p = d.join("bad.toml");
    std::fs::write(&p, text).unwrap();
    let words: Vec<&str> = std::iter::once("bad.toml").chain(must_mention.iter().copied()).collect();
    let err = expect_exit_2(&["run", p.to_str().unwrap(), "--out", d.join("out").to_str().unwrap()], &words);
    assert!(err.starts_with("cullbench: error: "), "{err}");
}

/// A sensitivity study in miniature: each mesh runs under each condition as its own group with its
/// own reference; summary.csv names the condition and full test of every cell; the report has the
/// Sensitivity section and the map; the conservative mode matches `none` under each full test.
#[test]
fn conditions_run_each_mesh_as_groups_with_their_own_reference() {
    let d = tmpdir("conditions");
    let exp = d.join("cond.toml");
    std::fs::write(
        &exp,
        format!(
            "meshes = [\"{}\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}, \
             {{ mode = \"angle\", angle_deg = [30, 45, 60] }}]\nwidth = 32\nheight = 24\nrepetitions = 2\nwarmup = 0\n\
             paper = \"{}\"\nconditions = [{{ name = \"plain\" }}, {{ name = \"geo\", triangle_test = \"geometric\", \
             max_depth = 1 }}]\n",
            repo().join("meshes/mesh-1344.obj").display(),
            repo().join("results/paper/table1_angle.csv").display()
        ),
    )
    .unwrap();
    let out = d.join("out");
    run(&["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let rows = read_rows(&out.join("summary.csv"));
    assert_eq!(rows.len(), 2 * 5, "two groups of five cells");
    for (group, cond, test) in [("mesh-1344@plain", "plain", "mt"), ("mesh-1344@geo", "geo", "geometric")] {
        let g: Vec<&Row> = rows.iter().filter(|r| r["mesh"] == group).collect();
        assert_eq!(g.len(), 5, "{group}");
        assert!(g.iter().all(|r| r["condition"] == cond && r["triangle_test"] == test && r["reference"] == "none"));
        assert_eq!(cell(&rows, group, "none")["ratio_vs_ref"], "1.0");
        assert_eq!(cell(&rows, group, "distance")["pixels_differing"], "0", "{group}");
    }
    // Depth 1 under `geo`: fewer secondary rays than under `plain`.
    let rays = |g: &str| cell(&rows, g, "none")["rays_reflection"].parse::<u64>().unwrap();
    assert!(rays("mesh-1344@geo") < rays("mesh-1344@plain"));
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(report.contains("## Sensitivity") && report.contains("plots/sensitivity_map.png"), "{report}");
    assert!(out.join("plots/sensitivity_map.svg").is_file());
    let claims = std::fs::read_to_string(out.join("claims.md")).unwrap();
    assert!(claims.contains("Under which conditions"), "{claims}");
}

#[test]
fn experiment_file_errors_name_the_file_and_the_key() {
    let mesh = repo().join("meshes/dolphin.obj");
    let ok = format!("meshes = [\"{}\"]\nmodes = [{{ mode = \"none\" }}]\n", mesh.display());
    expect_error(&format!("{ok}colour = 3\n"), &["colour"]);
    expect_error(&format!("{ok}width = 0\n"), &["width"]);
    expect_error(&format!("{ok}repetitions = -2\n"), &["repetitions"]);
    expect_error(&format!("{ok}width = \"wide\"\n"), &["width"]);
    let cond = |c: &str| format!("{ok}conditions = [{c}]\n");
    expect_error(&cond("{ name = \"a\" }, { name = \"a\" }"), &["conditions[1].name", "twice"]);
    expect_error(&cond("{ name = \"a b\" }"), &["conditions[0].name"]);
    expect_error(&cond("{ name = \"a\", triangle_test = \"exact\" }"), &["conditions[0].triangle_test", "exact"]);
    expect_error(&cond("{ name = \"a\", scene = \"nowhere.toml\" }"), &["conditions[0].scene", "nowhere.toml"]);
    expect_error(&cond("{ name = \"a\", depth = 2 }"), &["depth"]);
    expect_error(
        &format!("meshes = [\"{}\"]\nmodes = [{{ mode = \"sideways\" }}]\n", mesh.display()),
        &["modes[0].mode", "sideways"],
    );
    expect_error(
        &format!("meshes = [\"{}\"]\nmodes = [{{ mode = \"angle\", angle_deg = [0] }}]\n", mesh.display()),
        &["angle_deg", "(0, 180]"],
    );
    expect_error(
        &format!("meshes = [\"{}\"]\nmodes = [{{ mode = \"angle\", angle_deg = [200] }}]\n", mesh.display()),
        &["angle_deg"],
    );
    expect_error(
        &format!("meshes = [\"{}\"]\nmodes = [{{ mode = \"angle\" }}]\n", mesh.display()),
        &["modes[0].angle_deg"],
    );
    expect_error(
        "meshes = [\"/no/such/mesh.obj\"]\nmodes = [{ mode = \"none\" }]\n",
        &["meshes[0]", "/no/such/mesh.obj"],
    );
    expect_error("meshes = [\n", &["line"]);
    expect_error(&format!("{ok}scene = \"/no/such/scene.toml\"\n"), &["scene", "/no/such/scene.toml"]);
    expect_error(&format!("{ok}reference = \"angle\"\n"), &["reference"]);
    let o = bin().args(["run", "/no/such/experiment.toml"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/such/experiment.toml"));
}

#[test]
fn simd_cells_equal_scalar_cells() {
    if !tracer::simd::simd_available() {
        eprintln!("no AVX2: the simd kernel cannot run here");
        return;
    }
    let d = tmpdir("kernels");
    let text = std::fs::read_to_string(two_mesh_experiment(&d))
        .unwrap()
        .replace("warmup = 0", "warmup = 0\nkernels = [\"scalar\", \"simd\"]\n");
    let exp = d.join("kernels.toml");
    std::fs::write(&exp, text.replace("{ mode = \"none\" }, ", "{ mode = \"none\" }, { mode = \"bvh\" }, ")).unwrap();
    let out = d.join("out");
    run(&["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let rows = read_rows(&out.join("summary.csv"));
    // none, bvh, distance, angle-20 scalar; none, distance, angle-20 simd (bvh once): 7 per mesh.
    assert_eq!(rows.len(), 14);
    for mesh in ["dolphin", "apel"] {
        for mode in ["none", "distance", "angle-20"] {
            let (a, b) = (cell(&rows, mesh, mode), cell(&rows, mesh, &format!("{mode}-simd")));
            assert_eq!(b["kernel"], "simd");
            assert_eq!(b["reference"], "none-simd");
            for k in DETERMINISTIC {
                assert_eq!(a[k], b[k], "{mesh} {mode} {k}");
            }
        }
        assert_eq!(cell(&rows, mesh, "bvh")["pixels_differing"], "0");
    }
    // The manifest names the instruction set the simd cells ran on; `simd_isa` forces AVX2, with
    // the same deterministic columns.
    let best = tracer::simd::best_isa().unwrap().describe();
    let manifest = std::fs::read_to_string(out.join("manifest.toml")).unwrap();
    assert!(manifest.contains(&format!("simd = \"{best}\"")), "{manifest}");
    let forced = d.join("avx2.toml");
    std::fs::write(&forced, std::fs::read_to_string(&exp).unwrap() + "simd_isa = \"avx2\"\n").unwrap();
    let out2 = d.join("out-avx2");
    run(&["run", forced.to_str().unwrap(), "--out", out2.to_str().unwrap()]);
    let manifest = std::fs::read_to_string(out2.join("manifest.toml")).unwrap();
    assert!(manifest.contains("simd = \"avx2 (8 lanes)\""), "{manifest}");
    let rows2 = read_rows(&out2.join("summary.csv"));
    for mesh in ["dolphin", "apel"] {
        for mode in ["none-simd", "distance-simd", "angle-20-simd"] {
            for k in DETERMINISTIC {
                assert_eq!(cell(&rows, mesh, mode)[k], cell(&rows2, mesh, mode)[k], "{mesh} {mode} {k}");
            }
        }
    }
}
