//! Two runs cell by cell. Counters must be equal (they are deterministic, so any change is
//! reported exactly); images are diffed pixel by pixel; the speedup of each mode over its
//! reference is compared as a ratio (so drift between runs cancels), decided from the raw paired
//! samples in raw.csv, so anyone can recompute it: each round's log-ratio, Welch's t-test between
//! the two runs ([`super::significance`]), the p-values of one experiment's cells adjusted
//! together (Benjamini-Hochberg, false discovery rate [`ALPHA`]), and a minimum effect (the time
//! tolerance). Each cell is classed by its work: *algorithmic* (counters changed),
//! *constant-factor* (same counters, a significant time change beyond the tolerance), *noise*
//! (neither). An image change is always a failure, even when faster. Times are judged only
//! between runs of one machine fingerprint. A baseline cell missing from the new run is a
//! difference; cells only in the new run are listed.

use super::significance::{MIN_SAMPLES, benjamini_hochberg, log_ratios, welch};
use crate::results::folders::{load_cells, read_raw, run_folders};
use crate::results::limits::MIN_RELIABLE_SAMPLE_S;
use crate::results::manifest::{Fingerprint, NoiseFloor};
use crate::results::rows::{BY_KIND, COUNTER_NAMES, SummaryRow, named_counters};
use crate::results::{Manifest, RawRow};
use anyhow::Result;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The false discovery rate of the timing verdicts of one experiment's table.
pub const ALPHA: f64 = 0.05;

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
    /// The change of the cell's ratio: of the geometric mean of its per-round ratios where both
    /// runs have raw samples, else of the medians.
    pub ratio_change_pct: Option<f64>,
    /// `algorithmic`, `constant-factor` or `noise` (empty for unmatched cells).
    pub class: String,
    /// The Benjamini-Hochberg adjusted p-value of the time change (empty: not tested).
    pub p_adjusted: Option<f64>,
    /// Per-round samples of the cell in the baseline and the new run.
    pub samples_baseline: usize,
    pub samples_new: usize,
}

/// The timing evidence of one matched cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Relative change of the geometric-mean ratio (0.5: 50 % slower relative to the reference).
    pub effect: f64,
    /// Adjusted p-value; `None` with too few samples.
    pub p_adjusted: Option<f64>,
    pub samples_baseline: usize,
    pub samples_new: usize,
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
            class: String::new(),
            p_adjusted: None,
            samples_baseline: 0,
            samples_new: 0,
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
    // A run made before the tests were counted by ray kind has those columns 0: not a change.
    let both_by_kind = a.has_by_kind() && b.has_by_kind();
    with_pixels(a)
        .iter()
        .zip(with_pixels(b).iter())
        .filter(|(x, _)| both_by_kind || !BY_KIND.contains(&x.0))
        .filter(|(x, y)| x.1 != y.1)
        .map(|(x, y)| format!("{} {} -> {}", x.0, x.1, y.1))
        .collect()
}

/// The verdict on one matched pair of cells; `img` is the number of pixels their images differ
/// in (`None`: unreadable); `timing` the evidence from raw samples (`None`: times not judged, for
/// `--no-timing` or runs of two machines; see `why_not`).
pub fn judge(ra: &SummaryRow, rb: &SummaryRow, img: Option<u64>, timing: Option<Timing>, tol: f64) -> CompareRow {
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
    row.counters_changed = changed.join("; ");
    row.image_pixels_differing = img;
    let finite = ra.ratio_vs_ref.is_finite() && rb.ratio_vs_ref.is_finite();
    if !is_ref && !finite {
        row.verdict = "RATIO NOT A NUMBER".into();
        return row;
    }
    // Renders too short for their times to mean anything (see MIN_RELIABLE_SAMPLE_S): shown, not judged.
    let short = [ra.time_median_s, rb.time_median_s].iter().any(|&t| t < MIN_RELIABLE_SAMPLE_S);
    let timing = if short { None } else { timing };
    let median_change = rb.ratio_vs_ref / ra.ratio_vs_ref - 1.0;
    row.ratio_change_pct = (!is_ref).then(|| 100.0 * timing.map_or(median_change, |t| t.effect));
    if let Some(t) = timing {
        (row.p_adjusted, row.samples_baseline, row.samples_new) = (t.p_adjusted, t.samples_baseline, t.samples_new);
    }
    let significant = |t: &Timing| t.p_adjusted.is_some_and(|p| p <= ALPHA);
    let regressed = !is_ref && timing.is_some_and(|t| significant(&t) && t.effect > tol);
    let improved = !is_ref && timing.is_some_and(|t| significant(&t) && t.effect < -tol);
    row.class = if !changed.is_empty() {
        "algorithmic"
    } else if regressed || improved {
        "constant-factor"
    } else {
        "noise"
    }
    .into();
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
        let few = !is_ref && timing.is_some_and(|t| t.p_adjusted.is_none());
        verdict.push(if improved {
            "ok (faster)"
        } else if short && !is_ref && tol.is_finite() {
            "ok (timing not judged: renders under 10 ms)"
        } else if few {
            "ok (timing inconclusive: too few samples)"
        } else {
            "ok"
        });
    }
    row.verdict = verdict.join(", ");
    row
}

/// Per run folder, its raw samples by (mesh, mode): (round, seconds).
type RawIndex = HashMap<PathBuf, HashMap<(String, String), Vec<(u32, f64)>>>;

fn index_raw(cells: &[Cell]) -> Result<RawIndex> {
    let mut out: RawIndex = HashMap::new();
    for (_, dir) in cells {
        if out.contains_key(dir) {
            continue;
        }
        let mut m: HashMap<(String, String), Vec<(u32, f64)>> = HashMap::new();
        for r in read_raw(dir)? {
            let RawRow { mesh, mode, repetition, time_s, .. } = r;
            m.entry((mesh, mode)).or_default().push((repetition, time_s));
        }
        out.insert(dir.clone(), m);
    }
    Ok(out)
}

/// The log-ratios of a cell's rounds from a raw index.
fn cell_log_ratios(raw: &RawIndex, r: &SummaryRow, dir: &Path) -> Vec<f64> {
    let Some(m) = raw.get(dir) else { return Vec::new() };
    let get = |mode: &str| m.get(&(r.mesh.clone(), mode.to_string())).cloned().unwrap_or_default();
    log_ratios(&get(&r.reference), &get(&r.mode))
}

/// The timing evidence of every matched, non-reference pair (`pairs[i]` = (baseline cell, new
/// cell)), adjusted per experiment.
fn timings(pairs: &[(&Cell, &Cell)], raw_a: &RawIndex, raw_b: &RawIndex) -> Vec<Option<Timing>> {
    let tests: Vec<Option<(f64, f64, usize, usize)>> = pairs
        .iter()
        .map(|((ra, da), (rb, db))| {
            if ra.is_reference() {
                return None;
            }
            let (a, b) = (cell_log_ratios(raw_a, ra, da), cell_log_ratios(raw_b, rb, db));
            let w = welch(&a, &b);
            // The change is the geometric means' whatever the test can say: with too few rounds
            // for Welch's test it is still the change (it read +0.0 % while the ratio moved 4 %).
            let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
            let effect = match (mean(&a), mean(&b)) {
                (Some(x), Some(y)) => (y - x).exp() - 1.0,
                _ => f64::NAN,
            };
            Some((w.map_or(f64::NAN, |w| w.p), effect, a.len(), b.len()))
        })
        .collect();
    let mut adjusted: Vec<Option<f64>> = vec![None; pairs.len()];
    let experiments: Vec<&str> = {
        let mut e: Vec<&str> = pairs.iter().map(|p| p.0.0.experiment.as_str()).collect();
        e.sort();
        e.dedup();
        e
    };
    for e in experiments {
        let idx: Vec<usize> = (0..pairs.len())
            .filter(|&i| pairs[i].0.0.experiment == e && tests[i].is_some_and(|t| t.0.is_finite()))
            .collect();
        let p: Vec<f64> = idx.iter().map(|&i| tests[i].map_or(1.0, |t| t.0)).collect();
        for (k, q) in idx.iter().zip(benjamini_hochberg(&p)) {
            adjusted[*k] = Some(q);
        }
    }
    tests
        .iter()
        .zip(adjusted)
        .map(|(t, p)| {
            t.filter(|t| t.1.is_finite()).map(|(_, effect, na, nb)| Timing {
                effect,
                p_adjusted: p.filter(|_| na >= MIN_SAMPLES && nb >= MIN_SAMPLES),
                samples_baseline: na,
                samples_new: nb,
            })
        })
        .collect()
}

/// Compares two lists of cells; `raw` holds both sides' raw samples when times are to be
/// judged; `image_diff` counts the pixels two images (each a run folder and a path inside it)
/// differ in. Returns the rows and whether
/// anything is a difference.
pub fn compare_cells(
    a: &[Cell],
    b: &[Cell],
    tol: f64,
    raw: Option<(&RawIndex, &RawIndex)>,
    image_diff: impl Fn((&Path, &str), (&Path, &str)) -> Option<u64>,
) -> (Vec<CompareRow>, bool) {
    let rows_of = |v: &[Cell]| v.iter().map(|(r, _)| r.clone()).collect::<Vec<_>>();
    let key = cell_key(&rows_of(a), &rows_of(b));
    let pairs: Vec<(&Cell, &Cell)> =
        a.iter().filter_map(|ca| b.iter().find(|cb| key(&cb.0) == key(&ca.0)).map(|cb| (ca, cb))).collect();
    let times = match raw {
        Some((ra, rb)) if tol.is_finite() => timings(&pairs, ra, rb),
        _ => vec![None; pairs.len()],
    };
    let mut rows = Vec::new();
    for ca in a {
        match pairs.iter().position(|p| std::ptr::eq(p.0, ca)) {
            None => {
                let mut r = CompareRow::new(&ca.0, "MISSING in new".into());
                r.ratio_baseline = Some(ca.0.ratio_vs_ref);
                rows.push(r);
            }
            Some(i) => {
                let ((ra, da), (rb, db)) = pairs[i];
                let img = image_diff((da, &ra.image), (db, &rb.image));
                rows.push(judge(ra, rb, img, times[i], tol));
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

/// Pixels that differ between two PNGs, each a run folder and a path inside it, read without
/// following links (`None` if either cannot be read or sizes differ).
pub fn png_pixels_differing(a: (&Path, &str), b: (&Path, &str)) -> Option<u64> {
    use crate::results::input::read_image;
    let (x, y) = (read_image(a.0, a.1).ok()?, read_image(b.0, b.1).ok()?);
    (x.dimensions() == y.dimensions()).then(|| x.pixels().zip(y.pixels()).filter(|(p, q)| p != q).count() as u64)
}

/// What `compare` found, with what its timing verdicts rest on.
pub struct CompareReport {
    pub rows: Vec<CompareRow>,
    /// Any difference (exit 1).
    pub bad: bool,
    /// Why times were not judged (`None`: they were).
    pub timing_not_judged: Option<String>,
    /// The smallest change that counts: the time tolerance or the wider noise floor.
    pub min_effect: f64,
    /// Each side's noise floor (the A/A control), where it has one.
    pub noise_floors: (Option<NoiseFloor>, Option<NoiseFloor>),
    /// Each side's machine fingerprint id.
    pub fingerprints: (String, String),
    /// What a reader must know before reading the rows: runs of different experiment files
    /// paired by cell name, cells only one side has.
    pub notes: Vec<String>,
}

/// The experiments of a folder's runs: (name, sha256 of the file), sorted.
fn folder_experiments(dir: &Path) -> Result<Vec<(String, String)>> {
    let mut v: Vec<(String, String)> = run_folders(dir)?
        .iter()
        .map(|d| Manifest::read(d).map(|m| (m.experiment, m.experiment_sha256)))
        .collect::<Result<_>>()?;
    v.sort();
    Ok(v)
}

/// The notes of a comparison (see [`CompareReport::notes`]).
fn notes(base: &Path, new: &Path, rows: &[CompareRow]) -> Result<Vec<String>> {
    let (ea, eb) = (folder_experiments(base)?, folder_experiments(new)?);
    let names = |v: &[(String, String)]| v.iter().map(|e| e.0.clone()).collect::<Vec<_>>().join(", ");
    let mut out = Vec::new();
    if ea.iter().map(|e| &e.0).ne(eb.iter().map(|e| &e.0)) {
        out.push(format!(
            "the runs are of different experiments (baseline: {}; new: {}): their cells are paired by mesh and mode \
             name only",
            names(&ea),
            names(&eb)
        ));
    } else if ea != eb {
        out.push(format!(
            "the experiment files differ between the runs (same names, {}, other contents): cells are paired by name",
            names(&ea)
        ));
    }
    let only_new = rows.iter().filter(|r| r.verdict.starts_with("new cell")).count();
    if only_new > 0 {
        out.push(format!("{only_new} cells of the new run are not in the baseline: they are listed, not judged"));
    }
    let missing = rows.iter().filter(|r| r.verdict.starts_with("MISSING")).count();
    if missing > 0 {
        out.push(format!("{missing} cells of the baseline are missing from the new run (a difference)"));
    }
    Ok(out)
}

/// The fingerprint of a folder's runs, if they all share one, and its noise floor (the widest).
fn folder_facts(dir: &Path) -> Result<(Option<Fingerprint>, Option<NoiseFloor>)> {
    let manifests: Vec<Manifest> = run_folders(dir)?.iter().map(|d| Manifest::read(d)).collect::<Result<_>>()?;
    let fp = manifests.first().map(|m| m.fingerprint.clone()).filter(|f| manifests.iter().all(|m| m.fingerprint == *f));
    let floor = manifests.iter().filter_map(|m| m.noise_floor).reduce(|a, b| NoiseFloor {
        low: a.low.min(b.low),
        high: a.high.max(b.high),
        stable: a.stable && b.stable,
    });
    Ok((fp, floor))
}

/// Compares two run (or reproduce) folders.
pub fn compare_dirs_report(base: &Path, new: &Path, tol: f64) -> Result<CompareReport> {
    let (a, b) = (load_cells(base)?, load_cells(new)?);
    let ((fa, na), (fb, nb)) = (folder_facts(base)?, folder_facts(new)?);
    let id = |f: &Option<Fingerprint>| f.as_ref().map(Fingerprint::id).unwrap_or_default();
    let timing_not_judged = if !tol.is_finite() {
        Some("--no-timing".to_string())
    } else if id(&fa).is_empty() || id(&fb).is_empty() {
        Some("a run has no machine fingerprint (made before fingerprints existed)".to_string())
    } else if fa != fb {
        Some(format!("the runs come from two machines or builds (fingerprints {} and {})", id(&fa), id(&fb)))
    } else {
        None
    };
    // A run marked unstable (its A/A control's interval excludes 1) is still judged, but only
    // through its wider noise floor: withholding every verdict made 5-round runs on a busy
    // machine useless (3 of 8 were marked), and the floor already carries the instability.
    // A change smaller than either run's noise floor (the A/A control's spread) cannot be told
    // from the machine's noise: the minimum effect is the tolerance or the wider noise floor.
    let floor = [na, nb].iter().flatten().map(|n| n.half_width_pct() / 100.0).fold(0.0, f64::max);
    let min_effect = tol.max(floor);
    let (raw_a, raw_b) = (index_raw(&a)?, index_raw(&b)?);
    let raw = timing_not_judged.is_none().then_some((&raw_a, &raw_b));
    let (rows, bad) = compare_cells(&a, &b, min_effect, raw, png_pixels_differing);
    Ok(CompareReport {
        notes: notes(base, new, &rows)?,
        rows,
        bad,
        timing_not_judged,
        min_effect,
        noise_floors: (na, nb),
        fingerprints: (id(&fa), id(&fb)),
    })
}

/// [`compare_dirs_report`]'s rows and verdict.
pub fn compare_dirs(base: &Path, new: &Path, tol: f64) -> Result<(Vec<CompareRow>, bool)> {
    let r = compare_dirs_report(base, new, tol)?;
    Ok((r.rows, r.bad))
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
            time_median_s: 1.0,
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
        let (rows, bad) = compare_cells(&cells(&a), &cells(&b), 0.1, None, |_, _| Some(0));
        assert!(!bad, "{rows:?}");
        assert!(rows.iter().all(|r| r.verdict == "ok"));
        // Two experiments on one side: names must match, so nothing does.
        let b2 = [b[0].clone(), row("y", "m", "distance", 0.5, (0.4, 0.6))];
        let (rows, bad) = compare_cells(&cells(&a), &cells(&b2), 0.1, None, |_, _| Some(0));
        assert!(bad);
        assert_eq!(rows.iter().filter(|r| r.verdict == "MISSING in new").count(), 2);
        assert_eq!(rows.iter().filter(|r| r.verdict.starts_with("new cell")).count(), 2);
    }

    fn timing(effect: f64, p: Option<f64>) -> Option<Timing> {
        Some(Timing { effect, p_adjusted: p, samples_baseline: 5, samples_new: 5 })
    }

    #[test]
    fn a_ratio_regresses_only_when_significant_and_beyond_tolerance() {
        let base = row("x", "m", "distance", 0.5, (0.48, 0.52));
        let slow = row("x", "m", "distance", 0.75, (0.7, 0.8));
        let j = judge(&base, &slow, Some(0), timing(0.5, Some(0.001)), 0.1);
        assert_eq!((j.verdict.as_str(), j.class.as_str()), ("RATIO REGRESSED", "constant-factor"));
        // 50 % slower but not significant: noise.
        let j = judge(&base, &slow, Some(0), timing(0.5, Some(0.2)), 0.1);
        assert_eq!((j.verdict.as_str(), j.class.as_str()), ("ok", "noise"));
        // Significant but under the tolerance: noise.
        assert_eq!(judge(&base, &slow, Some(0), timing(0.05, Some(0.001)), 0.1).class, "noise");
        // Too few samples: says so, not a failure.
        assert!(judge(&base, &slow, Some(0), timing(0.5, None), 0.1).verdict.contains("too few samples"));
        // Times not judged (--no-timing, another machine).
        assert_eq!(judge(&base, &slow, Some(0), None, 0.1).verdict, "ok");
        // Faster beyond noise.
        let j = judge(&base, &slow, Some(0), timing(-0.3, Some(0.001)), 0.1);
        assert_eq!((j.verdict.as_str(), j.class.as_str()), ("ok (faster)", "constant-factor"));
        // A NaN ratio is a difference, never "ok".
        let nan = row("x", "m", "distance", f64::NAN, (f64::NAN, f64::NAN));
        assert_eq!(judge(&base, &nan, Some(0), None, 0.1).verdict, "RATIO NOT A NUMBER");
        assert!(judge(&base, &nan, Some(0), None, 0.1).is_difference());
    }

    #[test]
    fn an_image_change_fails_even_when_faster_and_changed_counters_are_algorithmic() {
        let base = row("x", "m", "distance", 0.5, (0.48, 0.52));
        let mut fast = row("x", "m", "distance", 0.3, (0.28, 0.32));
        let j = judge(&base, &fast, Some(7), timing(-0.4, Some(0.001)), 0.1);
        assert!(j.is_difference() && j.verdict.contains("IMAGE CHANGED"), "{j:?}");
        fast.cull_tests = 99;
        assert_eq!(judge(&base, &fast, Some(0), timing(-0.4, Some(0.001)), 0.1).class, "algorithmic");
    }

    #[test]
    fn counters_and_images_are_exact() {
        let base = row("x", "m", "distance", 0.5, (0.48, 0.52));
        let mut other = base.clone();
        other.triangle_tests = 7;
        let j = judge(&base, &other, Some(3), None, f64::INFINITY);
        assert_eq!(j.verdict, "COUNTERS CHANGED, IMAGE CHANGED");
        assert_eq!(j.counters_changed, "triangle_tests 0 -> 7");
        assert_eq!(judge(&base, &base, None, None, 0.1).verdict, "IMAGE UNREADABLE");
        let mut bigger = base.clone();
        bigger.width = 16;
        assert!(judge(&base, &bigger, Some(0), None, 0.1).verdict.starts_with("NOT COMPARABLE"));
    }
}
