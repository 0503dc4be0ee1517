//! `cullbench ab`'s outputs: Markdown (a table per cell with its verdict, change, interval,
//! spread and work), CSV and JSON (`cells`, each with `mesh`, `mode`, `verdict`).

use crate::analysis::ab::{AbReport, Metric};
use crate::results::escape::{md, md_code};
use std::fmt::Write as _;

fn side(s: &crate::analysis::ab::Side) -> String {
    match &s.commit {
        Some(c) => format!("{} ({})", md_code(&s.rev), md_code(crate::results::escape::prefix(c, 12))),
        None => md_code(&s.rev),
    }
}

/// "judged N cells: ..." with the counts of each verdict.
pub fn tally(r: &AbReport) -> String {
    let n = |w: &str| r.cells.iter().filter(|c| c.verdict.starts_with(w)).count();
    let work = r.cells.iter().filter(|c| c.verdict.contains("WORK CHANGED")).count();
    format!(
        "{} cells over {} rounds: {} slower, {} faster, {} same, {} inconclusive, {} not judged; {work} with a \
         change in the work",
        r.cells.len(),
        r.rounds,
        n("slower"),
        n("faster"),
        n("same"),
        n("inconclusive"),
        n("not judged")
    )
}

pub fn markdown(r: &AbReport) -> String {
    let (what, unit) = match r.metric {
        Metric::Time => ("each cell's render time (one sample per process)", "s"),
        Metric::Instructions => {
            ("each cell's render, in instructions counted by callgrind (the work done, not time)", "Ir")
        }
    };
    let mut s = format!(
        "# cullbench ab\n\nbase {} against head {}: {} rounds (A B, then B A, ...; each a fresh process per build), \
         {:.0} s. Compared: {what}, as the paired per-round change head/base. A cell is slower or faster when its \
         change is significant at a false discovery rate of {:.0} % over the cells and beyond the margin of {:.2} %, \
         the same when its 95 % interval lies within plus or minus the margin, else inconclusive. Counters and \
         images are compared on the first round (they are deterministic).\n\n\
         | experiment | mesh | mode | verdict | base ({unit}) | head ({unit}) | change (95 % CI) | spread a round \
         | rounds | pixels differing | counters changed |\n|---|---|---|---|---:|---:|---|---:|---:|---:|---|\n",
        side(&r.base),
        side(&r.head),
        r.rounds,
        r.seconds,
        100.0 * r.false_discovery_rate,
        100.0 * r.margin,
    );
    let v = |x: Option<f64>| match (x, r.metric) {
        (Some(x), Metric::Time) => format!("{x:.4}"),
        (Some(x), Metric::Instructions) => format!("{x:.0}"),
        (None, _) => "-".into(),
    };
    for c in &r.cells {
        let change = match (c.change_pct, c.low_pct, c.high_pct) {
            (Some(d), Some(l), Some(h)) if l.is_finite() && h.is_finite() => format!("{d:+.2} % ({l:+.2} to {h:+.2})"),
            (Some(d), _, _) => format!("{d:+.2} %"),
            _ => "-".into(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {change} | {} | {} | {} | {} |",
            md(&c.experiment),
            md(&c.mesh),
            md(&c.mode),
            md(&c.verdict),
            v(c.base_value),
            v(c.head_value),
            c.spread_pct.filter(|x| x.is_finite()).map_or("-".into(), |x| format!("{x:.3} %")),
            c.rounds,
            c.image_pixels_differing.map_or("-".into(), |n| n.to_string()),
            md(&c.counters_changed.join(", "))
        );
    }
    let _ = writeln!(s, "\n{}.", tally(r));
    s
}

#[derive(serde::Serialize)]
struct Row<'a> {
    experiment: &'a str,
    mesh: &'a str,
    mode: &'a str,
    verdict: &'a str,
    base_value: Option<f64>,
    head_value: Option<f64>,
    change_pct: Option<f64>,
    low_pct: Option<f64>,
    high_pct: Option<f64>,
    p_adjusted: Option<f64>,
    spread_pct: Option<f64>,
    rounds: usize,
    image_pixels_differing: Option<u64>,
    counters_changed: String,
}

pub fn csv(r: &AbReport) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for c in &r.cells {
        w.serialize(Row {
            experiment: &c.experiment,
            mesh: &c.mesh,
            mode: &c.mode,
            verdict: &c.verdict,
            base_value: c.base_value,
            head_value: c.head_value,
            change_pct: c.change_pct,
            low_pct: c.low_pct,
            high_pct: c.high_pct,
            p_adjusted: c.p_adjusted,
            spread_pct: c.spread_pct,
            rounds: c.rounds,
            image_pixels_differing: c.image_pixels_differing,
            counters_changed: c.counters_changed.join("; "),
        })?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    crate::results::folders::escape_csv(&bytes)
}

/// The whole report; each cell's `verdict` is one word (`slower`, `faster`, `same`,
/// `inconclusive`, `not-judged`), `work_changed` beside it.
pub fn json(r: &AbReport) -> String {
    let mut v = serde_json::to_value(r).unwrap_or_default();
    if let Some(cells) = v.get_mut("cells").and_then(|c| c.as_array_mut()) {
        for c in cells {
            let full = c["verdict"].as_str().unwrap_or("").to_string();
            let word =
                if full.starts_with("not judged") { "not-judged" } else { full.split([';', ' ']).next().unwrap_or("") };
            c["work_changed"] = serde_json::Value::Bool(full.contains("WORK CHANGED"));
            c["verdict"] = serde_json::Value::String(word.to_string());
        }
    }
    v["summary"] = serde_json::Value::String(tally(r));
    crate::results::escape::json(&v)
}
