//! Significance of a change between two runs of one cell, from the raw samples.
//!
//! Each round of a run times a cell and its reference back to back, so the round's ratio
//! `t_cell / t_ref` is the paired, drift-free measurement; its logarithm makes the ratio's
//! skew (a busy machine only ever slows a render) closer to symmetric. Two runs are compared with
//! Welch's t-test on those log-ratios (two independent samples, unequal variances): with the few
//! samples a benchmark has (5 a side), a rank test cannot reach the p-values a correction over a
//! 35-cell table needs (a Mann-Whitney test on 5 + 5 samples bottoms out at p = 0.008), while the
//! t-test on logs can, and its assumption is checked by the spread of the logs being small.
//! The p-values of one table are then adjusted together (Benjamini-Hochberg), so a 35-cell table
//! does not raise false alarms by chance.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// The fewest samples a side for a test to decide anything.
pub const MIN_SAMPLES: usize = 3;

/// Welch's t-test of the means of `a` and `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Welch {
    /// `mean(b) - mean(a)`.
    pub diff: f64,
    pub t: f64,
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    (m, v)
}

/// `None` with fewer than [`MIN_SAMPLES`] a side or non-finite samples. Two samples without
/// spread give p = 1 when equal and p = 0 when not.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    if a.len() < MIN_SAMPLES || b.len() < MIN_SAMPLES || a.iter().chain(b).any(|x| !x.is_finite()) {
        return None;
    }
    let ((ma, va), (mb, vb)) = (mean_var(a), mean_var(b));
    let (sa, sb) = (va / a.len() as f64, vb / b.len() as f64);
    let diff = mb - ma;
    let se2 = sa + sb;
    if se2 == 0.0 {
        let p = if diff == 0.0 { 1.0 } else { 0.0 };
        return Some(Welch { diff, t: if diff == 0.0 { 0.0 } else { diff.signum() * f64::INFINITY }, df: 1.0, p });
    }
    let t = diff / se2.sqrt();
    let df = se2 * se2 / (sa * sa / (a.len() as f64 - 1.0) + sb * sb / (b.len() as f64 - 1.0));
    let dist = StudentsT::new(0.0, 1.0, df.max(1e-9)).ok()?;
    let p = (2.0 * dist.cdf(-t.abs())).clamp(0.0, 1.0);
    Some(Welch { diff, t, df, p })
}

/// Benjamini-Hochberg adjusted p-values (same order as `p`): a change is significant at false
/// discovery rate `q` when its adjusted p-value is at most `q`.
pub fn benjamini_hochberg(p: &[f64]) -> Vec<f64> {
    let n = p.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    let mut adj = vec![1.0; n];
    let mut running = 1.0f64;
    for (rank, &i) in order.iter().enumerate().rev() {
        running = running.min(p[i] * n as f64 / (rank + 1) as f64);
        adj[i] = running.min(1.0);
    }
    adj
}

/// The log of each round's ratio `cell / reference`, pairing the two by round; rounds missing
/// either sample are left out.
pub fn log_ratios(reference: &[(u32, f64)], cell: &[(u32, f64)]) -> Vec<f64> {
    let mut out = Vec::new();
    for &(rep, t) in cell {
        if let Some(&(_, r)) = reference.iter().find(|(k, _)| *k == rep)
            && t > 0.0
            && r > 0.0
        {
            out.push((t / r).ln());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welch_matches_a_worked_example() {
        // R: t.test(c(2,4,6,8,10), c(1,2,3,4,5)) -> t = 1.8974, df = 5.8824, p-value = 0.1076
        let w = welch(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 4.0, 6.0, 8.0, 10.0]).unwrap();
        assert!((w.t - 1.8974).abs() < 1e-3, "{w:?}");
        assert!((w.df - 5.8824).abs() < 1e-3, "{w:?}");
        assert!((w.p - 0.1076).abs() < 1e-3, "{w:?}");
        assert!(welch(&[1.0, 2.0], &[1.0, 2.0, 3.0]).is_none());
        assert_eq!(welch(&[1.0; 4], &[1.0; 4]).unwrap().p, 1.0);
        assert_eq!(welch(&[1.0; 4], &[2.0; 4]).unwrap().p, 0.0);
    }

    #[test]
    fn a_clear_shift_is_significant_and_equal_samples_are_not() {
        let a = [0.0, 0.01, -0.01, 0.02, -0.02];
        let b: Vec<f64> = a.iter().map(|x| x + 1.5f64.ln()).collect();
        assert!(welch(&a, &b).unwrap().p < 1e-6);
        assert!(welch(&a, &a).unwrap().p > 0.99);
    }

    #[test]
    fn benjamini_hochberg_adjusts_in_rank_order() {
        // p = (0.01, 0.04, 0.03, 0.5): adjusted 0.04, 0.0533, 0.0533, 0.5.
        let adj = benjamini_hochberg(&[0.01, 0.04, 0.03, 0.5]);
        let want = [0.04, 0.04 * 4.0 / 3.0, 0.04 * 4.0 / 3.0, 0.5];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{adj:?}");
        }
    }

    #[test]
    fn log_ratios_pair_by_round() {
        let r = log_ratios(&[(0, 2.0), (1, 4.0)], &[(1, 2.0), (0, 1.0), (2, 9.0)]);
        assert_eq!(r, vec![0.5f64.ln(), 0.5f64.ln()]);
    }
}
