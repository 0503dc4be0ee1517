//! Hostile input and I/O (issue 12), one test per class of fault: no data loss, no crash or hang,
//! no silent wrong result, no partial output. Each input here is an example of its class; the
//! fix is for the class.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

const OCTAHEDRON: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
                          f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

/// A tiny experiment over the given mesh files (written into `d`), modes none and distance.
fn tiny_experiment(d: &Path, meshes: &[&str]) -> PathBuf {
    for m in meshes {
        let p = d.join(m);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, OCTAHEDRON).unwrap();
    }
    let list: Vec<String> = meshes.iter().map(|m| format!("\"{m}\"")).collect();
    let exp = d.join("tiny.toml");
    std::fs::write(
        &exp,
        format!(
            "meshes = [{}]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\nwidth = 16\nheight = 12\n\
             repetitions = 1\nwarmup = 0\n",
            list.join(", ")
        ),
    )
    .unwrap();
    exp
}

/// Runs `cullbench args`, killing it after `limit` (`common::bounded`).
fn run_bounded(args: &[&str], limit: Duration) -> Output {
    bounded(args, limit)
}

fn ok(args: &[&str]) -> Output {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// A finished run of the tiny experiment in `d/name`.
fn tiny_run(d: &Path, name: &str) -> PathBuf {
    let exp = tiny_experiment(d, &["octa.obj"]);
    let out = d.join(name);
    ok(&["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    out
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.clone(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn merge_never_writes_into_its_inputs_or_outside_out() {
    let d = tmpdir("merge");
    let a = tiny_run(&d, "a");
    let before = snapshot(&a);
    // Into itself: refused, nothing in `a` changes (it used to truncate every image to 0 bytes).
    expect_exit_2(&["merge", s(&a), "--out", s(&a)], &["overlaps the input"]);
    expect_exit_2(&["merge", s(&a), "--out", s(&a.join("images"))], &["overlaps the input"]);
    assert_eq!(snapshot(&a), before);
    // Into a folder that holds files: refused.
    let full = d.join("full");
    std::fs::create_dir_all(&full).unwrap();
    std::fs::write(full.join("keep.txt"), "mine").unwrap();
    expect_exit_2(&["merge", s(&a), "--out", s(&full)], &["is not an empty folder"]);
    assert_eq!(std::fs::read_to_string(full.join("keep.txt")).unwrap(), "mine");
    // A run folder whose summary names an image outside it: refused before anything is written.
    let evil = d.join("evil");
    ok(&["merge", s(&a), "--out", s(&evil)]);
    let victim = d.join("victim.png");
    std::fs::write(&victim, "precious").unwrap();
    edit_summary(&evil, "distance", "image", "../../victim.png");
    let out = d.join("merged");
    expect_exit_2(&["merge", s(&evil), "--out", s(&out)], &["summary.csv: row 3", "`image`", "inside the run folder"]);
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    // A failed merge leaves no half-filled --out.
    assert!(!out.exists(), "a failed merge left {}", out.display());
    // A good merge still works.
    ok(&["merge", s(&a), "--out", s(&out)]);
    assert!(out.join("REPORT.md").is_file());
}

#[test]
fn run_never_overwrites_another_run_without_being_asked() {
    let d = tmpdir("overwrite");
    let a = tiny_run(&d, "a");
    let before = snapshot(&a);
    let other = tiny_experiment(&d.join("other"), &["octa.obj", "octa2.obj"]);
    expect_exit_2(&["run", s(&other), "--out", s(&a)], &["holds the files of another run", "--overwrite"]);
    assert_eq!(snapshot(&a), before);
    // A folder of someone else's files.
    let mine = d.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "mine").unwrap();
    expect_exit_2(&["run", s(&other), "--out", s(&mine)], &["holds no run"]);
    expect_exit_2(&["run", s(&other), "--out", s(&mine), "--resume"], &["holds no run"]);
    // Asked: replaced.
    ok(&["run", s(&other), "--out", s(&a), "--overwrite"]);
    let rows = std::fs::read_to_string(a.join("summary.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 4, "{rows}");
}

#[test]
fn colliding_mesh_names_lose_no_cell() {
    let d = tmpdir("collide");
    let exp = tiny_experiment(&d, &["x.obj", "x-2.obj", "sub/x.obj"]);
    let out = d.join("out");
    ok(&["run", s(&exp), "--out", s(&out)]);
    let mut r = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let mesh = h.iter().position(|c| c == "mesh").unwrap();
    let mut meshes: Vec<String> = r.records().map(|x| x.unwrap()[mesh].to_string()).collect();
    assert_eq!(meshes.len(), 6);
    meshes.dedup();
    assert_eq!(meshes, ["x", "x-2", "x-3"]);
}

#[test]
fn corrupt_and_unfinished_run_folders_are_refused_with_the_reason() {
    let d = tmpdir("corrupt");
    let a = tiny_run(&d, "a");
    // Values no run writes: refused with file, row and column; never a hang in plot drawing.
    for (col, v) in [("time_median_s", "inf"), ("time_max_s", "1e308"), ("ratio_vs_ref", "5e-324")] {
        let b = d.join(format!("b-{col}"));
        ok(&["merge", s(&a), "--out", s(&b)]);
        edit_summary(&b, "distance", col, v);
        let args = ["report", s(&b)];
        let o = run_bounded(&args, Duration::from_secs(60));
        assert_eq!(o.status.code(), Some(2), "{col}={v}: {}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("summary.csv: row 3") && err.contains(col), "{err}");
        let o = run_bounded(&["compare", s(&a), s(&b)], Duration::from_secs(60));
        assert_eq!(o.status.code(), Some(2), "{col}={v}");
    }
    let angle = d.join("angle");
    ok(&["merge", s(&a), "--out", s(&angle)]);
    edit_summary(&angle, "distance", "angle_deg", "inf");
    expect_exit_2(&["report", s(&angle)], &["angle_deg"]);
    // A header-only summary (a run that stopped before its first mesh): report writes nothing and
    // compare does not call it clean.
    let empty = d.join("empty");
    ok(&["merge", s(&a), "--out", s(&empty)]);
    let text = std::fs::read_to_string(empty.join("summary.csv")).unwrap();
    std::fs::write(empty.join("summary.csv"), text.lines().next().unwrap().to_string() + "\n").unwrap();
    std::fs::remove_file(empty.join("REPORT.md")).unwrap();
    expect_exit_2(&["report", s(&empty)], &["holds no cells"]);
    assert!(!empty.join("REPORT.md").exists());
    expect_exit_2(&["compare", s(&empty), s(&a)], &["holds no cells"]);
    // An interrupted run (no finish time).
    let cut = d.join("cut");
    ok(&["merge", s(&a), "--out", s(&cut)]);
    let m = std::fs::read_to_string(cut.join("manifest.toml")).unwrap();
    let m: String = m
        .lines()
        .map(|l| if l.starts_with("finished") { "finished = \"\"\n".into() } else { format!("{l}\n") })
        .collect();
    std::fs::write(cut.join("manifest.toml"), m).unwrap();
    expect_exit_2(&["compare", s(&cut), s(&a)], &["did not finish"]);
    // NaN ratios are never "ok".
    let nan = d.join("nan");
    ok(&["merge", s(&a), "--out", s(&nan)]);
    edit_summary(&nan, "distance", "ratio_vs_ref", "NaN");
    expect_exit_2(&["compare", s(&a), s(&nan)], &["ratio_vs_ref"]);
}

#[test]
fn render_checks_what_it_can_before_the_work_and_writes_whole_files() {
    let d = tmpdir("render");
    let mesh = d.join("octa.obj");
    std::fs::write(&mesh, OCTAHEDRON).unwrap();
    let m = s(&mesh);
    // A format that is not PNG: refused before rendering; an existing file is left alone.
    let jpg = d.join("x.jpg");
    std::fs::write(&jpg, "old").unwrap();
    expect_exit_2(&["render", "--mesh", m, "--out", s(&jpg)], &["ending in .png"]);
    assert_eq!(std::fs::read_to_string(&jpg).unwrap(), "old");
    let png = d.join("x.png");
    let limit = Duration::from_secs(20);
    for args in [
        ["--width", "4294967295", "--height", "2"],
        ["--width", "100000", "--height", "100000"],
        ["--threads", "100000", "--width", "8"],
    ] {
        let mut all = vec!["render", "--mesh", m, "--out", s(&png)];
        all.extend(args);
        let o = run_bounded(&all, limit);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(!png.exists());
    }
    expect_exit_2(&["render", "--mesh", m, "--mode", "angle", "--angle-deg", "1e-30", "--out", s(&png)], &["0.001"]);
    // A good render leaves exactly the PNG, no temporary file.
    ok(&["render", "--mesh", m, "--width", "8", "--height", "6", "--out", s(&png), "--no-counters"]);
    let names: Vec<String> =
        std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

#[test]
fn non_regular_and_endless_input_files_are_refused_fast() {
    let d = tmpdir("fifo");
    let fifo = d.join("pipe.toml");
    let made = Command::new("mkfifo").arg(&fifo).status().map(|s| s.success()).unwrap_or(false);
    let out = d.join("out");
    let limit = Duration::from_secs(20);
    let mut inputs: Vec<(PathBuf, &str)> = vec![(d.clone(), "is a folder"), ("/dev/zero".into(), "not a regular file")];
    if made {
        inputs.push((fifo.clone(), "not a regular file"));
    }
    let mesh = d.join("octa.obj");
    std::fs::write(&mesh, OCTAHEDRON).unwrap();
    for (p, words) in &inputs {
        let o = run_bounded(&["run", s(p), "--out", s(&out)], limit);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(words), "{}", String::from_utf8_lossy(&o.stderr));
        let o = run_bounded(&["render", "--mesh", s(&mesh), "--scene", s(p), "--out", s(&d.join("x.png"))], limit);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(words), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn a_missing_baseline_fails_before_the_sweep() {
    let d = tmpdir("baseline");
    let exp = tiny_experiment(&d, &["octa.obj"]);
    let out = d.join("out");
    expect_exit_2(&["run", s(&exp), "--out", s(&out), "--baseline", s(&d.join("missing"))], &["--baseline"]);
    assert!(!out.join("summary.csv").exists(), "the sweep ran before the baseline was checked");
}
