//! Two runs cell by cell (issue 30: verdicts that see).
//!
//! - **Work**: counters must be equal (they are deterministic, any change is reported exactly);
//!   images are diffed pixel by pixel; an image change is always a difference, even when faster.
//! - **Time**, two quantities per cell, each from the raw samples (`analysis::cells`): its ratio
//!   to its reference (the median of per-round ratios; every cell but a reference), and its
//!   absolute time against the run's yardstick (every cell, references and accelerators
//!   included, so a slowdown of `none` or of code every mode shares is seen). For each, the shift
//!   between the runs' medians with a variance that adds the between-run noise `tau`, estimated
//!   from the comparison's own cells (`estimate::between_run_tau`, per kernel family, floored at
//!   what this machine measured: 0.4 % for ratios, 1 % for SIMD cells' ratios, 0.5 % for
//!   times); the yardstick's own move is not in it (see `judge_tests`). The p-values of all
//!   tests of the comparison are adjusted together (Benjamini-Hochberg, false discovery rate
//!   [`ALPHA`]).
//! - **Verdict** per cell: `slower` / `faster` (significant and beyond the minimum effect),
//!   `same` (the interval inside plus or minus the minimum effect), `inconclusive` (with the
//!   smallest change the comparison could detect at power 0.8), or `not judged (why)`: never an
//!   unexplained "ok". A cell whose rounds ran on a busy machine (another process's load) in
//!   more than a third of either run's rounds is inconclusive whatever its numbers. A ratio
//!   that moved only because its reference did is not the cell's evidence
//!   ([`attribute_to_references`]).
//! - **Shared change** per experiment (`shared`): the mean over its meshes of each mesh's median
//!   absolute-time shift, judged with the spread between meshes; a slowdown of code every cell
//!   runs shows there at a few percent where no single cell can. Cells whose own evidence agrees
//!   with it take its verdict (the rule: `compare/shared.rs`).
//! - Times are judged only between runs of one machine fingerprint. A baseline cell missing from
//!   the new run is a difference; cells only in the new run are listed, not judged.

use super::cells::{CellStats, TAU_FLOOR_TIME, cell_stats};
use super::estimate::{
    Location, Shift, TAU_FLOOR, TAU_FLOOR_SIMD, Verdict, between_run_tau, detectable, judge, rounds_to_detect, shift,
};
use super::image_diff::png_digest;
use super::significance::benjamini_hochberg;
use crate::results::folders::{load_cells, read_raw, run_folders};
use crate::results::manifest::Fingerprint;
use crate::results::rows::{BY_KIND, COUNTER_NAMES, SummaryRow, named_counters};
use crate::results::{Manifest, RawRow};
use anyhow::Result;
pub use shared::SharedChange;
use shared::{CellShift, shared_changes};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The false discovery rate of the timing verdicts of one comparison (every test of it, ratio
/// and time of every cell, adjusted together): 2 %. Simulated 25-cell tables of 5 rounds with the
/// noise of an idle machine (0.7 % a round; `compare/tests.rs`, `rates`): A/A comparisons with
/// any cell called slower or faster, 1 in 200 (5 %: 2 in 200, 1 %: 1 in 200); one cell made 5 %
/// slower, caught 468 times in 500 (5 %: 485, 1 %: 455). At 2 % noise a round only 14 % are:
/// then rounds, not the test's level, are what is missing, and the detectable effect says so.
pub const ALPHA: f64 = super::cells::FDR;

/// The default minimum effect: a change smaller than 3 % is not called slower or faster (at 2.5 %
/// one simulated A/A comparison in a hundred called a 2.45 % drift of a run's level faster).
pub const DEFAULT_MIN_EFFECT: f64 = 0.03;

/// How a comparison judges times.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// The smallest relative change that counts (0.025: 2.5 %).
    pub min_effect: f64,
    /// Whether times are judged at all (`--no-timing`: counters and images only).
    pub timing: bool,
    /// The false discovery rate (default [`ALPHA`]).
    pub fdr: f64,
    /// Judge the cells' instruction counts (summary.csv's `instructions`) instead of their times.
    pub instructions: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options { min_effect: DEFAULT_MIN_EFFECT, timing: true, fdr: ALPHA, instructions: false }
    }
}

/// The minimum effect for instruction counts: 0.1 % (a build against itself counts within
/// 0.001-0.005 %; rustc-perf's threshold is of this order).
pub const DEFAULT_MIN_EFFECT_INSTRUCTIONS: f64 = 0.001;

/// `--metric`: whether it asks for instruction counts (`instructions`) or times (`time`).
pub fn parse_metric(s: &str) -> Result<bool> {
    match s {
        "time" => Ok(false),
        "instructions" => Ok(true),
        other => anyhow::bail!("--metric {other:?}: time or instructions"),
    }
}

impl Options {
    /// The options of a comparison of `instructions` or times, with a minimum effect if given.
    pub fn for_metric(instructions: bool, min_effect: Option<f64>, timing: bool) -> Options {
        let default = if instructions { DEFAULT_MIN_EFFECT_INSTRUCTIONS } else { DEFAULT_MIN_EFFECT };
        Options { min_effect: min_effect.unwrap_or(default), timing, instructions, ..Default::default() }
    }
}

/// A pair's row judged by its instruction counts (`--metric instructions`), unless it is
/// already not judged (the cells are not comparable).
fn judge_row_counts(row: &mut CompareRow, ra: &SummaryRow, rb: &SummaryRow, min_effect: f64) {
    match (ra.instructions, rb.instructions) {
        _ if !row.not_judged.is_empty() => {}
        // No render runs on no instructions: a 0 is a count that was not made (and a ratio to it
        // means nothing).
        (Some(0), _) | (_, Some(0)) => row.not_judged = "an instruction count of 0 (not a counted render)".into(),
        (Some(x), Some(y)) => row.instructions = Some(judge_counts(x, y, min_effect)),
        _ => row.not_judged = "no instruction count in both runs (`run --metric instructions` counts them)".into(),
    }
}

/// The judgment of two instruction counts: deterministic, so the change itself with no
/// interval; slower or faster beyond `min_effect`, else the same.
fn judge_counts(a: u64, b: u64, min_effect: f64) -> Timing {
    let change = b as f64 / a.max(1) as f64 - 1.0;
    let verdict = if change > min_effect {
        Verdict::Slower
    } else if change < -min_effect {
        Verdict::Faster
    } else {
        Verdict::Same
    };
    let p = if verdict == Verdict::Same { 1.0 } else { 0.0 };
    Timing {
        change_pct: 100.0 * change,
        low_pct: 100.0 * change,
        high_pct: 100.0 * change,
        p,
        p_adjusted: p,
        detectable_pct: 100.0 * min_effect,
        rounds_to_detect: Some(1),
        verdict,
        caveat: String::new(),
        rounds_baseline: 1,
        rounds_new: 1,
        busy_rounds_baseline: 0,
        busy_rounds_new: 0,
    }
}

/// One timing quantity of a cell, judged.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Timing {
    /// The change, percent (new over baseline, minus 1).
    pub change_pct: f64,
    /// Its 95 % interval, percent.
    pub low_pct: f64,
    pub high_pct: f64,
    pub p: f64,
    pub p_adjusted: f64,
    /// The smallest change this comparison detects at power 0.8, percent.
    pub detectable_pct: f64,
    /// The rounds each run would need for this comparison to detect the minimum effect
    /// (`estimate::rounds_to_detect`; `None`: the between-run noise alone is wider, so no number
    /// of rounds would).
    pub rounds_to_detect: Option<u32>,
    pub verdict: Verdict,
    /// Why the verdict is inconclusive whatever the numbers (a busy machine), or empty.
    pub caveat: String,
    pub rounds_baseline: usize,
    pub rounds_new: usize,
    pub busy_rounds_baseline: usize,
    pub busy_rounds_new: usize,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CompareRow {
    pub experiment: String,
    pub mesh: String,
    pub mode: String,
    /// `slower`, `faster`, `same`, `inconclusive`, or `not-judged`: the timing verdict.
    pub verdict: String,
    /// What differs in the work (`counters changed`, `image changed`, `missing in new`, ...):
    /// each is a difference (exit 1), whatever the time did.
    pub differences: Vec<String>,
    /// Why times were not judged (empty when they were).
    pub not_judged: String,
    /// `algorithmic` (counters changed), `constant-factor` (same counters, slower or faster),
    /// `noise` (neither), or empty for unmatched cells.
    pub class: String,
    pub counters_changed: String,
    pub image_pixels_differing: Option<u64>,
    pub ratio_baseline: Option<f64>,
    pub ratio_new: Option<f64>,
    /// The ratio to the reference (`None` for a reference cell or when not judged).
    pub ratio: Option<Timing>,
    /// The time against the yardstick (`None` when a run has no yardstick or not judged).
    pub time: Option<Timing>,
    /// The instruction count (`--metric instructions`; `None` otherwise or without counts).
    pub instructions: Option<Timing>,
    /// The experiment's shared change, percent, when the time verdict rests on it (`shared`).
    pub shared_pct: Option<f64>,
    /// The reference's own time change, percent, when this cell's ratio moved only because its
    /// reference did ([`attribute_to_references`]): the ratio's verdict is then not the cell's.
    pub reference_moved_pct: Option<f64>,
}

impl CompareRow {
    fn new(r: &SummaryRow) -> CompareRow {
        CompareRow {
            experiment: r.experiment.clone(),
            mesh: r.mesh.clone(),
            mode: r.mode.clone(),
            verdict: "not-judged".into(),
            differences: Vec::new(),
            not_judged: String::new(),
            class: String::new(),
            counters_changed: String::new(),
            image_pixels_differing: None,
            ratio_baseline: None,
            ratio_new: None,
            ratio: None,
            time: None,
            instructions: None,
            shared_pct: None,
            reference_moved_pct: None,
        }
    }

    /// Whether this row fails the comparison: a difference in the work, or slower.
    pub fn is_difference(&self) -> bool {
        !self.differences.is_empty() || self.verdict == "slower"
    }

    /// The ratio as evidence of this cell: none when it moved only because its reference did
    /// ([`attribute_to_references`]).
    pub fn own_ratio(&self) -> Option<&Timing> {
        self.ratio.as_ref().filter(|_| self.reference_moved_pct.is_none())
    }

    /// Whether the cell's time was judged (slower, faster, same or inconclusive).
    pub fn judged(&self) -> bool {
        self.verdict != "not-judged"
    }

    /// The verdict as a table shows it: the differences, then the timing verdict with its
    /// evidence or the reason it was not judged.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = self.differences.iter().map(|d| d.to_uppercase()).collect();
        let t = match (self.verdict.as_str(), self.own_ratio(), self.time.as_ref()) {
            ("not-judged", ..) => format!("not judged ({})", self.not_judged),
            (v, r, t) => {
                let caveat = [r, t].iter().flat_map(|x| x.iter()).map(|x| x.caveat.clone()).find(|c| !c.is_empty());
                match (v, caveat) {
                    ("inconclusive", Some(c)) => format!("inconclusive ({c})"),
                    ("inconclusive", None) => {
                        let d = [r, t].iter().flat_map(|x| x.iter()).map(|x| x.detectable_pct).fold(0.0, f64::max);
                        format!("inconclusive (could detect {d:.1} %)")
                    }
                    (v, _) => match self.shared_pct {
                        Some(p) => format!("{v} (with its experiment's shared change, {p:+.1} %)"),
                        None => v.to_string(),
                    },
                }
            }
        };
        let t = match (self.reference_moved_pct, &self.ratio) {
            (Some(p), Some(r)) if self.verdict != "not-judged" => {
                let why = if self.verdict == "same" {
                    format!("its ratio {:+.1} % only because its reference moved {p:+.1} %", r.change_pct)
                } else {
                    format!("its ratio {:+.1} %, what its reference's move of {p:+.1} % alone gives", r.change_pct)
                };
                match t.strip_suffix(')') {
                    Some(head) => format!("{head}; {why})"),
                    None => format!("{t} ({why})"),
                }
            }
            _ => t,
        };
        parts.push(t);
        parts.join(", ")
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

/// Each run folder's raw samples (what the timing verdicts are computed from).
pub type RawIndex = HashMap<PathBuf, Vec<RawRow>>;

fn index_raw(cells: &[Cell]) -> Result<RawIndex> {
    let mut out = RawIndex::new();
    for (_, dir) in cells {
        if !out.contains_key(dir) {
            out.insert(dir.clone(), read_raw(dir)?);
        }
    }
    Ok(out)
}

/// The kernel family a cell's between-run noise is pooled over (SIMD cells move between runs
/// more than scalar ones, accelerators otherwise again).
fn family(r: &SummaryRow) -> String {
    if matches!(r.mode_kind.as_str(), "bvh" | "embree") { "accelerator".into() } else { r.kernel.clone() }
}

/// The median log-time of the yardstick of `mesh` in a run's raw rows.
fn yardstick_level(raw: &[RawRow], mesh: &str) -> Option<f64> {
    let v: Vec<f64> = raw
        .iter()
        .filter(|r| r.mesh == mesh && r.mode == crate::results::labels::YARDSTICK && r.time_s > 0.0)
        .map(|r| r.time_s.ln())
        .collect();
    super::estimate::locate(&v).map(|l| l.estimate)
}

/// One test before the multiplicity correction.
struct Test {
    pair: usize,
    time: bool,
    a: Location,
    b: Location,
    family: String,
    /// The mesh's yardstick move between the runs (a log, 0 without yardsticks; times only).
    yard: f64,
    busy: (usize, usize),
}

/// The paired cells' timing stats, when times are judged.
struct Stats {
    a: CellStats,
    b: CellStats,
    yard_shift: Option<f64>,
}

/// Why a pair's times cannot be judged, or its stats.
fn pair_stats(ca: &Cell, cb: &Cell, raw: (&RawIndex, &RawIndex)) -> Result<Stats, String> {
    let ((ra, da), (rb, db)) = (ca, cb);
    let (xa, xb) = (raw.0.get(da).map_or(&[][..], Vec::as_slice), raw.1.get(db).map_or(&[][..], Vec::as_slice));
    let a = cell_stats(xa, &ra.mesh, &ra.mode, &ra.reference).ok_or("no raw samples in the baseline")?;
    let b = cell_stats(xb, &rb.mesh, &rb.mode, &rb.reference).ok_or("no raw samples in the new run")?;
    // The fastest of two passes is not a sample of one: another quantity, not a change of this.
    if a.passes != b.passes {
        let (pa, pb) = (a.passes, b.passes);
        return Err(format!("timed with {pa} and {pb} passes a round (the fastest kept): another quantity"));
    }
    if a.rounds < 2 || b.rounds < 2 {
        return Err(format!("{} and {} rounds: a run needs 2 or more to show its spread", a.rounds, b.rounds));
    }
    let yard_shift = yardstick_level(xb, &rb.mesh).zip(yardstick_level(xa, &ra.mesh)).map(|(y, x)| y - x);
    Ok(Stats { a, b, yard_shift })
}

/// The timing verdicts of every judged test: tau per (quantity, family), shifts, the
/// multiplicity correction, the verdicts.
fn judge_tests(tests: &[Test], opts: &Options) -> Vec<Timing> {
    // Each side's median scale, a floor for any one cell's (a spuriously tight MAD of few rounds).
    let floor_of = |time: bool, pick: fn(&Test) -> &Location| {
        let mut v: Vec<f64> =
            tests.iter().filter(|t| t.time == time).map(|t| pick(t).scale).filter(|s| s.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0) * 0.25
    };
    let floors = |time: bool| (floor_of(time, |t| &t.a), floor_of(time, |t| &t.b));
    let (fr, ft) = (floors(false), floors(true));
    let w = |t: &Test| {
        let f = if t.time { ft } else { fr };
        t.a.se(f.0).powi(2) + t.b.se(f.1).powi(2)
    };
    let mut taus: HashMap<(bool, String), f64> = HashMap::new();
    for t in tests {
        let key = (t.time, t.family.clone());
        if taus.contains_key(&key) {
            continue;
        }
        let of = |same_family: bool| -> Vec<(f64, f64)> {
            tests
                .iter()
                .filter(|u| u.time == t.time && (!same_family || u.family == t.family))
                .map(|u| (u.b.estimate - u.a.estimate, w(u)))
                .collect()
        };
        let fam = of(true);
        let cells = if fam.len() >= 4 { fam } else { of(false) };
        let floor = match (t.time, t.family.as_str()) {
            (true, _) => TAU_FLOOR_TIME,
            (false, "simd") => TAU_FLOOR_SIMD,
            (false, _) => TAU_FLOOR,
        };
        taus.insert(key, between_run_tau(&cells).max(floor));
    }
    // The yardstick's own move between the runs is not in a time's variance: over the 15 pairs
    // of six idle table2 runs of one build (525 cells), a cell's time against the yardstick moved
    // with a slope of 0.03 on the yardstick's move (correlation 0.06; its absolute time: 0.95),
    // its SD 1.7 % where the yardstick moved under 1 % and 2.2 % where it moved over 4 %. Counting
    // half the move (as this did until 2026-12-24) hid real changes and called no A/A cell fewer.
    let tau_of = |t: &Test| taus[&(t.time, t.family.clone())];
    let f_of = |t: &Test| {
        let f = if t.time { ft } else { fr };
        f.0.max(f.1)
    };
    let shifts: Vec<Shift> = tests.iter().map(|t| shift(&t.a, &t.b, tau_of(t), f_of(t))).collect();
    let adjusted = benjamini_hochberg(&shifts.iter().map(|s| s.p).collect::<Vec<_>>());
    let min = opts.min_effect.ln_1p();
    let alpha_one = opts.fdr / tests.len().max(1) as f64;
    let pct = |x: f64| 100.0 * x.exp_m1();
    tests
        .iter()
        .zip(shifts.iter().zip(adjusted))
        .map(|(t, (s, q))| {
            let caveat = if t.busy.0 + t.busy.1 > 0 {
                format!(
                    "machine busy: {} of {} and {} of {} rounds ran beside another process's load",
                    t.busy.0, t.a.n, t.busy.1, t.b.n
                )
            } else {
                String::new()
            };
            let verdict = if caveat.is_empty() { judge(s, q, opts.fdr, min) } else { Verdict::Inconclusive };
            Timing {
                change_pct: pct(s.d),
                low_pct: pct(s.low),
                high_pct: pct(s.high),
                p: s.p,
                p_adjusted: q,
                detectable_pct: pct(detectable(s.sd, alpha_one)),
                rounds_to_detect: rounds_to_detect(&t.a, &t.b, tau_of(t), f_of(t), min, alpha_one),
                verdict,
                caveat,
                rounds_baseline: t.a.n,
                rounds_new: t.b.n,
                busy_rounds_baseline: t.busy.0,
                busy_rounds_new: t.busy.1,
            }
        })
        .collect()
}

/// Marks the cells whose ratio moved only because their reference did (`reference_moved_pct`),
/// so that a slower `none` is not read as every cell against it faster (nor a faster one as
/// them slower): the ratio is called slower or faster; the reference's own time is called the
/// other way; the ratio's interval holds the move the reference's change alone gives it
/// (`1 / (1 + change) - 1`); and the cell's own time is judged, not called with the ratio, and
/// its interval holds 0. The ratio keeps its verdict (the speedup did change); the cell's verdict
/// is then its time's ([`CompareRow::own_ratio`]). `references[i]`: the row of cell `i`'s
/// reference, when it has one in the comparison.
fn attribute_to_references(rows: &mut [CompareRow], references: &[Option<usize>]) {
    for (i, by) in references.iter().enumerate() {
        let Some(by) = *by else { continue };
        let (Some(ratio), Some(reference)) = (rows[i].ratio.as_ref(), rows[by].time.as_ref()) else { continue };
        let Some(against) = ratio.verdict.opposite() else { continue };
        let implied = 100.0 * (1.0 / (1.0 + reference.change_pct / 100.0) - 1.0);
        // The cell's own time is there, not called with the ratio, and its interval holds no change.
        let own_time_still = rows[i]
            .time
            .as_ref()
            .is_some_and(|t| t.verdict != ratio.verdict && (t.low_pct..=t.high_pct).contains(&0.0));
        if reference.verdict == against && (ratio.low_pct..=ratio.high_pct).contains(&implied) && own_time_still {
            rows[i].reference_moved_pct = Some(reference.change_pct);
        }
    }
}

/// The combined timing verdict of a cell's quantities: slower if any is, faster if any is and
/// none slower, same if all are, else inconclusive.
fn combine(ts: &[&Timing]) -> Verdict {
    if ts.iter().any(|t| t.verdict == Verdict::Slower) {
        Verdict::Slower
    } else if ts.iter().any(|t| t.verdict == Verdict::Faster) {
        Verdict::Faster
    } else if !ts.is_empty() && ts.iter().all(|t| t.verdict == Verdict::Same) {
        Verdict::Same
    } else {
        Verdict::Inconclusive
    }
}

/// The work part of a pair's row: comparability, counters, image.
/// `img` is the PNGs' pixel diff (`None`: either unreadable), `digests` each side's
/// `image_sha256` (from its PNG where summary.csv has none; empty when neither).
fn work_row(ra: &SummaryRow, rb: &SummaryRow, img: Option<u64>, digests: (&str, &str)) -> CompareRow {
    let mut row = CompareRow::new(ra);
    row.ratio_baseline = Some(ra.ratio_vs_ref);
    row.ratio_new = Some(rb.ratio_vs_ref);
    if (ra.width, ra.height, ra.triangles) != (rb.width, rb.height, rb.triangles) {
        row.differences.push(format!(
            "not comparable: {}x{}, {} triangles against {}x{}, {} triangles",
            ra.width, ra.height, ra.triangles, rb.width, rb.height, rb.triangles
        ));
        row.not_judged = "the cells are not comparable".into();
        return row;
    }
    // Paired by name, but measured another way: a ratio to another reference, another full
    // triangle test, kernel or thread count is another quantity, not a change of this one.
    let design = [
        ("reference", &ra.reference, &rb.reference),
        ("triangle test", &ra.triangle_test, &rb.triangle_test),
        ("kernel", &ra.kernel, &rb.kernel),
        ("condition", &ra.condition, &rb.condition),
    ];
    let mut other: Vec<String> = design
        .iter()
        // Empty: a run made before the field existed (not a difference).
        .filter(|(_, a, b)| a != b && !a.is_empty() && !b.is_empty())
        .map(|(what, a, b)| {
            format!(
                "{what} {} against {}",
                crate::results::escape::excerpt(a, 40),
                crate::results::escape::excerpt(b, 40)
            )
        })
        .collect();
    if ra.threads != rb.threads {
        other.push(format!("{} threads against {}", ra.threads, rb.threads));
    }
    if !other.is_empty() {
        row.differences.push(format!("not comparable: {}", other.join(", ")));
        row.not_judged = "the cells are measured differently".into();
        return row;
    }
    let changed = changed_counters(ra, rb);
    row.counters_changed = changed.join("; ");
    if !changed.is_empty() {
        row.differences.push("counters changed".into());
    }
    row.image_pixels_differing = img;
    // Without a readable PNG on both sides (a copy that keeps no renders), the renders' digests.
    let (ha, hb) = digests;
    match img {
        Some(0) => {}
        Some(_) => row.differences.push("image changed".into()),
        None if !ha.is_empty() && ha == hb => row.image_pixels_differing = Some(0),
        None if !ha.is_empty() && !hb.is_empty() => row.differences.push("image changed".into()),
        None => row.differences.push("image unreadable".into()),
    }
    if !(ra.is_reference() || ra.ratio_vs_ref.is_finite() && rb.ratio_vs_ref.is_finite()) {
        row.differences.push("ratio not a number".into());
    }
    row.class = if changed.is_empty() { "noise" } else { "algorithmic" }.into();
    row
}

/// The timing tests of pair `pair` (its ratio, and its time against the yardstick), from its
/// cells' statistics; a reference cell without yardsticks is marked not judged in `row`.
fn timing_tests(pair: usize, ra: &SummaryRow, s: &Stats, row: &mut CompareRow) -> Vec<Test> {
    // Busy rounds left out of an estimate are no caveat; busy rounds that could not be (too
    // many) make the cell's timing inconclusive.
    let unexcluded = |c: &CellStats| if c.busy_left_out { 0 } else { c.busy_rounds };
    let busy = (unexcluded(&s.a), unexcluded(&s.b));
    let mut tests = Vec::new();
    if let (Some(x), Some(y)) = (s.a.ratio, s.b.ratio) {
        tests.push(Test { pair, time: false, a: x, b: y, family: family(ra), yard: 0.0, busy });
    }
    match (s.a.vs_yardstick, s.b.vs_yardstick) {
        (Some(x), Some(y)) => {
            let yard = s.yard_shift.unwrap_or(0.0);
            tests.push(Test { pair, time: true, a: x, b: y, family: family(ra), yard, busy });
        }
        _ if ra.is_reference() => {
            row.not_judged =
                "a reference cell's time needs a yardstick in both runs (runs made before it have none)".into();
        }
        _ => {}
    }
    tests
}

/// [`compare_all`]'s rows.
pub fn compare_cells(
    a: &[Cell],
    b: &[Cell],
    raw: Result<(&RawIndex, &RawIndex), String>,
    opts: &Options,
    image_diff: impl Fn((&Path, &str), (&Path, &str)) -> Option<u64>,
) -> Vec<CompareRow> {
    compare_all(a, b, raw, opts, image_diff).0
}

/// Each experiment's shared change from the judged time tests, and the verdicts of the cells
/// that take it (`shared`).
fn apply_shared(rows: &mut [CompareRow], tests: &[Test], opts: &Options) -> Vec<SharedChange> {
    let cells: Vec<CellShift> = tests
        .iter()
        .filter(|t| t.time)
        .map(|t| CellShift {
            experiment: &rows[t.pair].experiment,
            mesh: &rows[t.pair].mesh,
            d: t.b.estimate - t.a.estimate,
            yard: t.yard,
            busy: rows[t.pair].time.as_ref().is_some_and(|x| !x.caveat.is_empty()),
        })
        .collect();
    let shared = shared_changes(&cells, opts.fdr, opts.min_effect.ln_1p());
    for s in &shared {
        let Some((v, against)) = s.verdict.and_then(|v| Some((v, v.opposite()?))) else { continue };
        for row in rows.iter_mut().filter(|r| r.experiment == s.experiment && !s.left_out.contains(&r.mesh)) {
            if row.reference_moved_pct.is_none() && row.ratio.as_ref().is_some_and(|r| r.verdict == against) {
                continue;
            }
            let Some(t) = row.time.as_mut() else { continue };
            if t.verdict == Verdict::Inconclusive
                && t.caveat.is_empty()
                && (t.change_pct > 0.0) == (s.change_pct > 0.0)
                && (t.low_pct..=t.high_pct).contains(&s.change_pct)
            {
                t.verdict = v;
                row.shared_pct = Some(s.change_pct);
            }
        }
    }
    shared
}

/// Compares two lists of cells; `raw` holds both sides' raw samples when times are to be
/// judged (`None`: `why_not` says why not); `image_diff` counts the pixels two images (each a
/// run folder and a path inside it) differ in. Returns the rows in the baseline's order, then
/// the new run's cells the baseline lacks, and each experiment's shared change (`shared`; none
/// when times are not judged or instructions are).
pub fn compare_all(
    a: &[Cell],
    b: &[Cell],
    raw: Result<(&RawIndex, &RawIndex), String>,
    opts: &Options,
    image_diff: impl Fn((&Path, &str), (&Path, &str)) -> Option<u64>,
) -> (Vec<CompareRow>, Vec<SharedChange>) {
    let rows_of = |v: &[Cell]| v.iter().map(|(r, _)| r.clone()).collect::<Vec<_>>();
    let key = cell_key(&rows_of(a), &rows_of(b));
    let mut rows = Vec::new();
    let mut tests: Vec<Test> = Vec::new();
    for ca in a {
        let Some(cb) = b.iter().find(|cb| key(&cb.0) == key(&ca.0)) else {
            let mut r = CompareRow::new(&ca.0);
            r.ratio_baseline = Some(ca.0.ratio_vs_ref);
            r.differences.push("missing in new".into());
            r.not_judged = "the cell is missing from the new run".into();
            rows.push(r);
            continue;
        };
        let ((ra, da), (rb, db)) = (ca, cb);
        let img = image_diff((da, &ra.image), (db, &rb.image));
        // Without a pixel diff: each side's PNG where it reads (its digest must be summary.csv's,
        // when that has one), else summary.csv's digest.
        let mut disagree = false;
        let mut digest = |r: &SummaryRow, d: &Path| {
            let png = if img.is_none() { png_digest(d, &r.image).unwrap_or_default() } else { String::new() };
            disagree |= !png.is_empty() && !r.image_sha256.is_empty() && png != r.image_sha256;
            if png.is_empty() { r.image_sha256.clone() } else { png }
        };
        let (ha, hb) = (digest(ra, da), digest(rb, db));
        let mut row = work_row(ra, rb, img, (&ha, &hb));
        if disagree {
            row.differences.push("image and its digest in summary.csv disagree".into());
        }
        if opts.instructions && opts.timing {
            judge_row_counts(&mut row, ra, rb, opts.min_effect);
            rows.push(row);
            continue;
        }
        let stats = match (&raw, row.not_judged.is_empty()) {
            (Err(why), _) => Err(why.clone()),
            (Ok(_), false) => Err(row.not_judged.clone()),
            (Ok(r), true) => pair_stats(ca, cb, *r),
        };
        match stats {
            Err(why) => row.not_judged = why,
            Ok(s) => tests.extend(timing_tests(rows.len(), ra, &s, &mut row)),
        }
        rows.push(row);
    }
    if opts.timing {
        for (t, timing) in tests.iter().zip(judge_tests(&tests, opts)) {
            let row = &mut rows[t.pair];
            if t.time { row.time = Some(timing) } else { row.ratio = Some(timing) }
        }
    }
    // Each baseline cell's reference among the rows (which are, so far, the baseline's cells).
    let references: Vec<Option<usize>> = a
        .iter()
        .enumerate()
        .map(|(i, (r, dir))| {
            let of = |x: &SummaryRow| x.experiment == r.experiment && x.mesh == r.mesh && x.mode == r.reference;
            a.iter().position(|(x, d)| of(x) && d == dir).filter(|&j| j != i)
        })
        .collect();
    // Before the shared change (whose cells must not be kept from it by a ratio that moved with
    // its reference), and again after it (a reference it made slower or faster).
    attribute_to_references(&mut rows, &references);
    let shared = if opts.timing && !opts.instructions { apply_shared(&mut rows, &tests, opts) } else { Vec::new() };
    attribute_to_references(&mut rows, &references);
    for row in &mut rows {
        let ts: Vec<&Timing> = row.own_ratio().into_iter().chain(&row.time).chain(&row.instructions).collect();
        let v = (!ts.is_empty()).then(|| combine(&ts));
        let Some(v) = v else {
            if row.not_judged.is_empty() {
                row.not_judged = if opts.timing { "no timing quantity both runs have" } else { "--no-timing" }.into();
            }
            continue;
        };
        row.not_judged.clear();
        row.verdict = v.word().into();
        if row.class == "noise" && matches!(v, Verdict::Slower | Verdict::Faster) {
            row.class = "constant-factor".into();
        }
    }
    for (rb, _) in b {
        if !a.iter().any(|(ra, _)| key(ra) == key(rb)) {
            let mut r = CompareRow::new(rb);
            r.ratio_new = Some(rb.ratio_vs_ref);
            r.not_judged = "new cell, not in the baseline".into();
            rows.push(r);
        }
    }
    (rows, shared)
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
    /// Each experiment's shared change (`shared`).
    pub shared: Vec<SharedChange>,
    /// Any difference or a slower shared change (exit 1).
    pub bad: bool,
    /// Why times were not judged at all (`None`: they were, cell by cell).
    pub timing_not_judged: Option<String>,
    pub options: Options,
    /// Each side's machine fingerprint id.
    pub fingerprints: (String, String),
    /// What a reader must know before reading the rows: runs of different experiment files
    /// paired by cell name, cells only one side has.
    pub notes: Vec<String>,
}

impl CompareReport {
    /// `judged N of M cells: ...`, the last line of every output.
    pub fn tally(&self) -> String {
        let n = |v: &str| self.rows.iter().filter(|r| r.verdict == v).count();
        let judged = self.rows.iter().filter(|r| r.judged()).count();
        format!(
            "judged {judged} of {} cells: {} slower, {} faster, {} same, {} inconclusive, {} not judged; {} with a \
             difference in the work",
            self.rows.len(),
            n("slower"),
            n("faster"),
            n("same"),
            n("inconclusive"),
            self.rows.len() - judged,
            self.rows.iter().filter(|r| !r.differences.is_empty()).count()
        )
    }

    /// What it would take to see the minimum effect in the judged cells that could not: for each,
    /// the fewest rounds a run with which one of its timed quantities would detect it
    /// (`Timing::rounds_to_detect`), or none when between-run noise alone is wider in all of them.
    /// `None` when every judged cell could already detect it, or nothing was timed.
    pub fn rounds_hint(&self) -> Option<String> {
        let min_pct = 100.0 * self.options.min_effect;
        let mut need: Vec<u32> = Vec::new();
        let mut out_of_reach = 0;
        for row in self.rows.iter().filter(|r| r.judged() && r.instructions.is_none()) {
            let ts: Vec<&Timing> = row.ratio.iter().chain(&row.time).filter(|t| t.caveat.is_empty()).collect();
            if ts.is_empty() || ts.iter().any(|t| t.detectable_pct <= min_pct) {
                continue;
            }
            match ts.iter().filter_map(|t| t.rounds_to_detect).min() {
                Some(n) => need.push(n),
                None => out_of_reach += 1,
            }
        }
        if need.is_empty() && out_of_reach == 0 {
            return None;
        }
        need.sort_unstable();
        // 3 %, 2.5 %, 1.25 %: as many decimals as the effect has, up to 2.
        let effect = format!("{min_pct:.2}");
        let effect = effect.trim_end_matches('0').trim_end_matches('.');
        let mut s = format!(
            "to detect {effect} % in the {} judged cells whose tests could not (busy ones left aside): ",
            need.len() + out_of_reach
        );
        if let (Some(lo), Some(hi)) = (need.first(), need.last()) {
            let cap = |n: u32| {
                if n >= super::estimate::MAX_ROUNDS_TO_DETECT { format!("{n} or more") } else { n.to_string() }
            };
            s += &format!(
                "{} of them with {} to {} rounds a run (median {}), from these runs' spread",
                need.len(),
                cap(*lo),
                cap(*hi),
                cap(need[(need.len() - 1) / 2])
            );
        }
        if out_of_reach > 0 {
            s += &format!(
                "{}{out_of_reach} with no number of rounds: their between-run noise alone is too wide to detect it \
                 at this comparison's level (cullbench ab pairs the builds process by process)",
                if need.is_empty() { "" } else { "; " }
            );
        }
        Some(s)
    }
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
    let unreadable = rows.iter().filter(|r| r.differences.iter().any(|d| d == "image unreadable")).count();
    if unreadable > 0 {
        out.push(format!(
            "{unreadable} cells' images could not be read, and summary.csv holds no digest of them on both sides (a \
             copy that keeps no renders, made before digests): `cullbench report --renders FOLDER` draws them again \
             and, run with the folder's own build, records their digests"
        ));
    }
    let only_new = rows.iter().filter(|r| r.not_judged.starts_with("new cell")).count();
    if only_new > 0 {
        out.push(format!("{only_new} cells of the new run are not in the baseline: they are listed, not judged"));
    }
    let missing = rows.iter().filter(|r| r.differences.iter().any(|d| d == "missing in new")).count();
    if missing > 0 {
        out.push(format!("{missing} cells of the baseline are missing from the new run (a difference)"));
    }
    Ok(out)
}

/// The fingerprint of a folder's runs, if they all share one.
fn folder_fingerprint(dir: &Path) -> Result<Option<Fingerprint>> {
    let manifests: Vec<Manifest> = run_folders(dir)?.iter().map(|d| Manifest::read(d)).collect::<Result<_>>()?;
    Ok(manifests.first().map(|m| m.fingerprint.clone()).filter(|f| manifests.iter().all(|m| m.fingerprint == *f)))
}

/// Compares two run (or reproduce) folders.
pub fn compare_dirs_report(base: &Path, new: &Path, opts: &Options) -> Result<CompareReport> {
    let (a, b) = (load_cells(base)?, load_cells(new)?);
    let (fa, fb) = (folder_fingerprint(base)?, folder_fingerprint(new)?);
    let id = |f: &Option<Fingerprint>| f.as_ref().map(Fingerprint::id).unwrap_or_default();
    let timing_not_judged = if !opts.timing {
        Some("--no-timing".to_string())
    } else if opts.instructions {
        // Counts are the binary's, not the machine's: comparable across machines.
        None
    } else if id(&fa).is_empty() || id(&fb).is_empty() {
        Some("a run has no machine fingerprint (made before fingerprints existed)".to_string())
    } else if fa != fb {
        Some(format!("the runs come from two machines or builds (fingerprints {} and {})", id(&fa), id(&fb)))
    } else {
        None
    };
    let (raw_a, raw_b) = (index_raw(&a)?, index_raw(&b)?);
    let raw = match &timing_not_judged {
        None => Ok((&raw_a, &raw_b)),
        Some(why) => Err(why.clone()),
    };
    let (rows, shared) = compare_all(&a, &b, raw, opts, png_pixels_differing);
    Ok(CompareReport {
        notes: notes(base, new, &rows)?,
        bad: rows.iter().any(CompareRow::is_difference) || shared.iter().any(|s| s.verdict == Some(Verdict::Slower)),
        rows,
        shared,
        timing_not_judged,
        options: *opts,
        fingerprints: (id(&fa), id(&fb)),
    })
}

/// [`compare_dirs_report`]'s rows and verdict.
pub fn compare_dirs(base: &Path, new: &Path, opts: &Options) -> Result<(Vec<CompareRow>, bool)> {
    let r = compare_dirs_report(base, new, opts)?;
    Ok((r.rows, r.bad))
}

mod shared;
#[cfg(test)]
mod tests;
