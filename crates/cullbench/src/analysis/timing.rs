//! Timing statistics: median, MAD, and a seeded bootstrap interval for the ratio of two medians
//! from paired samples.

use crate::results::RawRow;
use crate::results::manifest::NoiseFloor;
use tracer::rng::SplitMix64;

pub fn median(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Median absolute deviation from the median (unscaled).
pub fn mad(xs: &[f64]) -> f64 {
    let m = median(xs);
    median(&xs.iter().map(|x| (x - m).abs()).collect::<Vec<_>>())
}

/// 95 % percentile-bootstrap interval of `median(cell) / median(reference)`, resampling the pairs
/// `(reference[i], cell[i])` (repetition `i` of both ran back to back). 2,000 resamples with a
/// fixed seed, so the same samples always give the same interval.
pub fn ratio_ci(reference: &[f64], cell: &[f64]) -> (f64, f64) {
    let n = reference.len().min(cell.len());
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut rng = SplitMix64::new(0x5EED_0FC0_11BE_4C00);
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    let mut ratios = Vec::with_capacity(2000);
    for _ in 0..2000 {
        for k in 0..n {
            let i = (rng.next_u64() % n as u64) as usize;
            a[k] = reference[i];
            b[k] = cell[i];
        }
        ratios.push(median(&b) / median(&a));
    }
    ratios.sort_by(f64::total_cmp);
    (ratios[(0.025 * 2000.0) as usize], ratios[(0.975 * 2000.0) as usize - 1])
}

/// The run's noise floor from its raw samples: per mesh, the 95 % interval of the control cell
/// (`<reference>-control`, the reference timed again in every round) against its reference,
/// paired by round; over all meshes the lowest low and the highest high, stable when every
/// mesh's interval includes 1. `None` for runs without control cells or with fewer than three
/// rounds.
pub fn noise_floor(raw: &[RawRow]) -> Option<NoiseFloor> {
    let mut out: Option<NoiseFloor> = None;
    let groups: Vec<(&str, &str)> = {
        let mut g: Vec<(&str, &str)> =
            raw.iter().filter_map(|r| Some((r.mesh.as_str(), r.mode.strip_suffix("-control")?))).collect();
        g.sort();
        g.dedup();
        g
    };
    for (mesh, reference) in groups {
        let series = |mode: &str| {
            let mut v: Vec<(u32, f64)> =
                raw.iter().filter(|r| r.mesh == mesh && r.mode == mode).map(|r| (r.repetition, r.time_s)).collect();
            v.sort_by_key(|a| a.0);
            v
        };
        let (c, r) = (series(&format!("{reference}-control")), series(reference));
        let paired: Vec<(f64, f64)> =
            c.iter().filter_map(|&(k, t)| r.iter().find(|x| x.0 == k).map(|x| (x.1, t))).collect();
        // Two rounds (a --quick run) cannot tell a stable machine from an unstable one.
        if paired.len() < crate::analysis::significance::MIN_SAMPLES {
            continue;
        }
        let (a, b): (Vec<f64>, Vec<f64>) = paired.into_iter().unzip();
        let (lo, hi) = ratio_ci(&a, &b);
        let stable = lo <= 1.0 && hi >= 1.0;
        out = Some(match out {
            None => NoiseFloor { low: lo, high: hi, stable },
            Some(n) => NoiseFloor { low: n.low.min(lo), high: n.high.max(hi), stable: n.stable && stable },
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_mad() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(mad(&[1.0, 2.0, 3.0, 4.0, 100.0]), 1.0);
    }

    #[test]
    fn ratio_interval_brackets_the_ratio_and_is_deterministic() {
        let r = [1.0, 1.1, 0.9, 1.05, 0.95];
        let c = [0.5, 0.56, 0.44, 0.52, 0.48];
        let (lo, hi) = ratio_ci(&r, &c);
        let point = median(&c) / median(&r);
        assert!(lo <= point && point <= hi, "{lo} {point} {hi}");
        assert!(hi - lo < 0.2);
        assert_eq!((lo, hi), ratio_ci(&r, &c));
        // Identical samples: a degenerate interval at the ratio.
        assert_eq!(ratio_ci(&[2.0; 4], &[1.0; 4]), (0.5, 0.5));
    }
}
