//! What `cullbench compare` prints: Markdown (a table with the verdict, the class, the evidence)
//! and JSON (the same rows with what the timing verdicts rest on).

use crate::analysis::compare::{ALPHA, CompareReport};
use crate::results::escape::{md, md_code};
use std::fmt::Write as _;
use std::path::Path;

fn floor_text(f: &Option<crate::results::manifest::NoiseFloor>) -> String {
    f.map_or_else(|| "none recorded".into(), |n| n.describe())
}

pub fn markdown(r: &CompareReport, base: &Path, new: &Path, tol: f64) -> String {
    let f = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    let timing = match &r.timing_not_judged {
        None => format!(
            "a ratio regresses when its per-round ratios (raw.csv) grew by more than {:.0} % (the time tolerance \
             {:.0} %, or the wider noise floor) and Welch's t-test on their logs is significant at a false discovery \
             rate of {:.0} % over each experiment's cells (Benjamini-Hochberg)",
            100.0 * r.min_effect,
            100.0 * tol,
            100.0 * ALPHA
        ),
        Some(why) => format!("ratios are shown but not judged: {why}"),
    };
    let mut s = format!(
        "# cullbench compare\n\nbaseline {} against new {}. Counters must be equal; images are diffed pixel by \
         pixel; {timing}. Classes: algorithmic (counters changed), constant-factor (same counters, a significant time \
         change beyond the tolerance), noise (neither).\n\nNoise floor (A/A control): baseline {}, new {}. Machine \
         fingerprints: baseline {}, new {}.\n\n{}| experiment | mesh | mode | verdict | class | ratio baseline | \
         ratio new | change | p (adjusted) | samples | pixels differing | counters changed |\n\
         |---|---|---|---|---|---:|---:|---:|---:|---:|---:|---|\n",
        md_code(&base.display().to_string()),
        md_code(&new.display().to_string()),
        floor_text(&r.noise_floors.0),
        floor_text(&r.noise_floors.1),
        if r.fingerprints.0.is_empty() { "-".into() } else { md_code(&r.fingerprints.0) },
        if r.fingerprints.1.is_empty() { "-".into() } else { md_code(&r.fingerprints.1) },
        r.notes.iter().map(|n| format!("**Note:** {}.\n\n", md(n))).collect::<String>(),
    );
    for c in &r.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            md(&c.experiment),
            md(&c.mesh),
            md(&c.mode),
            md(&c.verdict),
            if c.class.is_empty() { "-".into() } else { md(&c.class) },
            f(c.ratio_baseline),
            f(c.ratio_new),
            c.ratio_change_pct.map(|c| format!("{c:+.1} %")).unwrap_or_else(|| "-".into()),
            c.p_adjusted.map(|p| format!("{p:.2e}")).unwrap_or_else(|| "-".into()),
            if c.samples_baseline + c.samples_new > 0 {
                format!("{}/{}", c.samples_baseline, c.samples_new)
            } else {
                "-".into()
            },
            c.image_pixels_differing.map(|p| p.to_string()).unwrap_or_else(|| "-".into()),
            md(&c.counters_changed)
        );
    }
    let bad = r.rows.iter().filter(|c| c.is_difference()).count();
    let _ = writeln!(s, "\n{} cells compared, {} with a difference.", r.rows.len(), bad);
    s
}

/// One JSON object: the verdict, what it rests on, and every row.
pub fn json(r: &CompareReport, base: &Path, new: &Path, tol: f64) -> serde_json::Value {
    serde_json::json!({
        "baseline": base.display().to_string(),
        "new": new.display().to_string(),
        "time_tolerance": if tol.is_finite() { Some(tol) } else { None },
        "min_effect": if r.min_effect.is_finite() { Some(r.min_effect) } else { None },
        "false_discovery_rate": ALPHA,
        "timing_not_judged": r.timing_not_judged,
        "noise_floor_baseline": r.noise_floors.0,
        "noise_floor_new": r.noise_floors.1,
        "fingerprint_baseline": r.fingerprints.0,
        "fingerprint_new": r.fingerprints.1,
        "difference": r.bad,
        "notes": r.notes,
        "cells": r.rows,
    })
}
