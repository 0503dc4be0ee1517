//! `cullbench ab`: a build against itself is quiet (time and instructions: equal counts), a
//! build made slower is called slower with exit 1, and bad input is refused.

mod common;
use common::*;

use std::path::{Path, PathBuf};

fn tiny(d: &Path, width: u32) -> PathBuf {
    let exp = d.join("tiny.toml");
    std::fs::write(
        &exp,
        format!(
            "meshes = [{:?}]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\nwidth = {width}\n\
             height = {}\nrepetitions = 5\nwarmup = 1\nmin_sample_s = 0.1\n",
            repo().join("meshes/dolphin.obj").display().to_string(),
            width * 3 / 4
        ),
    )
    .unwrap();
    exp
}

fn ab(args: &[&str], out: &Path) -> (Option<i32>, serde_json::Value, String) {
    let o = bin().arg("ab").args(args).arg("--out").arg(out).args(["--format", "json"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    let v = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}\n{err}"));
    (o.status.code(), v, format!("{text}\n{err}"))
}

#[test]
fn a_build_against_itself_is_quiet_and_a_slower_build_is_caught() {
    let _serial = timing_lock();
    let d = tmpdir("ab");
    let exp = tiny(&d, 64);
    let me = bin_path();
    let me = me.to_str().unwrap();
    let e = exp.to_str().unwrap();
    // A/A, with a margin of 10 %: no cell slower or faster (the few percent a shared machine
    // moves between processes is not 10 %), and every cell judged.
    let common = ["--min-rounds", "4", "--max-rounds", "5", "--budget-s", "60"];
    let args: Vec<&str> = ["--base", me, "--head", me, e, "--margin", "0.1"].iter().chain(&common).copied().collect();
    let (code, v, text) = ab(&args, &d.join("aa"));
    assert_eq!(code, Some(0), "{text}");
    let vs = verdicts(&v);
    assert_eq!(vs.len(), 2, "{text}");
    for (mode, verdict) in &vs {
        assert!(["same", "inconclusive"].contains(&verdict.as_str()), "A/A {mode}: {verdict}\n{text}");
    }
    assert!(v["cells"][0]["mesh"] == "dolphin" && v["rounds"].as_u64().unwrap() >= 4, "{text}");
    assert!(d.join("aa/ab.md").is_file() && d.join("aa/ab.csv").is_file() && d.join("aa/ab.json").is_file());
    // The same build held to one core (`taskset -c 0`): its two-thread renders take about
    // twice as long, a real slowdown of the build as run.
    let slow = d.join("one-core.sh");
    std::fs::write(&slow, format!("#!/bin/sh\nexec taskset -c 0 '{me}' \"$@\"\n")).unwrap();
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(&slow, std::fs::Permissions::from_mode(0o755)).unwrap();
    let s = slow.to_str().unwrap();
    // Twice as slow: 4 rounds at least, more while the interval is wide (3 were too few: a round
    // of this machine moved by 50 %, and t on 2 degrees of freedom is 4.3).
    let few = ["--min-rounds", "4", "--max-rounds", "8", "--budget-s", "90"];
    let args: Vec<&str> = ["--base", me, "--head", s, e].iter().chain(&few).copied().collect();
    let (code, v, text) = ab(&args, &d.join("slow"));
    let none = verdicts(&v).into_iter().find(|(m, _)| m == "none").unwrap();
    assert_eq!(none.1, "slower", "{text}");
    assert_eq!(code, Some(1), "{text}");
    assert_eq!(v["cells"][0]["work_changed"], false, "the work did not change: {text}");
}

#[test]
fn instruction_counts_of_a_build_against_itself_agree() {
    if !have_valgrind() {
        return;
    }
    let _serial = timing_lock();
    let d = tmpdir("abi");
    let exp = tiny(&d, 24);
    let me = bin_path();
    let me = me.to_str().unwrap();
    let args = ["--base", me, "--head", me, exp.to_str().unwrap(), "--metric", "instructions"];
    let (code, v, text) = ab(&args, &d.join("aa"));
    assert_eq!(code, Some(0), "{text}");
    for c in v["cells"].as_array().unwrap() {
        assert_eq!(c["verdict"], "same", "{text}");
        let (a, b) = (c["base_value"].as_f64().unwrap(), c["head_value"].as_f64().unwrap());
        assert!(a > 1e5 && (a - b).abs() / a < 5e-4, "{a} {b}: {text}");
    }
}

#[test]
fn bad_revisions_and_options_are_refused() {
    let d = tmpdir("abbad");
    let exp = tiny(&d, 32);
    let e = exp.to_str().unwrap();
    let me = bin_path();
    let me = me.to_str().unwrap();
    expect_exit_2(&["ab", "--base=--output=x", "--head", me, e], &["not an option"]);
    expect_exit_2(&["ab", "--base", "no-such-rev", "--head", me, e], &["--store"]);
    expect_exit_2(&["ab", "--base", me, "--head", me, e, "--metric", "cycles"], &["time or instructions"]);
}
