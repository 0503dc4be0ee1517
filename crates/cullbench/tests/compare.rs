//! `cullbench compare` and `run --baseline`: equal runs compare clean; a changed counter, a
//! changed image, a regressed ratio and a missing cell are each reported and exit 1.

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

#[test]
fn compare_reports_each_kind_of_change() {
    let d = tmpdir("kinds");
    let (a, b) = (d.join("a"), d.join("b"));
    assert!(smoke(&a, None).status.success());
    // A second run compared in one step: counters and images equal; wide tolerance for timing.
    let o = smoke(&b, Some(&a));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("| smoke | dolphin | distance |"), "{out}");
    assert!(!out.contains("COUNTERS CHANGED") && !out.contains("IMAGE CHANGED"), "{out}");
    let (code, out) = compare(&a, &b, &["--time-tolerance", "10"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("4 cells compared, 0 with a difference"), "{out}");

    // A changed counter is reported with both values.
    edit_summary(&b, "distance", "triangle_tests", "12345");
    let (code, out) = compare(&a, &b, &["--time-tolerance", "10"]);
    assert_eq!(code, Some(1));
    assert!(out.contains("COUNTERS CHANGED") && out.contains("triangle_tests") && out.contains("-> 12345"), "{out}");

    // A regressed ratio beyond noise.
    let b2 = d.join("b2");
    assert!(smoke(&b2, None).status.success());
    edit_summary(&b2, "distance", "ratio_vs_ref", "5.0");
    edit_summary(&b2, "distance", "ratio_ci_low", "4.9");
    edit_summary(&b2, "distance", "ratio_ci_high", "5.1");
    let (code, out) = compare(&a, &b2, &[]);
    assert_eq!(code, Some(1));
    assert!(out.contains("RATIO REGRESSED"), "{out}");

    // A changed image.
    let b3 = d.join("b3");
    assert!(smoke(&b3, None).status.success());
    let img = b3.join("images/dolphin__none.png");
    let mut i = image::open(&img).unwrap().to_rgb8();
    i.put_pixel(3, 3, image::Rgb([255, 0, 255]));
    i.save(&img).unwrap();
    let (code, out) = compare(&a, &b3, &["--time-tolerance", "10", "--format", "csv"]);
    assert_eq!(code, Some(1));
    assert!(out.contains("IMAGE CHANGED"), "{out}");
    assert!(out.lines().next().unwrap().starts_with("experiment,mesh,mode,verdict"), "{out}");

    // A cell missing from the new run is listed, never skipped.
    let b4 = d.join("b4");
    assert!(smoke(&b4, None).status.success());
    let text = std::fs::read_to_string(b4.join("summary.csv")).unwrap();
    let kept: Vec<&str> = text.lines().filter(|l| !l.contains(",angle-45,")).collect();
    std::fs::write(b4.join("summary.csv"), kept.join("\n") + "\n").unwrap();
    let (code, out) = compare(&a, &b4, &["--time-tolerance", "10"]);
    assert_eq!(code, Some(1));
    assert!(out.contains("| angle-45 | MISSING in new |"), "{out}");

    // Not a run folder: exit 2 with the path.
    let o = bin().arg("compare").arg(&a).arg(d.join("nothing")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing"));
}

/// CI's regression gate: a fresh smoke run has exactly the committed baseline's counters and
/// images (results/baseline/smoke, see its README). Timing is not judged (`--no-timing`).
#[test]
fn committed_smoke_baseline_still_holds() {
    let d = tmpdir("baseline");
    let new = d.join("smoke");
    assert!(smoke(&new, None).status.success());
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../results/baseline/smoke");
    let (code, out) = compare(&base, &new, &["--no-timing"]);
    assert_eq!(code, Some(0), "the smoke run moved away from results/baseline/smoke:\n{out}");
    assert!(out.contains("ratios are shown but not judged"), "{out}");
    assert!(out.contains("4 cells compared, 0 with a difference."), "{out}");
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
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
}
