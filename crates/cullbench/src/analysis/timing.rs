//! Timing statistics: median, MAD, and a seeded bootstrap interval for the ratio of two medians
//! from paired samples.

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
