//! The paper's conclusions (as listed in the project's copy of the paper's README), each with our
//! numbers and a verdict. Each claim is one entry of [`CLAIMS`]: its statement, written once, and
//! the function that judges it; the thresholds that turn numbers into verdicts are the named
//! constants below. Angle verdicts use the paper's (acos) form on the scalar kernel; the sqrt-free
//! form and the SIMD kernel are shown beside it.
//!
//! Timing verdicts are decided from each cell's 95 % interval, not its median, three ways: a test
//! passes when the whole interval is on its side of the threshold, fails when the whole interval
//! is on the other side, and is undecided when the interval straddles it. A claim with an
//! undecided test or too few samples is *inconclusive* and says why (a run whose A/A control
//! failed is named in the evidence); so a busy machine widens intervals into "inconclusive"
//! instead of flipping "holds" into "does not hold". Image verdicts are exact.

use super::cost_model::cost_model_md;
use super::distinct;
use super::tables::fmt_s;
use crate::analysis::significance::MIN_SAMPLES;
use crate::results::SummaryRow;
use crate::results::escape::md;
use std::fmt::Write as _;

/// Claim 2: "about the same time" is a median ratio within this distance of 1.
pub const SAME_TIME: f64 = 0.05;
/// Claim 2: "no visible loss" is a share of differing pixels under this.
pub const NO_VISIBLE_LOSS: f64 = 0.001;
/// Claim 4: the paper's mean distance ratio (43.2 to 43.7 %).
pub const PAPER_DISTANCE_RATIO: f64 = 0.4333;
/// Claim 4: "near" the paper's ratio is a mean within this many (fraction) points of it.
pub const DISTANCE_NEAR: f64 = 0.10;
/// Claim 4: "nearly constant" is a spread (max - min) of at most this.
pub const DISTANCE_CONSTANT: f64 = 0.05;
/// Claim 6: "linear" holds when every mesh is within this relative distance of the fit ...
pub const LINEAR_HOLDS: f64 = 0.15;
/// ... and holds in part within this one.
pub const LINEAR_IN_PART: f64 = 0.35;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Verdict {
    Holds,
    HoldsInPart,
    DoesNotHold,
    /// The intervals do not decide it (or too few samples).
    Inconclusive,
    NotEvaluated,
}

/// A test on intervals: passed, failed, or undecided (the interval straddles the threshold).
type Tri = Option<bool>;

/// All of several three-way tests: false if any fails, true if all pass, else undecided.
fn all3(v: impl IntoIterator<Item = Tri>) -> Tri {
    let v: Vec<Tri> = v.into_iter().collect();
    if v.contains(&Some(false)) {
        Some(false)
    } else if v.iter().all(|x| *x == Some(true)) {
        Some(true)
    } else {
        None
    }
}

/// `x < limit` for an interval `[lo, hi]`.
fn below(lo: f64, hi: f64, limit: f64) -> Tri {
    if hi < limit {
        Some(true)
    } else if lo >= limit {
        Some(false)
    } else {
        None
    }
}

/// What the verdicts of a run depend on besides its rows.
#[derive(Clone, Copy, Debug, Default)]
pub struct Conditions {
    /// A `--quick` run: verdicts say they are unsure.
    pub quick: bool,
    /// Some rounds ran beside another process's load: timing verdicts say so (their intervals
    /// leave those rounds out where enough remain, and widen where they cannot).
    pub busy: bool,
    /// The A/A control's interval half-width as a fraction (0.05: +-5 %); claim 6, which has no
    /// interval of its own, is judged on deviations widened by it.
    pub noise: Option<f64>,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::HoldsInPart => "holds in part",
            Verdict::DoesNotHold => "does not hold",
            Verdict::Inconclusive => "inconclusive",
            Verdict::NotEvaluated => "not evaluated",
        }
    }

    /// Two tests of one claim: both pass, neither, or one; undecided if either is.
    fn of_two(a: Tri, b: Tri) -> Verdict {
        match (a, b) {
            (Some(true), Some(true)) => Verdict::Holds,
            (Some(false), Some(false)) => Verdict::DoesNotHold,
            (Some(_), Some(_)) => Verdict::HoldsInPart,
            _ => Verdict::Inconclusive,
        }
    }
}

pub struct Claim {
    pub number: u32,
    pub statement: &'static str,
    pub verdict: Verdict,
    pub evidence: String,
    pub why: String,
}

/// A claim's verdict on this run's rows, with the numbers behind it.
pub struct Judged {
    pub verdict: Verdict,
    pub evidence: String,
    pub why: String,
}

/// One of the paper's claims: its statement, what the evidence is when the run lacks the cells,
/// and its judge (`None`: the run has no cells for it).
pub struct ClaimDef {
    pub number: u32,
    pub statement: &'static str,
    pub missing: &'static str,
    pub judge: fn(&[SummaryRow], &Conditions) -> Option<Judged>,
    /// Whether the verdict rests on timings (a busy machine or too few samples make it
    /// inconclusive); claim 5 rests on images only.
    pub timed: bool,
}

pub const CLAIMS: [ClaimDef; 6] = [
    ClaimDef {
        number: 1,
        statement: "angle 30 degrees is faster than no test (ratio 0.63 to 0.75) but loses triangles",
        missing: "no angle-30 cells in this run",
        judge: angle_30,
        timed: true,
    },
    ClaimDef {
        number: 2,
        statement: "angle 45 degrees takes about the same time as no test (0.99 to 1.00), with no visible loss",
        missing: "no angle-45 cells in this run",
        judge: angle_45,
        timed: true,
    },
    ClaimDef {
        number: 3,
        statement: "angle 60 degrees is slower than no test (1.22 to 1.25): the angle costs more than it saves",
        missing: "no angle-60 cells in this run",
        judge: angle_60,
        timed: true,
    },
    ClaimDef {
        number: 4,
        statement: "distance comparison takes 43.2 to 43.7 % of the time without it, nearly constant across meshes",
        missing: "no distance cells in this run",
        judge: distance_ratio,
        timed: true,
    },
    ClaimDef {
        number: 5,
        statement: "distance comparison gives the same image as no test",
        missing: "no distance cells in this run",
        judge: distance_image,
        timed: false,
    },
    ClaimDef {
        number: 6,
        statement: "(implicit) time without a test grows linearly with the triangle count",
        missing: "fewer than two meshes",
        judge: linear,
        timed: true,
    },
];

/// Every claim judged on `rows`.
pub fn claims(rows: &[SummaryRow], c: &Conditions) -> Vec<Claim> {
    let fewest = rows.iter().map(|r| r.repetitions).min().unwrap_or(0);
    CLAIMS
        .iter()
        .map(|d| {
            let mut j = (d.judge)(rows, c).unwrap_or(Judged {
                verdict: Verdict::NotEvaluated,
                evidence: d.missing.into(),
                why: String::new(),
            });
            if d.timed && j.verdict != Verdict::NotEvaluated {
                let reason = ((fewest as usize) < MIN_SAMPLES)
                    .then(|| format!("too few samples ({fewest} repetitions; {MIN_SAMPLES} at least) to decide"));
                if c.busy {
                    j.evidence += " (the machine was busy in some rounds: see the A/A control in REPORT.md)";
                }
                if let Some(reason) = reason {
                    j.verdict = Verdict::Inconclusive;
                    j.why = format!("{reason}. {}", j.why);
                }
                if c.quick {
                    j.evidence += " (unsure: a --quick run)";
                }
            }
            Claim { number: d.number, statement: d.statement, verdict: j.verdict, evidence: j.evidence, why: j.why }
        })
        .collect()
}

/// The reason a verdict is inconclusive when its intervals straddle a threshold.
const STRADDLES: &str = "inconclusive: some 95 % interval straddles the threshold";

/// claims.md: every claim with its verdict, evidence and reasons, then the cost model.
pub fn claims_md(rows: &[SummaryRow], c: &Conditions) -> String {
    let mut s = String::from(
        "# The paper's claims, checked\n\nEach conclusion of the paper with our numbers from this run and a verdict. \
         Ratios are median render time with the test over median time without it, on the same mesh, scene and \
         machine.\n\n",
    );
    for cl in claims(rows, c) {
        let _ =
            writeln!(s, "## {}. {}\n\n**Verdict: {}.** {}\n", cl.number, cl.statement, cl.verdict.text(), cl.evidence);
        if !cl.why.is_empty() {
            let _ = writeln!(s, "Why: {}\n", cl.why);
        }
    }
    s.push_str(&cost_model_md(rows));
    s
}

fn list(rs: &[&SummaryRow], f: impl Fn(&SummaryRow) -> String) -> String {
    rs.iter().map(|r| format!("{} {}", md(&r.mesh), f(r))).collect::<Vec<_>>().join(", ")
}

fn ratio(r: &SummaryRow) -> String {
    format!("{:.2}x", r.ratio_vs_ref)
}

fn ratio_corrupted(r: &SummaryRow) -> String {
    format!("{:.2}x{}", r.ratio_vs_ref, if r.corrupted { " corrupted" } else { "" })
}

fn angle_rows<'a>(rows: &'a [SummaryRow], a: f32, form: &str, simd: bool) -> Vec<&'a SummaryRow> {
    rows.iter()
        .filter(|r| r.angle_deg == Some(a) && r.angle_form.as_deref() == Some(form))
        .filter(|r| if simd { r.is_simd() } else { r.is_scalar() })
        .collect()
}

/// The other forms and kernels of an angle claim's cells, after its evidence.
fn angle_note(rows: &[SummaryRow], a: f32) -> String {
    let c = angle_rows(rows, a, "cosine", false);
    let mut note = String::new();
    if !c.is_empty() {
        note = format!(" Sqrt-free form: {}.", list(&c, ratio_corrupted));
    }
    // The same cells with the SIMD kernel (each against `none` with the SIMD kernel).
    for form in ["acos", "cosine"] {
        let simd = angle_rows(rows, a, form, true);
        if !simd.is_empty() {
            note += &format!(" SIMD kernel, {form} form: {}.", list(&simd, ratio_corrupted));
        }
    }
    note
}

fn angle_30(rows: &[SummaryRow], _: &Conditions) -> Option<Judged> {
    let a30 = angle_rows(rows, 30.0, "acos", false);
    if a30.is_empty() {
        return None;
    }
    let faster = all3(a30.iter().map(|r| below(r.ratio_ci_low, r.ratio_ci_high, 1.0)));
    let lost = a30.iter().any(|r| r.corrupted);
    Some(Judged {
        verdict: Verdict::of_two(faster, Some(lost)),
        evidence: format!(
            "time ratios {}; differing pixels {}.{}",
            list(&a30, ratio),
            list(&a30, |r| format!("{}", r.pixels_differing)),
            angle_note(rows, 30.0)
        ),
        why: if faster.is_none() {
            STRADDLES.into()
        } else if faster == Some(true) {
            "the pre-test rejects most triangles and costs less than the tests it saves".into()
        } else {
            "here the paper's acos-based test costs more per triangle than the full Moller-Trumbore test it tries to \
             skip, so skipping 70 % of the full tests does not pay for it; the sqrt-free form shows what a cheap \
             predicate gains"
                .into()
        },
    })
}

fn angle_45(rows: &[SummaryRow], _: &Conditions) -> Option<Judged> {
    let a45 = angle_rows(rows, 45.0, "acos", false);
    if a45.is_empty() {
        return None;
    }
    // Within SAME_TIME of 1: the interval inside the band passes, an interval wholly outside fails.
    let same = all3(a45.iter().map(|r| {
        if r.ratio_ci_low >= 1.0 - SAME_TIME && r.ratio_ci_high <= 1.0 + SAME_TIME {
            Some(true)
        } else if r.ratio_ci_high < 1.0 - SAME_TIME || r.ratio_ci_low > 1.0 + SAME_TIME {
            Some(false)
        } else {
            None
        }
    }));
    let clean = a45.iter().all(|r| r.pixels_differing_fraction < NO_VISIBLE_LOSS);
    Some(Judged {
        verdict: Verdict::of_two(same, Some(clean)),
        evidence: format!(
            "time ratios {}; differing pixels {}.{}",
            list(&a45, ratio),
            list(&a45, |r| format!("{} ({:.3} %)", r.pixels_differing, 100.0 * r.pixels_differing_fraction)),
            angle_note(rows, 45.0)
        ),
        why: format!(
            "'same time' is read as a 95 % interval within {:.0} % of none, 'no visible loss' as under {:.1} % of \
             pixels differing; {}",
            100.0 * SAME_TIME,
            100.0 * NO_VISIBLE_LOSS,
            if same.is_none() {
                STRADDLES
            } else if same == Some(true) {
                "the saved full tests balance the predicate's cost"
            } else {
                "the predicate's cost and the tests it saves do not balance on this machine"
            }
        ),
    })
}

fn angle_60(rows: &[SummaryRow], _: &Conditions) -> Option<Judged> {
    let a60 = angle_rows(rows, 60.0, "acos", false);
    if a60.is_empty() {
        return None;
    }
    // Slower: the whole interval above 1; not slower: the whole interval at or below 1.
    let tests: Vec<Tri> = a60.iter().map(|r| below(r.ratio_ci_low, r.ratio_ci_high, 1.0).map(|b| !b)).collect();
    let slower = tests.iter().filter(|t| **t == Some(true)).count();
    Some(Judged {
        verdict: if tests.contains(&None) {
            Verdict::Inconclusive
        } else if slower == a60.len() {
            Verdict::Holds
        } else if slower > 0 {
            Verdict::HoldsInPart
        } else {
            Verdict::DoesNotHold
        },
        evidence: format!(
            "time ratios {}; test ratios {}.{}",
            list(&a60, ratio),
            list(&a60, |r| format!("{:.2}", r.tests_ratio_vs_ref)),
            angle_note(rows, 60.0)
        ),
        why: "at 60 degrees the cone passes about half the triangles, so nearly every triangle pays the predicate and \
              half of them the full test too"
            .into(),
    })
}

fn distance_rows(rows: &[SummaryRow], simd: bool) -> Vec<&SummaryRow> {
    rows.iter().filter(|r| r.mode_kind == "distance" && if simd { r.is_simd() } else { r.is_scalar() }).collect()
}

fn distance_ratio(rows: &[SummaryRow], _: &Conditions) -> Option<Judged> {
    let dist = distance_rows(rows, false);
    if dist.is_empty() {
        return None;
    }
    let dist_simd = distance_rows(rows, true);
    let simd_note = if dist_simd.is_empty() {
        String::new()
    } else {
        format!(
            " With the SIMD kernel (distance-simd over none-simd): {}.",
            list(&dist_simd, |r| format!("{:.1} %", 100.0 * r.ratio_vs_ref))
        )
    };
    let rs: Vec<f64> = dist.iter().map(|r| r.ratio_vs_ref).collect();
    let (lo, hi) = (rs.iter().copied().fold(f64::INFINITY, f64::min), rs.iter().copied().fold(0.0, f64::max));
    let mean = rs.iter().sum::<f64>() / rs.len() as f64;
    // On the intervals: the mean of the cells' lows and of their highs, and the spread at its
    // widest (max high - min low) and narrowest (max low - min high).
    let n = dist.len() as f64;
    let (mlo, mhi) =
        (dist.iter().map(|r| r.ratio_ci_low).sum::<f64>() / n, dist.iter().map(|r| r.ratio_ci_high).sum::<f64>() / n);
    let (band_lo, band_hi) = (PAPER_DISTANCE_RATIO - DISTANCE_NEAR, PAPER_DISTANCE_RATIO + DISTANCE_NEAR);
    let near = if mlo >= band_lo && mhi <= band_hi {
        Some(true)
    } else if mhi < band_lo || mlo > band_hi {
        Some(false)
    } else {
        None
    };
    let max_of = |f: fn(&SummaryRow) -> f64| dist.iter().map(|r| f(r)).fold(f64::NEG_INFINITY, f64::max);
    let min_of = |f: fn(&SummaryRow) -> f64| dist.iter().map(|r| f(r)).fold(f64::INFINITY, f64::min);
    let widest = max_of(|r| r.ratio_ci_high) - min_of(|r| r.ratio_ci_low);
    let narrowest = max_of(|r| r.ratio_ci_low) - min_of(|r| r.ratio_ci_high);
    let constant = if widest <= DISTANCE_CONSTANT {
        Some(true)
    } else if narrowest > DISTANCE_CONSTANT {
        Some(false)
    } else {
        None
    };
    Some(Judged {
        verdict: Verdict::of_two(near, constant),
        evidence: format!(
            "scalar kernel (the paper's algorithm) {:.1} to {:.1} % (mean {:.1} %): {}; full tests kept {}.{simd_note}",
            100.0 * lo,
            100.0 * hi,
            100.0 * mean,
            list(&dist, |r| format!("{:.1} %", 100.0 * r.ratio_vs_ref)),
            list(&dist, |r| format!("{:.3} %", 100.0 * r.tests_ratio_vs_ref))
        ),
        why: format!(
            "'near' is read as a mean (of the 95 % intervals) within {:.0} points of {:.1} %, 'constant' as a spread \
             of at most {:.0} points; the test removes almost every full test, so what remains is the predicate's cost \
             per triangle, which is the same on every mesh",
            100.0 * DISTANCE_NEAR,
            100.0 * PAPER_DISTANCE_RATIO,
            100.0 * DISTANCE_CONSTANT
        ),
    })
}

fn distance_image(rows: &[SummaryRow], _: &Conditions) -> Option<Judged> {
    let dist = distance_rows(rows, false);
    if dist.is_empty() {
        return None;
    }
    let all_dist: Vec<&SummaryRow> = dist.into_iter().chain(distance_rows(rows, true)).collect();
    let bad = all_dist.iter().any(|r| r.pixels_differing > 0 || r.hit_id_mismatches > 0);
    Some(Judged {
        verdict: if bad { Verdict::DoesNotHold } else { Verdict::Holds },
        evidence: format!(
            "differing pixels {}; primary hit mismatches {}",
            list(&all_dist, |r| format!("{} ({})", r.pixels_differing, md(&r.kernel))),
            list(&all_dist, |r| format!("{}", r.hit_id_mismatches))
        ),
        why: "the test is conservative: a hit point lies within the longest side of the vertex, so no hit is ever \
              skipped (tests prove it on 200,000 rays)"
            .into(),
    })
}

/// The largest relative deviation of `time(r)` from the least-squares fit through the origin,
/// `time = k x triangles`; returns `(k, deviation)`.
fn fit(rs: &[&&SummaryRow], time: fn(&SummaryRow) -> f64) -> (f64, f64) {
    let k = rs.iter().map(|r| time(r) * r.triangles as f64).sum::<f64>()
        / rs.iter().map(|r| (r.triangles as f64).powi(2)).sum::<f64>();
    (k, rs.iter().map(|r| (time(r) / (k * r.triangles as f64) - 1.0).abs()).fold(0.0, f64::max))
}

fn linear_class(dev: f64) -> Verdict {
    if dev <= LINEAR_HOLDS {
        Verdict::Holds
    } else if dev <= LINEAR_IN_PART {
        Verdict::HoldsInPart
    } else {
        Verdict::DoesNotHold
    }
}

/// Claim 6, per experiment on the reference mode: a least-squares fit through the origin,
/// `time = k x triangles`, and each mesh's relative deviation from it. Judged on the medians and
/// again on the fastest samples (load only ever slows a render, so the minimum is the estimate a
/// busy machine disturbs least); when the two disagree the claim is inconclusive.
fn linear(rows: &[SummaryRow], c: &Conditions) -> Option<Judged> {
    let none: Vec<&SummaryRow> = rows.iter().filter(|r| r.mode_kind == "none" && r.is_scalar()).collect();
    let mut parts = Vec::new();
    let (mut worst, mut worst_min) = (0.0f64, 0.0f64);
    for e in &distinct(none.iter().map(|r| r.experiment.clone())) {
        let rs: Vec<&&SummaryRow> = none.iter().filter(|r| &r.experiment == e).collect();
        if rs.len() < 2 {
            continue;
        }
        let (k, dev) = fit(&rs, |r| r.time_median_s);
        worst = worst.max(dev);
        worst_min = worst_min.max(fit(&rs, |r| r.time_min_s).1);
        parts.push(format!(
            "{e}: {:.3} us per triangle, largest deviation {:.0} % ({})",
            1e6 * k,
            100.0 * dev,
            rs.iter().map(|r| format!("{} {} s", r.triangles, fmt_s(r.time_median_s))).collect::<Vec<_>>().join(", ")
        ));
    }
    if parts.is_empty() {
        return None;
    }
    let (on_medians, on_minima) = (linear_class(worst), linear_class(worst_min));
    // Widened by the A/A control's interval half-width: a class that a deviation +- that could leave is
    // not decided.
    let nf = c.noise.unwrap_or(0.0);
    let noisy = linear_class((worst - nf).max(0.0)) != linear_class(worst + nf);
    Some(Judged {
        verdict: if on_medians == on_minima && !noisy { on_medians } else { Verdict::Inconclusive },
        evidence: format!("{}; largest deviation on the fastest samples {:.0} %", parts.join("; "), 100.0 * worst_min),
        why: format!(
            "a proportional fit (time = k x triangles) per experiment; 'linear' is read as every mesh within {:.0} % \
             of the fit, on the medians and on the fastest samples alike ({}). Deviations come from how much of each \
             image the mesh covers, which changes the secondary and shadow rays",
            100.0 * LINEAR_HOLDS,
            if noisy {
                "inconclusive: the A/A control's interval could move the deviation across a threshold"
            } else if on_medians == on_minima {
                "they agree"
            } else {
                "inconclusive: they disagree, so the load decided it"
            }
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(mesh: &str, mode_kind: &str, angle: Option<f32>, ratio: f64, ci: (f64, f64), px: u64) -> SummaryRow {
        SummaryRow {
            experiment: "t".into(),
            mesh: mesh.into(),
            mode: mode_kind.into(),
            mode_kind: mode_kind.into(),
            angle_deg: angle,
            angle_form: angle.map(|_| "acos".into()),
            kernel: "scalar".into(),
            reference: "none".into(),
            repetitions: 5,
            ratio_vs_ref: ratio,
            ratio_ci_low: ci.0,
            ratio_ci_high: ci.1,
            pixels_differing: px,
            pixels_differing_fraction: px as f64 / 100.0,
            corrupted: px > 0,
            ..SummaryRow::default()
        }
    }

    fn verdict_in(rows: &[SummaryRow], n: u32, c: &Conditions) -> Verdict {
        claims(rows, c).into_iter().find(|c| c.number == n).unwrap().verdict
    }

    fn verdict(rows: &[SummaryRow], n: u32) -> Verdict {
        verdict_in(rows, n, &Conditions::default())
    }

    #[test]
    fn every_claim_is_not_evaluated_without_its_cells() {
        let cs = claims(&[], &Conditions::default());
        assert_eq!(cs.len(), CLAIMS.len());
        assert!(cs.iter().all(|c| c.verdict == Verdict::NotEvaluated));
        assert_eq!(cs[0].evidence, "no angle-30 cells in this run");
    }

    #[test]
    fn angle_claims_are_decided_by_whole_intervals() {
        // Faster (whole interval under 1) and lossy: claim 1 holds.
        assert_eq!(verdict(&[cell("a", "angle", Some(30.0), 0.7, (0.65, 0.75), 12)], 1), Verdict::Holds);
        // Whole interval over 1, lossy: holds in part.
        assert_eq!(verdict(&[cell("a", "angle", Some(30.0), 1.5, (1.4, 1.6), 12)], 1), Verdict::HoldsInPart);
        // The interval straddles 1: inconclusive, never "holds" or "does not hold".
        assert_eq!(verdict(&[cell("a", "angle", Some(30.0), 0.9, (0.8, 1.01), 12)], 1), Verdict::Inconclusive);
        // 45: the interval inside 1 +- 5 % and clean; wholly outside; straddling the band's edge.
        assert_eq!(verdict(&[cell("a", "angle", Some(45.0), 1.0, (0.97, 1.04), 0)], 2), Verdict::Holds);
        assert_eq!(verdict(&[cell("a", "angle", Some(45.0), 1.2, (1.1, 1.3), 0)], 2), Verdict::HoldsInPart);
        assert_eq!(verdict(&[cell("a", "angle", Some(45.0), 1.04, (1.0, 1.1), 0)], 2), Verdict::Inconclusive);
        // 60: one mesh slower beyond its interval, one not slower beyond its interval; one straddling.
        let a = cell("a", "angle", Some(60.0), 1.3, (1.2, 1.4), 0);
        let b = cell("b", "angle", Some(60.0), 0.8, (0.7, 0.9), 0);
        let c = cell("c", "angle", Some(60.0), 1.1, (0.9, 1.2), 0);
        assert_eq!(verdict(&[a.clone(), b.clone()], 3), Verdict::HoldsInPart);
        assert_eq!(verdict(std::slice::from_ref(&a), 3), Verdict::Holds);
        assert_eq!(verdict(&[a, b, c], 3), Verdict::Inconclusive);
    }

    #[test]
    fn too_few_samples_make_timing_claims_inconclusive_and_a_busy_machine_is_named() {
        let mut fast = cell("a", "angle", Some(30.0), 0.7, (0.65, 0.75), 12);
        let lossy = cell("a", "distance", None, 0.43, (0.42, 0.44), 3);
        let unstable = Conditions { busy: true, ..Conditions::default() };
        let c = &claims(std::slice::from_ref(&fast), &unstable)[0];
        assert!(c.evidence.contains("machine was busy"), "{}", c.evidence);
        // The image claim does not rest on timings.
        assert_eq!(verdict_in(std::slice::from_ref(&lossy), 5, &unstable), Verdict::DoesNotHold);
        fast.repetitions = 2;
        assert_eq!(verdict(std::slice::from_ref(&fast), 1), Verdict::Inconclusive);
        let quick = Conditions { quick: true, ..Conditions::default() };
        fast.repetitions = 5;
        let c = &claims(std::slice::from_ref(&fast), &quick)[0];
        assert!(c.evidence.contains("unsure"), "{}", c.evidence);
    }

    #[test]
    fn distance_claims_use_the_named_thresholds() {
        let d = |mesh, ratio: f64, px| cell(mesh, "distance", None, ratio, (ratio - 0.01, ratio + 0.01), px);
        let near = [d("a", 0.43, 0), d("b", 0.45, 0)];
        assert_eq!(verdict(&near, 4), Verdict::Holds);
        let spread = [d("a", 0.40, 0), d("b", 0.50, 0)];
        assert_eq!(verdict(&spread, 4), Verdict::HoldsInPart);
        let far = [d("a", 0.80, 0), d("b", 0.81, 0)];
        assert_eq!(verdict(&far, 4), Verdict::HoldsInPart);
        // Spread 0.04 to 0.06 depending on where in the intervals: undecided.
        let edge = [d("a", 0.43, 0), d("b", 0.48, 0)];
        assert_eq!(verdict(&edge, 4), Verdict::Inconclusive);
        assert_eq!(verdict(&near, 5), Verdict::Holds);
        assert_eq!(verdict(&[d("a", 0.43, 1)], 5), Verdict::DoesNotHold);
    }

    #[test]
    fn linear_fit_judges_the_largest_deviation_on_medians_and_minima() {
        let mut a = cell("a", "none", None, 1.0, (1.0, 1.0), 0);
        let mut b = a.clone();
        (a.triangles, a.time_median_s, a.time_min_s) = (1000, 1.0, 1.0);
        (b.mesh, b.triangles, b.time_median_s, b.time_min_s) = ("b".into(), 2000, 2.0, 2.0);
        assert_eq!(verdict(&[a.clone(), b.clone()], 6), Verdict::Holds);
        b.time_median_s = 4.0;
        b.time_min_s = 4.0;
        assert_eq!(verdict(&[a.clone(), b.clone()], 6), Verdict::DoesNotHold);
        // The deviation is 44 %; an A/A half-width of 5 % cannot move it under 35 %: still decided.
        let noisy = Conditions { noise: Some(0.05), ..Conditions::default() };
        assert_eq!(verdict_in(&[a.clone(), b.clone()], 6, &noisy), Verdict::DoesNotHold);
        // A busy machine slowed the medians, the fastest samples are linear: inconclusive.
        b.time_min_s = 2.0;
        assert_eq!(verdict(&[a.clone(), b], 6), Verdict::Inconclusive);
        // A 10 % deviation (holds) with an A/A half-width of 10 % could be 20 % (holds in part).
        let mut c = a.clone();
        (c.mesh, c.triangles, c.time_median_s, c.time_min_s) = ("c".into(), 2000, 2.2, 2.2);
        assert_eq!(verdict(&[a.clone(), c.clone()], 6), Verdict::Holds);
        let ten = Conditions { noise: Some(0.10), ..Conditions::default() };
        assert_eq!(verdict_in(&[a, c], 6, &ten), Verdict::Inconclusive);
    }
}
