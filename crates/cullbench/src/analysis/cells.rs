//! A cell's timing estimates from its raw samples, the one place `summary.csv`'s estimates come
//! from: the run computes them when it writes the folder, `cullbench report` recomputes them
//! from raw.csv (so a folder made before these estimates gets them; counters, images and raw
//! samples are left as they are).
//!
//! - time: the median of the cell's per-render times, with its order-statistic interval;
//! - ratio to the reference: the median of the **per-round** ratios (cell and reference timed in
//!   the same round), never a ratio of two medians taken from different rounds;
//! - against the yardstick: the median of the per-round `t_cell / t_yardstick` (absolute time on
//!   whatever the machine was doing that round; runs made before the yardstick have none);
//! - the rounds run while the machine was busy (another process's load over `BUSY_CORES`);
//! - the detectable effects: the smallest change a comparison with another run like this one
//!   could detect (power 0.8, `analysis::estimate::detectable`), of the ratio and of the time.

use super::estimate::{Location, TAU_FLOOR, detectable, locate};
use crate::results::{RawRow, SummaryRow};
use std::collections::BTreeMap;

/// The false discovery rate of a comparison's timing verdicts (`analysis::compare`): 2 %. The
/// detectable effects of a run are stated at the level one test of a comparison of this run
/// with an equal one gets, this rate over its tests (two per cell): [`alpha_one`].
pub const FDR: f64 = 0.02;

/// The level of one test in a comparison of `cells` cells (two tests each), as the
/// Benjamini-Hochberg correction sets it for a single change.
pub fn alpha_one(cells: usize) -> f64 {
    FDR / (2 * cells.max(1)) as f64
}

/// The between-run SD of an absolute time against the yardstick that a comparison assumes at
/// least: 0.5 % (absolute medians moved between runs by a median 0.73 % on this machine, issue
/// 30, before the yardstick took the machine's speed out; the process's own layout remains).
pub const TAU_FLOOR_TIME: f64 = 0.005;

/// One cell's estimates (logs).
#[derive(Clone, Debug, PartialEq)]
pub struct CellStats {
    pub rounds: usize,
    /// Per-render times, in round order (every round).
    pub times: Vec<f64>,
    pub time: Location,
    /// Per-round log-ratios to the reference (`None` for a reference cell).
    pub ratio: Option<Location>,
    /// Per-round log-times against the yardstick (`None` without yardstick samples).
    pub vs_yardstick: Option<Location>,
    /// Rounds whose load (other processes) was over `results::limits::BUSY_CORES`.
    pub busy_rounds: usize,
    /// Whether the estimates leave the busy rounds out (they do when the clean rounds are at
    /// least 3 and at least half); when they cannot, the machine was busy for this cell's run.
    pub busy_left_out: bool,
    /// The largest load of the cell's rounds, cores.
    pub load_max: Option<f64>,
    /// Renders per sample (the largest over its samples).
    pub iterations: u32,
    /// Timed passes a round each sample is the fastest of (the largest over its samples).
    pub passes: u32,
}

/// The per-round values of `mode` on `mesh`: round -> (time, load, iterations, passes).
type Rounds = BTreeMap<u32, (f64, Option<f64>, u32, u32)>;

fn by_round(raw: &[RawRow], mesh: &str, mode: &str) -> Rounds {
    raw.iter()
        .filter(|r| r.mesh == mesh && r.mode == mode && r.time_s > 0.0)
        .map(|r| (r.repetition, (r.time_s, r.load_cores, r.iterations, r.passes)))
        .collect()
}

/// `ln(a / b)` of the rounds both have, among `keep`.
fn paired(a: &Rounds, b: &Rounds, keep: &dyn Fn(u32) -> bool) -> Vec<f64> {
    a.iter().filter(|(k, _)| keep(**k)).filter_map(|(k, (t, ..))| b.get(k).map(|(r, ..)| (t / r).ln())).collect()
}

/// The estimates of cell `mode` on `mesh` (its reference `reference`) from a run's raw rows;
/// `None` when the cell has no samples. Rounds that ran while the machine was busy (their load
/// over `BUSY_CORES`) are left out of the estimates when at least 3 clean rounds, and at least
/// half, remain: the load says which rounds a hog spoiled, so they need not be outvoted.
pub fn cell_stats(raw: &[RawRow], mesh: &str, mode: &str, reference: &str) -> Option<CellStats> {
    let cell = by_round(raw, mesh, mode);
    let times: Vec<f64> = cell.values().map(|v| v.0).collect();
    let busy: Vec<u32> = cell
        .iter()
        .filter(|(_, v)| v.1.is_some_and(|l| l > crate::results::limits::BUSY_CORES))
        .map(|(k, _)| *k)
        .collect();
    let clean = cell.len() - busy.len();
    let busy_left_out = !busy.is_empty() && clean >= 3 && 2 * clean >= cell.len();
    let keep = |k: u32| !busy_left_out || !busy.contains(&k);
    let kept: Vec<f64> = cell.iter().filter(|(k, _)| keep(**k)).map(|(_, v)| v.0.ln()).collect();
    let time = locate(&kept)?;
    let ratio = (mode != reference).then(|| locate(&paired(&cell, &by_round(raw, mesh, reference), &keep))).flatten();
    let yard = by_round(raw, mesh, crate::results::labels::YARDSTICK);
    let vs_yardstick = locate(&paired(&cell, &yard, &keep));
    let loads: Vec<f64> = cell.values().filter_map(|v| v.1).collect();
    Some(CellStats {
        rounds: cell.len(),
        time,
        ratio,
        vs_yardstick,
        busy_rounds: busy.len(),
        busy_left_out,
        load_max: loads.iter().copied().reduce(f64::max),
        iterations: cell.values().map(|v| v.2).max().unwrap_or(1),
        passes: cell.values().map(|v| v.3).max().unwrap_or(1),
        times,
    })
}

/// The smallest change (relative) a comparison with an equal run detects at power 0.8 and level
/// `alpha`: the sum of two runs' medians' variance and twice `tau^2`.
pub fn detectable_change(l: &Location, tau: f64, alpha: f64) -> f64 {
    let se = l.se(0.0);
    detectable((2.0 * se * se + 2.0 * tau * tau).sqrt(), alpha).exp_m1()
}

/// Writes the estimates into a summary row (the timing columns only); the detectable effects at
/// level `alpha` ([`alpha_one`] of the run's cells).
pub fn apply(row: &mut SummaryRow, s: &CellStats, alpha: f64) {
    let e = f64::exp;
    row.repetitions = s.rounds as u32;
    row.time_median_s = e(s.time.estimate);
    row.time_min_s = s.times.iter().copied().fold(f64::INFINITY, f64::min);
    row.time_max_s = s.times.iter().copied().fold(0.0, f64::max);
    row.time_mad_s = super::timing::mad(&s.times);
    row.time_ci_low_s = Some(e(s.time.low));
    row.time_ci_high_s = Some(e(s.time.high));
    match &s.ratio {
        Some(r) => {
            (row.ratio_vs_ref, row.ratio_ci_low, row.ratio_ci_high) = (e(r.estimate), e(r.low), e(r.high));
            row.precision_reached = Some((e(r.high) - e(r.low)) / 2.0 / e(r.estimate));
            row.detectable_ratio = Some(detectable_change(r, TAU_FLOOR, alpha));
        }
        None => {
            (row.ratio_vs_ref, row.ratio_ci_low, row.ratio_ci_high) = (1.0, 1.0, 1.0);
            row.precision_reached = None;
            row.detectable_ratio = None;
        }
    }
    row.ci_confidence = Some(s.ratio.as_ref().unwrap_or(&s.time).confidence);
    row.time_vs_yardstick = s.vs_yardstick.map(|y| e(y.estimate));
    row.detectable_time = s.vs_yardstick.map(|y| detectable_change(&y, TAU_FLOOR_TIME, alpha));
    row.busy_rounds = Some(s.busy_rounds as u32);
    row.iterations = Some(s.iterations);
}

/// The run's A/A control from its raw rows (`<reference>-control` against its reference, per
/// mesh), its detectable effect at level `alpha`; `None` without control samples.
pub fn aa_control(raw: &[RawRow], alpha: f64) -> Option<crate::results::manifest::AaControl> {
    let mut groups: Vec<(&str, &str)> =
        raw.iter().filter_map(|r| Some((r.mesh.as_str(), r.mode.strip_suffix("-control")?))).collect();
    groups.sort();
    groups.dedup();
    let stats: Vec<Location> = groups
        .iter()
        .filter_map(|(mesh, reference)| cell_stats(raw, mesh, &format!("{reference}-control"), reference)?.ratio)
        .collect();
    if stats.is_empty() {
        return None;
    }
    let f =
        |g: &dyn Fn(&Location) -> f64, pick: fn(f64, f64) -> f64| stats.iter().map(g).reduce(pick).unwrap_or(f64::NAN);
    let rounds: std::collections::BTreeSet<(&str, u32)> = raw.iter().map(|r| (r.mesh.as_str(), r.repetition)).collect();
    let busy: std::collections::BTreeSet<(&str, u32)> = raw
        .iter()
        .filter(|r| r.load_cores.is_some_and(|l| l > crate::results::limits::BUSY_CORES))
        .map(|r| (r.mesh.as_str(), r.repetition))
        .collect();
    Some(crate::results::manifest::AaControl {
        ratio_low: f(&|l| l.estimate.exp(), f64::min),
        ratio_high: f(&|l| l.estimate.exp(), f64::max),
        ci_low: f(&|l| l.low.exp(), f64::min),
        ci_high: f(&|l| l.high.exp(), f64::max),
        detectable: f(&|l| detectable_change(l, TAU_FLOOR, alpha), f64::max),
        rounds: rounds.len() as u32,
        busy_rounds: busy.len() as u32,
    })
}

/// Recomputes every timing estimate of `rows` from `raw` (rows without samples in `raw` keep
/// theirs): what `cullbench report` does to a folder.
pub fn refresh(rows: &mut [SummaryRow], raw: &[RawRow]) {
    let alpha = alpha_one(rows.len());
    for r in rows.iter_mut() {
        if let Some(s) = cell_stats(raw, &r.mesh, &r.mode, &r.reference) {
            apply(r, &s, alpha);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(mode: &str, rep: u32, t: f64, load: Option<f64>) -> RawRow {
        RawRow {
            experiment: "e".into(),
            mesh: "m".into(),
            mode: mode.into(),
            angle_deg: None,
            width: 8,
            height: 6,
            threads: 2,
            repetition: rep,
            position: 0,
            time_s: t,
            iterations: 3,
            load_cores: load,
            passes: 1,
        }
    }

    #[test]
    fn the_ratio_is_the_median_of_the_rounds_not_a_ratio_of_medians() {
        // The example of issue 30: a load over the first rounds slows both renders of a round;
        // the per-round ratios are about 2x, the medians of each series taken from different
        // rounds gave 4.11x.
        let refs = [1.0, 1.0, 0.5, 0.5, 0.5];
        let cells = [2.1, 2.0, 1.0, 2.15, 1.13];
        let mut v = Vec::new();
        for (i, (r, c)) in refs.iter().zip(cells).enumerate() {
            let load = Some(if i < 2 { 1.0 } else { 0.02 });
            v.push(raw("none", i as u32, *r, load));
            v.push(raw("distance", i as u32, c, load));
            v.push(raw(crate::results::labels::YARDSTICK, i as u32, 0.1, load));
        }
        // The two loaded rounds are left out (3 clean remain); the ratio is the clean rounds'.
        let s = cell_stats(&v, "m", "distance", "none").unwrap();
        assert!(s.busy_left_out && s.ratio.unwrap().n == 3);
        let per_round: Vec<f64> = cells.iter().zip(refs).map(|(c, r)| c / r).collect();
        let (lo, hi) = per_round.iter().fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
        let ratio = s.ratio.unwrap().estimate.exp();
        assert!(ratio >= lo && ratio <= hi, "{ratio} outside the rounds' {lo}-{hi}");
        assert!((ratio - 2.26).abs() < 1e-9, "{ratio}");
        assert_eq!((s.rounds, s.busy_rounds, s.iterations), (5, 2, 3));
        let mut row =
            SummaryRow { mesh: "m".into(), mode: "distance".into(), reference: "none".into(), ..Default::default() };
        apply(&mut row, &s, 0.001);
        assert!((row.ratio_vs_ref - 2.26).abs() < 1e-9 && row.ratio_ci_low <= 2.26 && row.ratio_ci_high >= 2.26);
        assert!(row.detectable_ratio.unwrap() > 0.0 && row.time_vs_yardstick.is_some());
        // A reference cell has no ratio to judge; its time and its time against the yardstick.
        let r = cell_stats(&v, "m", "none", "none").unwrap();
        assert!(r.ratio.is_none() && r.vs_yardstick.is_some());
        assert!(cell_stats(&v, "m", "sphere", "none").is_none());
    }
}
