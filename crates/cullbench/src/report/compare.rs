//! What `cullbench compare` prints: Markdown (a table with the verdict, the evidence of each
//! timing quantity and what the comparison could detect), CSV and JSON (the same rows).

use crate::analysis::compare::{ALPHA, CompareReport, CompareRow, Timing};
use crate::results::escape::{md, md_code};
use std::fmt::Write as _;
use std::path::Path;

/// The decimals a percentage needs to show two significant digits (one at 1 % and over, at
/// most 4): a 0.04 % change of a count judged against a 0.01 % minimum read `+0.0 %: slower`.
fn pct_decimals(x: f64) -> usize {
    let a = x.abs();
    if !a.is_finite() || a == 0.0 || a >= 1.0 { 1 } else { ((1.0 - a.log10().floor()) as usize).clamp(1, 4) }
}

/// `+5.1 % (+2.0 to +8.3)`, or `-`; small changes with the decimals they need.
fn timing_cell(t: &Option<Timing>) -> String {
    t.as_ref().map_or_else(
        || "-".into(),
        |t| {
            let p = pct_decimals(t.change_pct).max(pct_decimals(t.detectable_pct));
            format!("{:+.p$} % ({:+.p$} to {:+.p$}): {}", t.change_pct, t.low_pct, t.high_pct, t.verdict.word())
        },
    )
}

/// The largest detectable change of a row's quantities, percent.
fn detectable(c: &CompareRow) -> String {
    let d = c.ratio.iter().chain(&c.time).chain(&c.instructions).map(|t| t.detectable_pct).fold(f64::NAN, f64::max);
    if d.is_finite() { format!("{d:.*} %", pct_decimals(d)) } else { "-".into() }
}

fn rounds(c: &CompareRow) -> String {
    c.ratio.as_ref().or(c.time.as_ref()).or(c.instructions.as_ref()).map_or_else(
        || "-".into(),
        |t| {
            let busy = t.busy_rounds_baseline + t.busy_rounds_new;
            let b = if busy > 0 {
                format!(" ({} + {} busy)", t.busy_rounds_baseline, t.busy_rounds_new)
            } else {
                String::new()
            };
            format!("{}/{}{b}", t.rounds_baseline, t.rounds_new)
        },
    )
}

pub fn markdown(r: &CompareReport, base: &Path, new: &Path) -> String {
    let f = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    let min = 100.0 * r.options.min_effect;
    let timing = match &r.timing_not_judged {
        None if r.options.instructions => format!(
            "each cell's render's instruction count (summary.csv's `instructions`, counted by callgrind in `run \
             --metric instructions`: the work, not the time) is judged: a count is deterministic, so a change \
             beyond the minimum effect of {:.2} % is slower or faster, and within it the same",
            100.0 * r.options.min_effect
        ),
        None => format!(
            "each cell's time is judged twice from the raw samples: its ratio to its reference (the median of the \
             per-round ratios) and its time against the run's yardstick (so a reference, an accelerator and code \
             every cell shares are judged too). A quantity is slower or faster when its change is significant at a \
             false discovery rate of {:.0} % over all the comparison's tests and beyond the minimum effect of \
             {min:.1} %, the same when its 95 % interval lies within plus or minus {min:.1} %, else inconclusive; \
             the variance of a change includes the between-run noise measured on the comparison's cells. *Could \
             detect* is the smallest change the comparison sees with probability 0.8",
            100.0 * ALPHA
        ),
        Some(why) => format!("times are not judged: {}", md(why)),
    };
    let mut s = format!(
        "# cullbench compare\n\nbaseline {} against new {}. Counters must be equal; images are diffed pixel by \
         pixel; {timing}. Machine fingerprints: baseline {}, new {}.\n\n{}| experiment | mesh | mode | verdict | \
         ratio baseline | ratio new | ratio change (95 % CI) | {} | could detect | rounds | pixels differing | \
         counters changed |\n\
         |---|---|---|---|---:|---:|---|---|---:|---:|---:|---|\n",
        md_code(&base.display().to_string()),
        md_code(&new.display().to_string()),
        if r.fingerprints.0.is_empty() { "-".into() } else { md_code(&r.fingerprints.0) },
        if r.fingerprints.1.is_empty() { "-".into() } else { md_code(&r.fingerprints.1) },
        r.notes.iter().map(|n| format!("**Note:** {}.\n\n", md(n))).collect::<String>(),
        if r.options.instructions { "instructions change" } else { "time change against the yardstick (95 % CI)" },
    );
    for c in &r.rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            md(&c.experiment),
            md(&c.mesh),
            md(&c.mode),
            md(&c.describe()),
            f(c.ratio_baseline),
            f(c.ratio_new),
            timing_cell(&c.ratio),
            timing_cell(if r.options.instructions { &c.instructions } else { &c.time }),
            detectable(c),
            rounds(c),
            c.image_pixels_differing.map(|p| p.to_string()).unwrap_or_else(|| "-".into()),
            md(&c.counters_changed)
        );
    }
    if !r.shared.is_empty() {
        let _ = writeln!(
            s,
            "\n**Shared change** (the typical cell's time against the yardstick: the mean over an experiment's \
             meshes of each mesh's median cell shift, with a t interval from the spread between meshes; judged at \
             the same rate and minimum effect; a cell marked *with its experiment's shared change* takes this \
             verdict):\n"
        );
        for c in &r.shared {
            let _ = writeln!(s, "- {}", md(&c.describe()));
        }
    }
    let _ = writeln!(s, "\n{}.", r.tally());
    if let Some(h) = r.rounds_hint() {
        let _ = writeln!(s, "\n{}.", md(&h));
    }
    s
}

/// One flat CSV row per cell (the JSON's nested timings as columns).
#[derive(serde::Serialize)]
struct CsvRow<'a> {
    experiment: &'a str,
    mesh: &'a str,
    mode: &'a str,
    verdict: &'a str,
    differences: String,
    class: &'a str,
    not_judged: &'a str,
    ratio_baseline: Option<f64>,
    ratio_new: Option<f64>,
    ratio_change_pct: Option<f64>,
    ratio_verdict: Option<&'static str>,
    ratio_p_adjusted: Option<f64>,
    time_change_pct: Option<f64>,
    time_verdict: Option<&'static str>,
    time_p_adjusted: Option<f64>,
    instructions_change_pct: Option<f64>,
    instructions_verdict: Option<&'static str>,
    detectable_pct: Option<f64>,
    /// The experiment's shared change when the time verdict rests on it.
    shared_pct: Option<f64>,
    /// The reference's own change when the cell's ratio moved only because of it.
    reference_moved_pct: Option<f64>,
    image_pixels_differing: Option<u64>,
    counters_changed: &'a str,
}

/// The rows as CSV (escaped by the caller).
pub fn csv(r: &CompareReport) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for c in &r.rows {
        let d = c.ratio.iter().chain(&c.time).chain(&c.instructions).map(|t| t.detectable_pct).reduce(f64::max);
        w.serialize(CsvRow {
            experiment: &c.experiment,
            mesh: &c.mesh,
            mode: &c.mode,
            verdict: &c.verdict,
            differences: c.differences.join("; "),
            class: &c.class,
            not_judged: &c.not_judged,
            ratio_baseline: c.ratio_baseline,
            ratio_new: c.ratio_new,
            ratio_change_pct: c.ratio.as_ref().map(|t| t.change_pct),
            ratio_verdict: c.ratio.as_ref().map(|t| t.verdict.word()),
            ratio_p_adjusted: c.ratio.as_ref().map(|t| t.p_adjusted),
            time_change_pct: c.time.as_ref().map(|t| t.change_pct),
            time_verdict: c.time.as_ref().map(|t| t.verdict.word()),
            time_p_adjusted: c.time.as_ref().map(|t| t.p_adjusted),
            instructions_change_pct: c.instructions.as_ref().map(|t| t.change_pct),
            instructions_verdict: c.instructions.as_ref().map(|t| t.verdict.word()),
            detectable_pct: d,
            shared_pct: c.shared_pct,
            reference_moved_pct: c.reference_moved_pct,
            image_pixels_differing: c.image_pixels_differing,
            counters_changed: &c.counters_changed,
        })?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// One JSON object: the verdict, what it rests on, and every row.
pub fn json(r: &CompareReport, base: &Path, new: &Path) -> serde_json::Value {
    serde_json::json!({
        "baseline": base.display().to_string(),
        "new": new.display().to_string(),
        "min_effect": r.options.min_effect,
        "false_discovery_rate": ALPHA,
        "timing_not_judged": r.timing_not_judged,
        "fingerprint_baseline": r.fingerprints.0,
        "fingerprint_new": r.fingerprints.1,
        "difference": r.bad,
        "judged": r.rows.iter().filter(|c| c.judged()).count(),
        "summary": r.tally(),
        "rounds_hint": r.rounds_hint(),
        "notes": r.notes,
        "shared": r.shared,
        "cells": r.rows,
    })
}
