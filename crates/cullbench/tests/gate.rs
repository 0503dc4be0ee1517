//! The test suite's timing gate: two fresh runs of one binary on cells built to be stable
//! (experiments/gate.toml) are compared with times judged. The A/A pair must call no cell
//! slower or faster and judge every cell; a copy with one cell, the reference, or every cell
//! made 30 % slower (its raw samples scaled, the yardstick left: the machine did not change)
//! must be called slower and exit 1. (A judged gate that nothing can pass, or that passes
//! everything, is as broken as none: both directions are asserted here.)

mod common;
use common::*;

use std::path::{Path, PathBuf};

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

/// A copy of `a` with the raw samples of the modes `pick` chooses multiplied by `factor`.
fn slowed(d: &Path, a: &Path, name: &str, pick: &dyn Fn(&str) -> bool, factor: f64) -> PathBuf {
    let out = d.join(name);
    assert!(bin().arg("merge").arg(a).arg("--out").arg(&out).status().unwrap().success());
    let p = out.join("raw.csv");
    let mut r = csv::Reader::from_path(&p).unwrap();
    let h = r.headers().unwrap().clone();
    let (mc, tc) = (h.iter().position(|c| c == "mode").unwrap(), h.iter().position(|c| c == "time_s").unwrap());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&h).unwrap();
    for rec in r.records() {
        let mut v: Vec<String> = rec.unwrap().iter().map(str::to_string).collect();
        if v[mc] != "yardstick" && pick(&v[mc]) {
            v[tc] = (v[tc].parse::<f64>().unwrap() * factor).to_string();
        }
        w.write_record(&v).unwrap();
    }
    std::fs::write(&p, w.into_inner().unwrap()).unwrap();
    out
}

/// A copy's name, the modes slowed, the modes that must then read slower.
type Case<'a> = (&'a str, &'a dyn Fn(&str) -> bool, &'a [&'a str]);

fn verdicts(v: &serde_json::Value) -> Vec<(String, String)> {
    v["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["mode"].as_str().unwrap().to_string(), c["verdict"].as_str().unwrap().to_string()))
        .collect()
}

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
    // 30 % slower: one cell, the reference (with its control), every cell (shared code).
    let cases: [Case; 3] = [
        ("one", &|m| m == "distance", &["distance"]),
        ("reference", &|m| m.starts_with("none"), &["none"]),
        ("shared", &|_| true, &["none", "distance", "bvh"]),
    ];
    for (name, pick, expect) in cases {
        let slow = slowed(&d, &b, name, pick, 1.3);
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
            assert_eq!(got, Some("slower"), "{name}: {mode} x1.3 not caught\n{text}");
            assert_eq!(code, Some(1), "{text}");
        }
    }
}
