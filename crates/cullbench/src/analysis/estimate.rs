//! Estimates from paired rounds, and the gate between two runs (issue 30). Every quantity is a
//! log: a cell's per-round log-ratio to its reference (`ln(t_cell / t_ref)`, both timed in the
//! same round, so a slow spell of the machine hits both), or its per-round log-time against the
//! run's yardstick (`ln(t_cell / t_yardstick)`, for absolute times).
//!
//! 1. [`locate`]: one run's estimate of a cell, the **median** of its per-round values (a busy
//!    phase over fewer than half the rounds cannot move it outside the range of the other
//!    rounds), with a distribution-free interval from order statistics (its exact confidence is
//!    reported: 93.8 % with 5 rounds, the nearest to 95 % that 5 rounds allow) and the rounds'
//!    SD, from which the median's standard error follows (rounds a busy machine spoiled are left
//!    out first, `analysis::cells`).
//! 2. [`shift`]: two runs of a cell, `d = median_B - median_A`, with a variance that adds the
//!    between-run variance `tau^2` of each run's level to the two medians' (a run's level has
//!    its own noise beyond its rounds: process layout, the machine's state), a Student-t interval
//!    and p-value.
//! 3. [`between_run_tau`]: `tau` from the cells of a comparison themselves: the robust spread of
//!    their shifts around the median shift, less what their rounds explain, floored at the
//!    between-run noise measured on this machine ([`TAU_FLOOR`]). A change that moves a few cells
//!    does not inflate it (a median and a MAD), one that moves all by the same factor does not
//!    either (the spread is around the median shift).
//! 4. [`judge`]: slower / faster (significant after the caller's multiplicity correction *and*
//!    beyond the minimum effect), same (the interval inside plus or minus the minimum effect), else
//!    inconclusive; with the smallest change the comparison could detect at power 0.8
//!    ([`detectable`]).

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// Small-sample consistency factors of the MAD for normal data (Croux and Rousseeuw 1992,
/// n = 2..9); beyond, `n / (n - 0.8)`. With 1.4826 they make `MAD` an unbiased-ish SD.
fn mad_factor(n: usize) -> f64 {
    match n {
        0 | 1 => f64::NAN,
        2 => 1.196,
        3 => 1.495,
        4 => 1.363,
        5 => 1.206,
        6 => 1.200,
        7 => 1.140,
        8 => 1.129,
        9 => 1.107,
        n => n as f64 / (n as f64 - 0.8),
    }
}

fn median_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// `P(X <= k)` for `X ~ Binomial(n, 1/2)`.
fn binomial_half_cdf(n: usize, k: usize) -> f64 {
    let mut c = 1.0f64; // C(n, 0)
    let mut sum = 0.0;
    for i in 0..=k.min(n) {
        if i > 0 {
            c = c * (n - i + 1) as f64 / i as f64;
        }
        sum += c;
    }
    sum * 0.5f64.powi(n as i32)
}

/// One run's estimate of a quantity from its per-round values (logs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    /// The median of the rounds.
    pub estimate: f64,
    /// The order-statistic interval of the median: `[y_(k), y_(n-k+1)]`.
    pub low: f64,
    pub high: f64,
    /// The interval's exact confidence for any continuous distribution (0.9375 with 5 rounds).
    pub confidence: f64,
    pub n: usize,
    /// The rounds' SD (NaN with fewer than 2 rounds).
    pub scale: f64,
}

impl Location {
    /// The median's standard error, `1.2533 scale / sqrt(n)` (the median's asymptotic
    /// efficiency for normal data), with `scale` at least `floor`.
    pub fn se(&self, floor: f64) -> f64 {
        let s = if self.scale.is_finite() { self.scale.max(floor) } else { floor };
        1.2533 * s / (self.n.max(1) as f64).sqrt()
    }
}

/// The median of `values` with its order-statistic interval at the largest confidence up to
/// 95 % that is at least 95 %, or, when `n` rounds cannot reach 95 % (fewer than 6), the widest
/// (`[min, max]`, confidence `1 - 2^(1-n)`). Non-finite values are left out; `None` without any.
pub fn locate(values: &[f64]) -> Option<Location> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let m = median_sorted(&v);
    // The largest k (1-based) with P(Bin(n, 1/2) <= k - 1) <= 0.025, at least 1.
    let mut k = 1;
    while k < n.div_ceil(2) && binomial_half_cdf(n, k) <= 0.025 {
        k += 1;
    }
    let confidence = 1.0 - 2.0 * binomial_half_cdf(n, k - 1);
    // The spread is the SD, not the MAD: with 5 rounds three that agree closely make the MAD a
    // fraction of the rounds' real spread (two clusters read as one and two outliers), and a
    // comparison built on it called equal runs different (p < 1e-4 in 1 of 20 simulated pairs);
    // the MAD's 37 % efficiency also made it swing far more from run to run. Rounds a busy
    // machine spoiled are left out before (the load says which, `analysis::cells`); whatever
    // spread remains is the machine's, and widens the interval, as it should.
    let scale = if n >= 2 {
        let mean = v.iter().sum::<f64>() / n as f64;
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        f64::NAN
    };
    Some(Location { estimate: m, low: v[k - 1], high: v[n - k], confidence, n, scale })
}

/// The change of a quantity between two runs: `d = B - A` (logs) with its standard deviation,
/// interval and two-sided p-value of no change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shift {
    pub d: f64,
    pub sd: f64,
    /// The 95 % interval of `d`.
    pub low: f64,
    pub high: f64,
    pub p: f64,
    /// Degrees of freedom of the t distribution used.
    pub df: f64,
}

/// Two-sided 95 % Student-t quantile.
fn t975(df: f64) -> f64 {
    StudentsT::new(0.0, 1.0, df.max(1.0)).map_or(1.96, |t| t.inverse_cdf(0.975))
}

/// The shift from `a` to `b`: `Var(d) = se_a^2 + se_b^2 + 2 tau^2`, each side's rounds' scale at
/// least `scale_floor`; t with the Welch-Satterthwaite degrees of freedom of the two estimated
/// parts (`tau` is taken as known, so where it dominates the interval tends to the normal one).
pub fn shift(a: &Location, b: &Location, tau: f64, scale_floor: f64) -> Shift {
    let (sa, sb) = (a.se(scale_floor), b.se(scale_floor));
    let var = sa * sa + sb * sb + 2.0 * tau * tau;
    let sd = var.sqrt();
    let d = b.estimate - a.estimate;
    let part = |s: f64, n: usize| if n >= 2 { s.powi(4) / (n - 1) as f64 } else { f64::INFINITY };
    let df = (var * var / (part(sa, a.n) + part(sb, b.n))).clamp(1.0, 1e6);
    let half = t975(df) * sd;
    let p = if sd > 0.0 {
        let t = StudentsT::new(0.0, 1.0, df).expect("df >= 1");
        (2.0 * t.cdf(-(d / sd).abs())).clamp(0.0, 1.0)
    } else if d == 0.0 {
        1.0
    } else {
        0.0
    };
    Shift { d, sd, low: d - half, high: d + half, p, df }
}

/// The between-run noise floor of a run's level, in log units: 0.4 %, below the median
/// between-run SD of the paired estimate measured on this project's 2-core machine (0.67 %, six
/// default table2 runs, issue 30), so that a comparison whose cells all agree (a run against a
/// copy of itself) is not credited with less noise than a run has.
pub const TAU_FLOOR: f64 = 0.004;

/// The between-run floor of a SIMD cell's ratio: 1 %. The SIMD kernel's ratios move between runs
/// by more than their rounds show: the issue measured 1-3 % (a paired-estimate SD up to 3.0 %)
/// with rounds agreeing to 0.3-0.6 %; on this machine (seven default table2 runs, 2026-12-24)
/// `dolphin`/`distance-simd` read 0.462 to 0.483 over the runs with rounds agreeing to 0.5 % in
/// two of them, and an A/A pair of those two called it 4.5 % slower under [`TAU_FLOOR`]; ten fresh
/// processes of that cell alone moved by an SD of 0.6 %. The comparison's own estimate of the
/// family's spread cannot see it when the family's other cells are noisy within their rounds (it
/// subtracts their rounds' variance). Used by `compare` only: a run's own detectable change (and
/// `precision`) is about its rounds. Times keep [`crate::analysis::cells::TAU_FLOOR_TIME`]: their
/// rounds spread far more (the yardstick's noise is in them), and no A/A pair called one.
pub const TAU_FLOOR_SIMD: f64 = 0.01;

/// The between-run SD `tau` of a comparison's cells: from each cell's shift `d` and its rounds'
/// variance `w = se_a^2 + se_b^2`, the robust variance of the shifts around their median
/// (`(1.4826 MAD)^2`) less the median `w`, halved (two runs), at least [`TAU_FLOOR`]. With fewer
/// than 4 cells the floor alone (too few to tell noise from change).
pub fn between_run_tau(cells: &[(f64, f64)]) -> f64 {
    let ok: Vec<(f64, f64)> = cells.iter().copied().filter(|(d, w)| d.is_finite() && w.is_finite()).collect();
    if ok.len() < 4 {
        return TAU_FLOOR;
    }
    let mut d: Vec<f64> = ok.iter().map(|c| c.0).collect();
    d.sort_by(f64::total_cmp);
    let m = median_sorted(&d);
    let mut dev: Vec<f64> = d.iter().map(|x| (x - m).abs()).collect();
    dev.sort_by(f64::total_cmp);
    let spread = 1.4826 * mad_factor(dev.len()) * median_sorted(&dev);
    let mut w: Vec<f64> = ok.iter().map(|c| c.1).collect();
    w.sort_by(f64::total_cmp);
    let tau2 = (spread * spread - median_sorted(&w)) / 2.0;
    tau2.max(0.0).sqrt().max(TAU_FLOOR)
}

/// The smallest change a comparison of standard deviation `sd` detects with probability 0.8 at
/// two-sided level `alpha` (normal approximation), as a log.
pub fn detectable(sd: f64, alpha: f64) -> f64 {
    let z = Normal::standard();
    (z.inverse_cdf(1.0 - alpha / 2.0) + z.inverse_cdf(0.8)) * sd
}

/// The rounds each of two runs like `a` and `b` would need for a shift of `effect` (a log) to be
/// detected at power 0.8 and level `alpha` ([`detectable`] of [`shift`]'s SD): each side's
/// per-round variance is its standard error squared times its rounds (scale at least
/// `scale_floor`), and `2 tau^2`, the between-run part, does not shrink with rounds. `None` when
/// that part alone is wider than `effect` allows: no number of rounds in the same two processes
/// sees it (pair the builds process by process instead, `cullbench ab`). At least 3, at most
/// [`MAX_ROUNDS_TO_DETECT`].
pub fn rounds_to_detect(
    a: &Location,
    b: &Location,
    tau: f64,
    scale_floor: f64,
    effect: f64,
    alpha: f64,
) -> Option<u32> {
    let per_round = |l: &Location| l.se(scale_floor).powi(2) * l.n.max(1) as f64;
    let z = Normal::standard();
    let k = z.inverse_cdf(1.0 - alpha / 2.0) + z.inverse_cdf(0.8);
    let room = (effect / k).powi(2) - 2.0 * tau * tau;
    if !(room > 0.0) {
        return None;
    }
    let n = ((per_round(a) + per_round(b)) / room).ceil();
    Some(if n.is_finite() { (n as u32).clamp(3, MAX_ROUNDS_TO_DETECT) } else { MAX_ROUNDS_TO_DETECT })
}

/// The most rounds [`rounds_to_detect`] states (beyond it, "more than").
pub const MAX_ROUNDS_TO_DETECT: u32 = 10_000;

/// A cell's timing verdict between two runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Significant and beyond the minimum effect, slower.
    Slower,
    Faster,
    /// The whole interval within plus or minus the minimum effect.
    Same,
    /// Neither: the comparison cannot tell (its detectable effect says how far it sees).
    Inconclusive,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Slower => "slower",
            Verdict::Faster => "faster",
            Verdict::Same => "same",
            Verdict::Inconclusive => "inconclusive",
        }
    }

    /// The other direction of a call: faster for slower and slower for faster; `None` for same
    /// and inconclusive, which have none.
    pub fn opposite(self) -> Option<Verdict> {
        match self {
            Verdict::Slower => Some(Verdict::Faster),
            Verdict::Faster => Some(Verdict::Slower),
            Verdict::Same | Verdict::Inconclusive => None,
        }
    }
}

/// The verdict on a shift: `p_adjusted` is its p-value after the caller's multiplicity
/// correction, `alpha` the level, `min_effect` the smallest change that counts (a log).
pub fn judge(s: &Shift, p_adjusted: f64, alpha: f64, min_effect: f64) -> Verdict {
    if p_adjusted <= alpha && s.d >= min_effect {
        Verdict::Slower
    } else if p_adjusted <= alpha && s.d <= -min_effect {
        Verdict::Faster
    } else if s.low > -min_effect && s.high < min_effect {
        Verdict::Same
    } else {
        Verdict::Inconclusive
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tracer::rng::SplitMix64;

    /// A standard normal draw (Box-Muller) from the seeded generator.
    fn normal(rng: &mut SplitMix64) -> f64 {
        let u = |r: &mut SplitMix64| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(rng), u(rng));
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }

    #[test]
    fn the_median_interval_has_its_stated_confidence() {
        let l = locate(&[3.0, 1.0, 2.0, 5.0, 4.0]).unwrap();
        assert_eq!((l.estimate, l.low, l.high, l.n), (3.0, 1.0, 5.0, 5));
        assert!((l.confidence - 0.9375).abs() < 1e-12);
        // 10 rounds: [y(2), y(9)] at 97.9 %.
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let l = locate(&v).unwrap();
        assert_eq!((l.low, l.high), (2.0, 9.0));
        assert!((l.confidence - (1.0 - 2.0 * 11.0 / 1024.0)).abs() < 1e-12, "{l:?}");
        assert!(locate(&[]).is_none() && locate(&[f64::NAN]).is_none());
        assert!(locate(&[1.0]).unwrap().scale.is_nan());
        // Coverage: the median of a symmetric distribution is covered as often as stated.
        let mut rng = SplitMix64::new(7);
        for n in [5usize, 7, 10, 20] {
            let (mut hit, trials) = (0, 4000);
            let mut conf = 0.0;
            for _ in 0..trials {
                let v: Vec<f64> = (0..n).map(|_| 0.3 + 0.01 * normal(&mut rng)).collect();
                let l = locate(&v).unwrap();
                conf = l.confidence;
                hit += usize::from(l.low <= 0.3 && 0.3 <= l.high);
            }
            let rate = hit as f64 / trials as f64;
            assert!((rate - conf).abs() < 0.015, "n {n}: covered {rate}, stated {conf}");
            assert!(conf > 0.93 && conf < 0.99, "n {n}: {conf}");
        }
    }

    #[test]
    fn a_load_phase_over_two_of_five_rounds_keeps_the_estimate_inside_the_clean_rounds() {
        // Three clean rounds near 2.0x and two slowed 2.2x: the median stays among the clean.
        let clean = [2.00f64.ln(), 2.02f64.ln(), 1.98f64.ln()];
        let v = [clean[0], 4.4f64.ln(), clean[1], 4.3f64.ln(), clean[2]];
        let l = locate(&v).unwrap();
        assert!(l.estimate <= clean[1] && l.estimate >= clean[2], "{l:?}");
        // The spread counts the load's rounds (the caller leaves out rounds it knows were busy).
        assert!(l.scale > 0.3, "{l:?}");
    }

    #[test]
    fn shift_intervals_cover_a_known_shift_about_95_percent_of_the_time() {
        // Two runs of 5 rounds, per-round SD 0.73 %, between-run SD tau 0.67 % (the figures
        // measured on this machine), a true shift of 3 %: the interval built with the right tau
        // covers it about 95 % of the time.
        let mut rng = SplitMix64::new(11);
        for (n, tau) in [(5usize, 0.0067), (5, 0.0), (10, 0.0067), (3, 0.01)] {
            let (mut hit, trials) = (0, 4000);
            for _ in 0..trials {
                let level_a = tau * normal(&mut rng);
                let level_b = 0.03 + tau * normal(&mut rng);
                let a: Vec<f64> = (0..n).map(|_| level_a + 0.0073 * normal(&mut rng)).collect();
                let b: Vec<f64> = (0..n).map(|_| level_b + 0.0073 * normal(&mut rng)).collect();
                let s = shift(&locate(&a).unwrap(), &locate(&b).unwrap(), tau, 0.0);
                hit += usize::from(s.low <= 0.03 && 0.03 <= s.high);
            }
            let rate = hit as f64 / trials as f64;
            eprintln!("n {n}, tau {tau}: covered {rate}");
            assert!((0.93..=0.99).contains(&rate), "n {n}, tau {tau}: covered {rate}");
        }
    }

    #[test]
    fn tau_is_the_spread_of_the_shifts_not_their_common_part() {
        let w = 0.0002f64.powi(2);
        // Every cell moved by the same 5 %: no between-run noise beyond the floor.
        let same: Vec<(f64, f64)> = (0..20).map(|i| (0.05 + 0.0001 * (i % 3) as f64, w)).collect();
        assert_eq!(between_run_tau(&same), TAU_FLOOR);
        // Shifts spread with SD 2 % around 0, a few cells far out: tau about 2 % / sqrt 2.
        let mut rng = SplitMix64::new(3);
        let mut v: Vec<(f64, f64)> = (0..200).map(|_| (0.02 * normal(&mut rng), w)).collect();
        v.extend([(0.5, w), (0.6, w), (-0.4, w)]);
        let t = between_run_tau(&v);
        assert!((t - 0.02 / 2f64.sqrt()).abs() < 0.002, "{t}");
        assert_eq!(between_run_tau(&v[..3]), TAU_FLOOR);
    }

    #[test]
    fn verdicts_need_significance_and_size_and_same_needs_a_narrow_interval() {
        let min = 0.025f64.ln_1p();
        let s = |d: f64, sd: f64| Shift { d, sd, low: d - 2.0 * sd, high: d + 2.0 * sd, p: 0.0, df: 8.0 };
        assert_eq!(judge(&s(0.05, 0.005), 1e-6, 0.01, min), Verdict::Slower);
        assert_eq!(judge(&s(-0.05, 0.005), 1e-6, 0.01, min), Verdict::Faster);
        // Significant but smaller than the minimum effect, interval inside: the same.
        assert_eq!(judge(&s(0.01, 0.004), 1e-3, 0.01, min), Verdict::Same);
        // Not significant and wide: inconclusive, never "ok".
        assert_eq!(judge(&s(0.03, 0.05), 0.5, 0.01, min), Verdict::Inconclusive);
        assert!((detectable(0.01, 0.05) - 0.01 * (1.959964 + 0.841621)).abs() < 1e-5);
    }

    #[test]
    fn rounds_to_detect_is_the_fewest_rounds_whose_shift_detects_the_effect() {
        let at = |n: usize| Location { estimate: 0.0, low: 0.0, high: 0.0, confidence: 0.95, n, scale: 0.02 };
        let (tau, alpha, effect) = (0.004, 0.001, 0.05f64.ln_1p());
        let n = rounds_to_detect(&at(5), &at(8), tau, 0.0, effect, alpha).unwrap() as usize;
        let sees = |n: usize| detectable(shift(&at(n), &at(n), tau, 0.0).sd, alpha) <= effect;
        assert!(sees(n) && !sees(n - 1), "{n} rounds");
        // The answer is the rounds' spread, not how many rounds the two runs had.
        assert_eq!(rounds_to_detect(&at(30), &at(3), tau, 0.0, effect, alpha), Some(n as u32));
        // A between-run SD whose two runs' share alone exceeds the effect: no number of rounds.
        assert_eq!(rounds_to_detect(&at(5), &at(5), 0.01, 0.0, effect, alpha), None);
        // Quiet rounds need no more than 3.
        let quiet = Location { scale: 1e-5, ..at(5) };
        assert_eq!(rounds_to_detect(&quiet, &quiet, tau, 0.0, effect, alpha), Some(3));
    }
}
