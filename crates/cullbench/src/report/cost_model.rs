//! The cost model's section of claims.md: predicted against measured ratio for every scalar
//! brute-force cell that has per-test costs (see `tracer::calibrate` and the `cost_*` columns of
//! summary.csv).

use crate::results::SummaryRow;
use crate::results::escape::md;
use std::fmt::Write as _;

/// The cost model's section: predicted against measured ratio for every scalar brute-force cell
/// that has per-test costs (see `tracer::calibrate` and the `cost_*` columns of summary.csv).
pub fn cost_model_md(rows: &[SummaryRow]) -> String {
    let cells: Vec<&SummaryRow> =
        rows.iter().filter(|r| r.predicted_ratio.is_some() && r.mode != r.reference).collect();
    if cells.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "## Cost model\n\nEach scalar brute-force cell's ratio to `none` predicted from per-test costs and the cell's \
         exact counters: `(c_pred x cull tests + c_full' x full tests) / (c_full x full tests of none)`. The costs \
         are measured on the cell's own mesh and primary rays, on one thread, after its timed rounds: `c_pred` is \
         the predicate per triangle, `c_full` Möller–Trumbore on every triangle (what `none` pays), `c_full'` \
         Möller–Trumbore on exactly the triangles that passed the predicate. The model leaves out everything but \
         the mesh tests (shading, the spheres and the floor, ray set-up), so it predicts the mesh part of the \
         time.\n\n| experiment | mesh | mode | c_pred ns | c_full ns | c_full' ns | full tests kept | predicted | \
         measured | measured / predicted |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let f = |x: Option<f64>| x.map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into());
    let mut errs = Vec::new();
    for r in &cells {
        let p = r.predicted_ratio.unwrap_or(f64::NAN);
        errs.push(r.ratio_vs_ref / p);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.3} % | {:.3} | {:.3} | {:.2} |",
            md(&r.experiment),
            md(&r.mesh),
            md(&r.mode),
            f(r.cost_pred_ns),
            f(r.cost_full_ns),
            f(r.cost_full_after_pass_ns),
            100.0 * r.tests_ratio_vs_ref,
            p,
            r.ratio_vs_ref,
            r.ratio_vs_ref / p
        );
    }
    let lo = errs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = errs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(s, "\nMeasured over predicted: {lo:.2} to {hi:.2} over {} cells.\n", cells.len());
    // What the model says about the paper's two findings, from this run's costs.
    let range = |kind: &str, form: Option<&str>| {
        let v: Vec<f64> = cells
            .iter()
            .filter(|r| r.mode_kind == kind && (form.is_none() || r.angle_form.as_deref() == form))
            .filter_map(|r| Some(r.cost_pred_ns? / r.cost_full_ns?))
            .collect();
        (!v.is_empty()).then(|| {
            (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        })
    };
    if let Some((a, b)) = range("distance", None) {
        let _ = writeln!(
            s,
            "Distance comparison: it keeps well under 1 % of the full tests, so its ratio is close to `c_pred / \
             c_full`, the price of the predicate against a full test, here {a:.2} to {b:.2}; both are per-triangle \
             costs, which is why the paper's 43 % is nearly the same on every mesh.\n"
        );
    }
    if let Some((a, b)) = range("angle", Some("acos")) {
        let _ = writeln!(
            s,
            "Angle comparison (the paper's acos form): `c_pred / c_full` is {a:.2} to {b:.2} here, and the share of \
             full tests it keeps (at `c_full'` each, see the column above) comes on top, growing with the angle.\n"
        );
    }
    s
}
