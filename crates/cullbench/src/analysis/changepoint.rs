//! Change points of one cell's series over commits (the values are logarithms of a ratio or a
//! time, one per commit, oldest first).
//!
//! The method, a penalised step fit as asv uses, chosen to be exact and explainable:
//! - the series is a sequence of constant segments plus Gaussian noise of one scale sigma;
//! - sigma is estimated robustly from the differences of neighbours (1.4826 x their median
//!   absolute value / sqrt 2: a few steps do not inflate it), floored at [`MIN_SIGMA`] because
//!   exact series (a counter, a quiet machine) would otherwise make every wiggle a change;
//! - the segmentation is the exact minimiser (optimal partitioning, O(n^2) segments) of a capped
//!   loss, each value's squared residual from its segment's median over sigma^2 but at most
//!   [`CAP`]^2, plus [`penalty`] per change, 2 ln n: the Schwarz criterion, with two parameters
//!   (where and how much) per change. The cap is the biweight loss of Fearnhead and Rigaill
//!   (2019, "Changepoint detection in the presence of outliers"): one commit measured 2x slow on a
//!   busy machine costs at most CAP^2 = 9 wherever it is, less than the two changes (2 x 2 ln n)
//!   that would isolate it once the series has 10 or more commits;
//! - segments are at least 2 commits long, except the newest (so a single noisy commit inside
//!   the history is not a change, and a change at the last commit is still seen);
//! - steps smaller than the caller's minimum effect are merged away (smallest first);
//! - each remaining step gets its size, a 95 % interval and a p-value from the two segments'
//!   values without their outliers (residual over CAP sigma): Welch's t-test when both have 3 or
//!   more, else a z-test with sigma.

use super::significance::welch;
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// The smallest noise scale assumed, in log units (1 %).
pub const MIN_SIGMA: f64 = 0.01;

/// Residuals beyond CAP sigma count as outliers (capped loss, excluded from a step's statistics).
pub const CAP: f64 = 3.0;

/// One step of a series.
#[derive(Clone, Debug, PartialEq)]
pub struct ChangePoint {
    /// The index of the first value after the step.
    pub index: usize,
    /// `exp(mean after - mean before)`: 0.55 is "1.8x faster" for a time.
    pub factor: f64,
    /// 95 % interval of `factor`.
    pub low: f64,
    pub high: f64,
    /// Two-sided p-value of "no step here".
    pub p: f64,
    /// Values in the segments on either side.
    pub before_n: usize,
    pub after_n: usize,
}

/// The noise scale of `y` (see the module text).
pub fn sigma(y: &[f64]) -> f64 {
    let mut d: Vec<f64> = y.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    if d.is_empty() {
        return MIN_SIGMA;
    }
    d.sort_by(f64::total_cmp);
    let med = if d.len() % 2 == 1 { d[d.len() / 2] } else { (d[d.len() / 2 - 1] + d[d.len() / 2]) / 2.0 };
    (1.4826 * med / std::f64::consts::SQRT_2).max(MIN_SIGMA)
}

/// The cost of one change, in units of squared residual over sigma^2.
pub fn penalty(n: usize) -> f64 {
    2.0 * (n.max(2) as f64).ln()
}

fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// The capped loss of one segment around its median.
fn capped_cost(x: &[f64], sigma: f64) -> f64 {
    let m = median(x);
    x.iter().map(|v| ((v - m) / sigma).powi(2).min(CAP * CAP)).sum()
}

/// Segment boundaries (start indices after the first segment) minimising the penalised cost.
fn partition(y: &[f64], sigma: f64, beta: f64) -> Vec<usize> {
    let n = y.len();
    // Interior and first segments have at least 2 values, the newest at least 1.
    let allowed = |a: usize, b: usize| b - a >= if b == n && a > 0 { 1 } else { 2.min(n) };
    let mut best = vec![f64::INFINITY; n + 1];
    let mut prev = vec![0usize; n + 1];
    best[0] = -beta;
    for b in 1..=n {
        for a in 0..b {
            if !allowed(a, b) || !best[a].is_finite() {
                continue;
            }
            let c = best[a] + beta + capped_cost(&y[a..b], sigma);
            if c < best[b] {
                best[b] = c;
                prev[b] = a;
            }
        }
    }
    let mut cuts = Vec::new();
    let mut b = n;
    while b > 0 && best[b].is_finite() {
        let a = prev[b];
        if a > 0 {
            cuts.push(a);
        }
        b = a;
    }
    cuts.reverse();
    cuts
}

/// `x` without its outliers (farther than CAP sigma from its median).
fn inliers(x: &[f64], sigma: f64) -> Vec<f64> {
    let m = median(x);
    x.iter().copied().filter(|v| (v - m).abs() <= CAP * sigma).collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn step(y: &[f64], before: (usize, usize), after: (usize, usize), sigma: f64) -> ChangePoint {
    let (a, b) = (inliers(&y[before.0..before.1], sigma), inliers(&y[after.0..after.1], sigma));
    let diff = mean(&b) - mean(&a);
    let (se, p, q) = match welch(&a, &b) {
        Some(w) if w.t.is_finite() && w.diff != 0.0 => {
            let se = (w.diff / w.t).abs();
            let q = StudentsT::new(0.0, 1.0, w.df.max(1.0)).map_or(1.96, |t| t.inverse_cdf(0.975));
            (se, w.p, q)
        }
        _ => {
            let se = sigma * (1.0 / a.len() as f64 + 1.0 / b.len() as f64).sqrt();
            let p = Normal::new(0.0, 1.0).map_or(1.0, |d| 2.0 * d.cdf(-(diff / se).abs()));
            (se, p, 1.96)
        }
    };
    ChangePoint {
        index: after.0,
        factor: diff.exp(),
        low: (diff - q * se).exp(),
        high: (diff + q * se).exp(),
        p,
        before_n: before.1 - before.0,
        after_n: after.1 - after.0,
    }
}

/// The change points of `y` whose step is at least `min_effect` (relative: 0.05 = 5 %).
pub fn detect(y: &[f64], min_effect: f64) -> Vec<ChangePoint> {
    if y.len() < 3 || y.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let s = sigma(y);
    let mut cuts = partition(y, s, penalty(y.len()));
    let threshold = (1.0 + min_effect).ln();
    loop {
        let bounds: Vec<usize> = std::iter::once(0).chain(cuts.iter().copied()).chain([y.len()]).collect();
        let steps: Vec<f64> = (1..bounds.len() - 1)
            .map(|k| (median(&y[bounds[k]..bounds[k + 1]]) - median(&y[bounds[k - 1]..bounds[k]])).abs())
            .collect();
        match steps.iter().enumerate().filter(|(_, d)| **d < threshold).min_by(|a, b| a.1.total_cmp(b.1)) {
            Some((k, _)) => {
                cuts.remove(k);
            }
            None => {
                return (1..bounds.len() - 1)
                    .map(|k| step(y, (bounds[k - 1], bounds[k]), (bounds[k], bounds[k + 1]), s))
                    .collect();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic noise in [-1, 1].
    fn noise(i: usize) -> f64 {
        let x = ((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64 / (1u64 << 53) as f64;
        2.0 * x - 1.0
    }

    #[test]
    fn finds_a_step_where_it_is_and_sizes_it() {
        // 20 commits at log(1.0), then 20 at log(0.55) (1.8x faster), 3 % noise.
        let y: Vec<f64> = (0..40).map(|i| if i < 20 { 0.0 } else { 0.55f64.ln() } + 0.03 * noise(i)).collect();
        let cps = detect(&y, 0.05);
        assert_eq!(cps.len(), 1, "{cps:?}");
        assert_eq!(cps[0].index, 20);
        assert!((cps[0].factor - 0.55).abs() < 0.02 && cps[0].low < 0.55 && cps[0].high > 0.55, "{cps:?}");
        assert!(cps[0].p < 1e-6);
    }

    #[test]
    fn noise_alone_and_one_noisy_commit_are_not_changes() {
        let flat: Vec<f64> = (0..40).map(|i| 0.05 * noise(i)).collect();
        assert!(detect(&flat, 0.05).is_empty());
        let mut spike = flat.clone();
        spike[17] += 0.7; // one commit measured 2x slow on a busy machine
        assert!(detect(&spike, 0.05).is_empty(), "{:?}", detect(&spike, 0.05));
    }

    #[test]
    fn a_change_at_the_newest_commit_is_seen_and_small_steps_are_merged() {
        let mut y: Vec<f64> = (0..30).map(|i| 0.01 * noise(i)).collect();
        y.push(0.5);
        let cps = detect(&y, 0.05);
        assert_eq!(cps.iter().map(|c| c.index).collect::<Vec<_>>(), vec![30]);
        // Two real steps, one of 3 % (below a 5 % minimum effect) and one of 40 %.
        let y: Vec<f64> =
            (0..30).map(|i| if i < 10 { 0.0 } else if i < 20 { 0.03 } else { 0.34 } + 0.002 * noise(i)).collect();
        let cps = detect(&y, 0.05);
        assert_eq!(cps.iter().map(|c| c.index).collect::<Vec<_>>(), vec![20], "{cps:?}");
    }
}
