//! The test suite's timing gate: two fresh runs of one binary on cells built to be stable
//! (experiments/gate.toml) are compared with times judged. The A/A pair must call no cell
//! slower or faster and judge every cell; a copy with one cell, the reference, or every cell
//! made slower by twice the change the A/A comparison says it could detect (its raw samples
//! scaled, the yardstick left: the machine did not change) must be called slower and exit 1.
//! (A judged gate that nothing can pass, or that passes everything, is as broken as none: both
//! directions are asserted here.)

mod common;
use common::*;

use std::io::BufRead as _;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

fn run_gate(out: &Path) {
    let exp = repo().join("experiments/gate.toml");
    let o = bin().arg("run").arg(exp).arg("--out").arg(out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn compare_json(a: &Path, b: &Path) -> (Option<i32>, serde_json::Value, String) {
    let o = bin().arg("compare").arg(a).arg(b).args(["--format", "json", "--require-judged"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let v = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    (o.status.code(), v, text)
}

/// A copy's name, the modes slowed, the modes that must then read slower.
type Case<'a> = (&'a str, &'a dyn Fn(&str) -> bool, &'a [&'a str]);

#[test]
fn two_runs_of_one_binary_are_judged_and_quiet_and_a_slowdown_is_caught() {
    let _serial = timing_lock();
    let d = tmpdir("gate");
    let (a, b) = (d.join("a"), d.join("b"));
    run_gate(&a);
    run_gate(&b);
    // A/A: every cell judged (--require-judged), none slower or faster. On a busy machine the
    // honest answer is "inconclusive", which passes: the gate must not cry wolf.
    let (code, v, text) = compare_json(&a, &b);
    let vs = verdicts(&v);
    assert_eq!(vs.len(), 3, "{text}");
    for (mode, verdict) in &vs {
        assert!(["same", "inconclusive"].contains(&verdict.as_str()), "A/A {mode}: {verdict}\n{text}");
    }
    assert_eq!(code, Some(0), "{text}");
    // Slower by twice what the A/A comparison says it could detect (at least 50 %): one
    // cell, the reference (with its control), every cell (shared code). The printed detectable
    // effect must be real: a change that large is caught. On the 2-core machine this suite runs
    // on it ranged from 10 % on a quiet hour to 65 % on a noisy one, so a fixed factor either
    // tests nothing on a quiet day or fails on a noisy one.
    let detectable = v["cells"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|c| [&c["ratio"]["detectable_pct"], &c["time"]["detectable_pct"]])
        .filter_map(|x| x.as_f64())
        .fold(0.0f64, f64::max);
    let factor = 1.0 + (2.0 * detectable / 100.0).clamp(0.5, 20.0);
    eprintln!("gate: A/A could detect {detectable:.1} %: slowdowns of x{factor:.2}");
    let cases: [Case; 3] = [
        ("one", &|m| m == "distance", &["distance"]),
        ("reference", &|m| m.starts_with("none"), &["none"]),
        ("shared", &|_| true, &["none", "distance", "bvh"]),
    ];
    for (name, pick, expect) in cases {
        let slow = slowed_copy(&d, &b, name, pick, factor);
        let (code, v, text) = compare_json(&a, &slow);
        let vs = verdicts(&v);
        for mode in expect {
            let got = vs.iter().find(|(m, _)| m == mode).map(|(_, v)| v.as_str());
            if v["cells"]
                .as_array()
                .unwrap()
                .iter()
                .any(|c| c["time"]["caveat"].as_str().is_some_and(|s| !s.is_empty()))
            {
                // A round beside another process's load: inconclusive is the honest verdict, and
                // this machine cannot test the gate's power now. Say so instead of passing quietly.
                eprintln!("gate: {name}: a run met a busy machine; its power is not tested: {text}");
                continue;
            }
            assert_eq!(got, Some("slower"), "{name}: {mode} x{factor:.2} not caught\n{text}");
            assert_eq!(code, Some(1), "{text}");
        }
    }
}

/// Runs `exp` into `out` with a CPU hog (a spinning thread of this process, another process to
/// the run) over rounds `from..to` (1-based, as the progress lines count them): started when
/// the run says `repetition {from}/`, stopped at `repetition {to}/`.
fn run_with_load_phase(exp: &Path, out: &Path, from: u32, to: u32) {
    let mut child =
        bin().arg("run").arg(exp).arg("--out").arg(out).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let spin = Arc::new(AtomicBool::new(false));
    let hog = {
        let spin = spin.clone();
        std::thread::spawn(move || {
            let mut x = 0u64;
            while !spin.load(Ordering::Relaxed) {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            while spin.load(Ordering::Relaxed) {
                x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
            }
            x
        })
    };
    let mut log = String::new();
    for line in std::io::BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        if line.contains(&format!("repetition {from}/")) {
            spin.store(true, Ordering::Relaxed);
        }
        if line.contains(&format!("repetition {to}/")) {
            spin.store(false, Ordering::Relaxed);
        }
        log.push_str(&line);
        log.push('\n');
    }
    spin.store(false, Ordering::Relaxed);
    assert!(child.wait().unwrap().success(), "{log}");
    hog.join().unwrap();
}

#[test]
fn a_load_phase_over_two_of_five_rounds_moves_no_ratio_and_flips_no_verdict() {
    let _serial = timing_lock();
    let d = tmpdir("load");
    let exp = d.join("five.toml");
    let text = std::fs::read_to_string(repo().join("experiments/gate.toml")).unwrap();
    let mesh = repo().join("meshes/dolphin.obj");
    let text = text
        .replace("\"../meshes/dolphin.obj\"", &format!("{:?}", mesh.display().to_string()))
        .replace("repetitions = 9", "repetitions = 5");
    std::fs::write(&exp, text).unwrap();
    let (idle, loaded) = (d.join("idle"), d.join("loaded"));
    let o = bin().arg("run").arg(&exp).arg("--out").arg(&idle).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    run_with_load_phase(&exp, &loaded, 2, 4);
    // The load meter saw rounds 2 and 3 (a hog stopped at a round's start may spill into it).
    let rows = read_rows(&loaded.join("summary.csv"));
    for r in &rows {
        let busy: u32 = r["busy_rounds"].parse().unwrap();
        assert!((2..=3).contains(&busy), "{} busy rounds: {busy}", r["mode"]);
    }
    // Every ratio within the range of its per-round pairs on the clean rounds.
    let raw = read_rows(&loaded.join("raw.csv"));
    let at = |mode: &str, rep: &str| {
        raw.iter().find(|x| x["mode"] == mode && x["repetition"] == rep).map(|x| x["time_s"].parse::<f64>().unwrap())
    };
    for r in rows.iter().filter(|r| r["mode"] != "none") {
        let clean: Vec<f64> = raw
            .iter()
            .filter(|x| x["mode"] == r["mode"] && x["load_cores"].parse::<f64>().is_ok_and(|l| l <= 0.25))
            .filter_map(|x| Some(at(&r["mode"], &x["repetition"])? / at("none", &x["repetition"])?))
            .collect();
        let (lo, hi) = clean.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        let ratio: f64 = r["ratio_vs_ref"].parse().unwrap();
        assert!(clean.len() >= 2 && lo <= ratio && ratio <= hi, "{}: {ratio} outside {lo}..{hi}", r["mode"]);
    }
    // Against the idle run: no verdict flipped to slower or faster.
    let (code, v, text) = compare_json(&idle, &loaded);
    for (mode, verdict) in verdicts(&v) {
        assert!(["same", "inconclusive"].contains(&verdict.as_str()), "{mode}: {verdict}\n{text}");
    }
    assert_eq!(code, Some(0), "{text}");
}
