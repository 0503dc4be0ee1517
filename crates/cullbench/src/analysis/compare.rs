//! Two runs cell by cell. Counters must be equal (they are deterministic, so any change is
//! reported exactly); images are diffed pixel by pixel; the speedup of each mode over its
//! reference is compared as a ratio (so runs on other days or machines compare), a change counting
//! as a regression only when it is beyond the tolerance and the two runs' 95 % intervals do not
//! overlap. A baseline cell missing from the new run is a difference; cells only in the new run
//! are listed.

use crate::results::folders::load_cells;
use crate::results::rows::{COUNTER_NAMES, SummaryRow, named_counters};
use anyhow::Result;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CompareRow {
    pub experiment: String,
    pub mesh: String,
    pub mode: String,
    pub verdict: String,
    pub counters_changed: String,
    pub image_pixels_differing: Option<u64>,
    pub ratio_baseline: Option<f64>,
    pub ratio_new: Option<f64>,
    pub ratio_change_pct: Option<f64>,
}

impl CompareRow {
    fn new(r: &SummaryRow, verdict: String) -> CompareRow {
        CompareRow {
            experiment: r.experiment.clone(),
            mesh: r.mesh.clone(),
            mode: r.mode.clone(),
            verdict,
            counters_changed: String::new(),
            image_pixels_differing: None,
            ratio_baseline: None,
            ratio_new: None,
            ratio_change_pct: None,
        }
    }

    /// Whether this row is a difference (anything but "ok" and a cell new in the new run).
    pub fn is_difference(&self) -> bool {
        !self.verdict.starts_with("ok") && !self.verdict.starts_with("new cell")
    }
}

/// A cell and the run folder its image paths are relative to.
pub type Cell = (SummaryRow, PathBuf);

/// How two runs' cells are matched: by experiment, mesh and mode; when each side holds one
/// experiment and their names differ (two files with the same cells, say `x.toml` and
/// `x-variant.toml`), by mesh and mode alone.
pub fn cell_key(a: &[SummaryRow], b: &[SummaryRow]) -> impl Fn(&SummaryRow) -> (String, String, String) + use<> {
    let names = |v: &[SummaryRow]| {
        let mut n: Vec<String> = v.iter().map(|r| r.experiment.clone()).collect();
        n.sort();
        n.dedup();
        n
    };
    let (na, nb) = (names(a), names(b));
    let by_name = !(na.len() == 1 && nb.len() == 1 && na != nb);
    move |r: &SummaryRow| (if by_name { r.experiment.clone() } else { String::new() }, r.mesh.clone(), r.mode.clone())
}

/// The counters that differ between two cells (`pixels_differing` counts as one), as
/// `name old -> new`.
pub fn changed_counters(a: &SummaryRow, b: &SummaryRow) -> Vec<String> {
    let with_pixels = |r: &SummaryRow| {
        let mut v = named_counters(&r.counters());
        v.push(("pixels_differing", r.pixels_differing));
        v
    };
    debug_assert_eq!(with_pixels(a).len(), COUNTER_NAMES.len() + 1);
    with_pixels(a)
        .iter()
        .zip(with_pixels(b).iter())
        .filter(|(x, y)| x.1 != y.1)
        .map(|(x, y)| format!("{} {} -> {}", x.0, x.1, y.1))
        .collect()
}

/// The verdict on one matched pair of cells; `img` is the number of pixels their images differ
/// in (`None`: unreadable). `tol = f64::INFINITY` judges counters and images only.
pub fn judge(ra: &SummaryRow, rb: &SummaryRow, img: Option<u64>, tol: f64) -> CompareRow {
    let mut row = CompareRow::new(ra, String::new());
    row.ratio_baseline = Some(ra.ratio_vs_ref);
    row.ratio_new = Some(rb.ratio_vs_ref);
    if (ra.width, ra.height, ra.triangles) != (rb.width, rb.height, rb.triangles) {
        row.verdict = format!(
            "NOT COMPARABLE: {}x{}, {} triangles against {}x{}, {} triangles",
            ra.width, ra.height, ra.triangles, rb.width, rb.height, rb.triangles
        );
        return row;
    }
    let changed = changed_counters(ra, rb);
    let is_ref = ra.is_reference();
    if !is_ref && !(ra.ratio_vs_ref.is_finite() && rb.ratio_vs_ref.is_finite()) {
        row.verdict = "RATIO NOT A NUMBER".into();
        row.counters_changed = changed.join("; ");
        row.image_pixels_differing = img;
        return row;
    }
    // A ratio regressed: slower relative to its reference beyond the tolerance, and the two
    // intervals do not overlap (beyond noise).
    let regressed = !is_ref && rb.ratio_vs_ref > ra.ratio_vs_ref * (1.0 + tol) && rb.ratio_ci_low > ra.ratio_ci_high;
    let improved = !is_ref && rb.ratio_vs_ref < ra.ratio_vs_ref * (1.0 - tol) && rb.ratio_ci_high < ra.ratio_ci_low;
    let mut verdict = Vec::new();
    if !changed.is_empty() {
        verdict.push("COUNTERS CHANGED");
    }
    match img {
        Some(0) => {}
        Some(_) => verdict.push("IMAGE CHANGED"),
        None => verdict.push("IMAGE UNREADABLE"),
    }
    if regressed {
        verdict.push("RATIO REGRESSED");
    }
    if verdict.is_empty() {
        verdict.push(if improved { "ok (faster)" } else { "ok" });
    }
    row.verdict = verdict.join(", ");
    row.counters_changed = changed.join("; ");
    row.image_pixels_differing = img;
    row.ratio_change_pct = (!is_ref).then(|| 100.0 * (rb.ratio_vs_ref / ra.ratio_vs_ref - 1.0));
    row
}

/// Compares two lists of cells; `image_diff` counts the pixels two image files differ in.
/// Returns the rows and whether anything is a difference.
pub fn compare_cells(
    a: &[Cell],
    b: &[Cell],
    tol: f64,
    image_diff: impl Fn(&Path, &Path) -> Option<u64>,
) -> (Vec<CompareRow>, bool) {
    let rows_of = |v: &[Cell]| v.iter().map(|(r, _)| r.clone()).collect::<Vec<_>>();
    let key = cell_key(&rows_of(a), &rows_of(b));
    let mut rows = Vec::new();
    for (ra, da) in a {
        match b.iter().find(|(rb, _)| key(rb) == key(ra)) {
            None => {
                let mut r = CompareRow::new(ra, "MISSING in new".into());
                r.ratio_baseline = Some(ra.ratio_vs_ref);
                rows.push(r);
            }
            Some((rb, db)) => {
                let img = image_diff(&da.join(&ra.image), &db.join(&rb.image));
                rows.push(judge(ra, rb, img, tol));
            }
        }
    }
    for (rb, _) in b {
        if !a.iter().any(|(ra, _)| key(ra) == key(rb)) {
            let mut r = CompareRow::new(rb, "new cell (not in baseline)".into());
            r.ratio_new = Some(rb.ratio_vs_ref);
            rows.push(r);
        }
    }
    let bad = rows.iter().any(CompareRow::is_difference);
    (rows, bad)
}

/// Pixels that differ between two PNGs (`None` if either cannot be read or sizes differ).
pub fn png_pixels_differing(a: &Path, b: &Path) -> Option<u64> {
    let (x, y) = (image::open(a).ok()?.to_rgb8(), image::open(b).ok()?.to_rgb8());
    (x.dimensions() == y.dimensions()).then(|| x.pixels().zip(y.pixels()).filter(|(p, q)| p != q).count() as u64)
}

/// Compares two run (or reproduce) folders.
pub fn compare_dirs(base: &Path, new: &Path, tol: f64) -> Result<(Vec<CompareRow>, bool)> {
    let (a, b) = (load_cells(base)?, load_cells(new)?);
    Ok(compare_cells(&a, &b, tol, png_pixels_differing))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(exp: &str, mesh: &str, mode: &str, ratio: f64, ci: (f64, f64)) -> SummaryRow {
        SummaryRow {
            experiment: exp.into(),
            mesh: mesh.into(),
            mode: mode.into(),
            reference: "none".into(),
            width: 8,
            height: 8,
            triangles: 10,
            ratio_vs_ref: ratio,
            ratio_ci_low: ci.0,
            ratio_ci_high: ci.1,
            image: format!("{mesh}__{mode}.png"),
            ..SummaryRow::default()
        }
    }

    fn cells(rows: &[SummaryRow]) -> Vec<Cell> {
        rows.iter().map(|r| (r.clone(), PathBuf::from("x"))).collect()
    }

    #[test]
    fn cells_match_by_mesh_and_mode_when_single_experiments_differ_in_name() {
        let a = [row("x", "m", "none", 1.0, (1.0, 1.0)), row("x", "m", "distance", 0.5, (0.45, 0.55))];
        let b = [row("x-variant", "m", "none", 1.0, (1.0, 1.0)), row("x-variant", "m", "distance", 0.5, (0.4, 0.6))];
        let (rows, bad) = compare_cells(&cells(&a), &cells(&b), 0.1, |_, _| Some(0));
        assert!(!bad, "{rows:?}");
        assert!(rows.iter().all(|r| r.verdict == "ok"));
        // Two experiments on one side: names must match, so nothing does.
        let b2 = [b[0].clone(), row("y", "m", "distance", 0.5, (0.4, 0.6))];
        let (rows, bad) = compare_cells(&cells(&a), &cells(&b2), 0.1, |_, _| Some(0));
        assert!(bad);
        assert_eq!(rows.iter().filter(|r| r.verdict == "MISSING in new").count(), 2);
        assert_eq!(rows.iter().filter(|r| r.verdict.starts_with("new cell")).count(), 2);
    }

    #[test]
    fn a_ratio_regresses_only_beyond_tolerance_and_noise() {
        let base = row("x", "m", "distance", 0.5, (0.48, 0.52));
        // 20 % slower with disjoint intervals: regressed.
        let slow = row("x", "m", "distance", 0.6, (0.58, 0.62));
        assert_eq!(judge(&base, &slow, Some(0), 0.1).verdict, "RATIO REGRESSED");
        // 20 % slower but the intervals overlap: noise.
        let noisy = row("x", "m", "distance", 0.6, (0.5, 0.7));
        assert_eq!(judge(&base, &noisy, Some(0), 0.1).verdict, "ok");
        // --no-timing.
        assert_eq!(judge(&base, &slow, Some(0), f64::INFINITY).verdict, "ok");
        // A NaN ratio is a difference, never "ok".
        let nan = row("x", "m", "distance", f64::NAN, (f64::NAN, f64::NAN));
        assert_eq!(judge(&base, &nan, Some(0), 0.1).verdict, "RATIO NOT A NUMBER");
        assert!(judge(&base, &nan, Some(0), 0.1).is_difference());
        // Faster beyond noise.
        let fast = row("x", "m", "distance", 0.4, (0.38, 0.42));
        assert_eq!(judge(&base, &fast, Some(0), 0.1).verdict, "ok (faster)");
    }

    #[test]
    fn counters_and_images_are_exact() {
        let base = row("x", "m", "distance", 0.5, (0.48, 0.52));
        let mut other = base.clone();
        other.triangle_tests = 7;
        let j = judge(&base, &other, Some(3), f64::INFINITY);
        assert_eq!(j.verdict, "COUNTERS CHANGED, IMAGE CHANGED");
        assert_eq!(j.counters_changed, "triangle_tests 0 -> 7");
        assert_eq!(judge(&base, &base, None, 0.1).verdict, "IMAGE UNREADABLE");
        let mut bigger = base.clone();
        bigger.width = 16;
        assert!(judge(&base, &bigger, Some(0), 0.1).verdict.starts_with("NOT COMPARABLE"));
    }
}
