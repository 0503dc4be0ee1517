//! The Markdown `cullbench compare` prints.

use crate::analysis::compare::CompareRow;
use std::fmt::Write as _;
use std::path::Path;

pub fn markdown(rows: &[CompareRow], base: &Path, new: &Path, tol: f64) -> String {
    let f = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    let timing = if tol.is_finite() {
        format!(
            "a ratio (cell time over its reference's) regresses when it grows by more than {:.0} % and the 95 % \
             intervals do not overlap",
            100.0 * tol
        )
    } else {
        "ratios are shown but not judged (--no-timing)".into()
    };
    let mut s = format!(
        "# cullbench compare\n\nbaseline `{}` against new `{}`. Counters must be equal; images are diffed pixel by \
         pixel; {timing}.\n\n| experiment | mesh | mode | verdict | ratio baseline | ratio new | change | pixels \
         differing | counters changed |\n|---|---|---|---|---:|---:|---:|---:|---|\n",
        base.display(),
        new.display(),
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.experiment,
            r.mesh,
            r.mode,
            r.verdict,
            f(r.ratio_baseline),
            f(r.ratio_new),
            r.ratio_change_pct.map(|c| format!("{c:+.1} %")).unwrap_or_else(|| "-".into()),
            r.image_pixels_differing.map(|p| p.to_string()).unwrap_or_else(|| "-".into()),
            r.counters_changed
        );
    }
    let bad = rows.iter().filter(|r| r.is_difference()).count();
    let _ = writeln!(s, "\n{} cells compared, {} with a difference.", rows.len(), bad);
    s
}
