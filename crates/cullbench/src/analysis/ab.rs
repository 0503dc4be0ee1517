//! `cullbench ab`'s statistics: two builds measured in alternating rounds (A B, B A, ...), each
//! round a fresh process per build, every cell once per round. A cell's change is estimated from
//! its per-round paired log differences `d_r = ln(head_r) - ln(base_r)` (the two processes of a
//! round ran back to back, so a slow spell of the machine hits both): their mean, a Student-t
//! interval and p-value; the p-values of all cells are adjusted together (Benjamini-Hochberg).
//! Each round being a fresh pair of processes, the rounds sample the process-level noise (layout,
//! the machine's state) that rounds inside one process cannot.
//!
//! Verdicts: `slower` / `faster` when the change is significant at the false discovery rate and
//! beyond the equivalence margin; `same` when the whole interval lies within plus or minus the
//! margin; else `inconclusive`. Instruction counts are the same statistic on a quantity whose
//! rounds agree (to the spread measured and stated), with a margin of 0.1 % by default.

use super::estimate::Verdict;
use super::significance::benjamini_hochberg;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::path::PathBuf;

/// The false discovery rate of an ab's verdicts.
pub const FDR: f64 = 0.02;

/// One build.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Side {
    /// As given (`--base`, `--head`).
    pub rev: String,
    /// The commit it was built from, when known (a commit REV, or the binary's `version --json`).
    pub commit: Option<String>,
    #[serde(skip)]
    pub binary: PathBuf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    Time,
    Instructions,
}

/// One cell's result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AbCell {
    pub experiment: String,
    pub mesh: String,
    pub mode: String,
    pub verdict: String,
    /// The median per-round value of each build (seconds, or instructions).
    pub base_value: Option<f64>,
    pub head_value: Option<f64>,
    pub change_pct: Option<f64>,
    pub low_pct: Option<f64>,
    pub high_pct: Option<f64>,
    pub p_adjusted: Option<f64>,
    /// The rounds' SD of the paired log difference, percent.
    pub spread_pct: Option<f64>,
    pub rounds: usize,
    pub counters_changed: Vec<String>,
    pub image_pixels_differing: Option<u64>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct AbReport {
    pub base: Side,
    pub head: Side,
    pub metric: Metric,
    pub margin: f64,
    pub precision: f64,
    pub false_discovery_rate: f64,
    pub rounds: usize,
    pub seconds: f64,
    pub cells: Vec<AbCell>,
    pub difference: bool,
}

/// One cell's change between the builds.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Change {
    pub rounds: usize,
    /// Mean paired log difference (head - base), and its 95 % interval.
    pub d: f64,
    pub low: f64,
    pub high: f64,
    pub p: f64,
    pub p_adjusted: f64,
    /// The rounds' SD of `d_r`.
    pub sd: f64,
    pub verdict: Verdict,
}

impl Change {
    pub fn pct(x: f64) -> f64 {
        100.0 * x.exp_m1()
    }
    /// Half the interval's width, relative (the precision reached).
    pub fn half_width(&self) -> f64 {
        (self.high - self.low) / 2.0
    }
}

/// `paired`'s result: mean, interval low and high, p-value, SD.
type Paired = (f64, f64, f64, f64, f64);

/// The mean, interval and p-value of paired differences `d` (logs). With no spread (instruction
/// counts that agree exactly) the interval is the point and `p` is 0 for a change, 1 for none.
pub fn paired(d: &[f64]) -> Option<Paired> {
    let n = d.len();
    if n == 0 || d.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mean = d.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return Some((mean, f64::NEG_INFINITY, f64::INFINITY, 1.0, f64::NAN));
    }
    let sd = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let se = sd / (n as f64).sqrt();
    if se == 0.0 {
        return Some((mean, mean, mean, if mean == 0.0 { 1.0 } else { 0.0 }, 0.0));
    }
    let t = StudentsT::new(0.0, 1.0, (n - 1) as f64).ok()?;
    let half = t.inverse_cdf(0.975) * se;
    let p = (2.0 * t.cdf(-(mean / se).abs())).clamp(0.0, 1.0);
    Some((mean, mean - half, mean + half, p, sd))
}

/// The verdicts of every cell: `d[i]` the paired differences of cell `i` (None: not measured
/// on both sides), at false discovery rate `fdr` and equivalence margin `margin` (relative).
pub fn judge_all(d: &[Option<Vec<f64>>], fdr: f64, margin: f64) -> Vec<Option<Change>> {
    let stats: Vec<Option<(usize, Paired)>> =
        d.iter().map(|x| x.as_ref().and_then(|v| Some((v.len(), paired(v)?)))).collect();
    let ps: Vec<f64> = stats.iter().flatten().map(|(_, s)| s.3).collect();
    let mut q = benjamini_hochberg(&ps).into_iter();
    let m = margin.ln_1p();
    stats
        .into_iter()
        .map(|s| {
            let (n, (d, low, high, p, sd)) = s?;
            let p_adjusted = q.next().unwrap_or(1.0);
            let verdict = if p_adjusted <= fdr && d > m {
                Verdict::Slower
            } else if p_adjusted <= fdr && d < -m {
                Verdict::Faster
            } else if low >= -m && high <= m {
                Verdict::Same
            } else {
                Verdict::Inconclusive
            };
            Some(Change { rounds: n, d, low, high, p, p_adjusted, sd, verdict })
        })
        .collect()
}

/// The per-cell instruction counts of one callgrind output file (`cullbench-cell <mesh> <mode>`
/// dumps, `run::instructions`): `(mesh, mode, Ir)`. A file of another dump is skipped.
pub fn parse_callgrind(text: &str) -> Option<(String, String, u64)> {
    let mut cell = None;
    let mut total = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("desc: Trigger: Client Request: ") {
            let name = rest.strip_prefix(crate::results::labels::INSTRUCTIONS_DUMP_PREFIX)?;
            let (mesh, mode) = name.split_once(' ')?;
            cell = Some((mesh.to_string(), mode.trim().to_string()));
        } else if let Some(v) = line.strip_prefix("summary: ").or_else(|| line.strip_prefix("totals: ")) {
            total = v.split_whitespace().next().and_then(|x| x.parse::<u64>().ok());
        }
    }
    let (mesh, mode) = cell?;
    Some((mesh, mode, total?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paired_rounds_give_the_change_and_its_interval() {
        // Head 5 % slower in every round, with noise of 1 % a round.
        let d: Vec<f64> = [0.05, 0.06, 0.04, 0.055, 0.045, 0.05].iter().map(|x| f64::ln_1p(*x)).collect();
        let (mean, low, high, p, _) = paired(&d).unwrap();
        assert!(low < mean && mean < high && low > 0.03 && high < 0.07 && p < 1e-4, "{mean} {low} {high} {p}");
        // No spread: the point, p 0 for a change, 1 for none.
        assert_eq!(paired(&[0.01, 0.01]).unwrap().3, 0.0);
        assert_eq!(paired(&[0.0, 0.0]).unwrap().3, 1.0);
        assert!(paired(&[]).is_none() && paired(&[f64::NAN]).is_none());
    }

    #[test]
    fn verdicts_need_significance_and_the_margin() {
        let v = |x: &[f64]| Some(x.iter().map(|d| f64::ln_1p(*d)).collect::<Vec<_>>());
        let cells = [
            v(&[0.05, 0.052, 0.048, 0.051]),     // 5 % slower, tight: slower
            v(&[-0.05, -0.052, -0.048, -0.051]), // faster
            v(&[0.001, -0.001, 0.0005, 0.0]),    // same within 1 %
            v(&[0.05, -0.04, 0.08, -0.06]),      // wide: inconclusive
            v(&[0.004, 0.004, 0.004]),           // a real 0.4 % with no spread, within the margin: same
            None,
        ];
        let got: Vec<Option<Verdict>> =
            judge_all(&cells, 0.02, 0.01).iter().map(|c| c.as_ref().map(|c| c.verdict)).collect();
        use Verdict::*;
        assert_eq!(got, [Some(Slower), Some(Faster), Some(Same), Some(Inconclusive), Some(Same), None]);
        // The same 0.4 % with a margin of 0.1 % (instructions): slower.
        assert_eq!(judge_all(&cells[4..5], 0.02, 0.001)[0].as_ref().unwrap().verdict, Slower);
    }

    #[test]
    fn a_callgrind_dump_names_its_cell_and_count() {
        let text = "version: 1\ncreator: callgrind-3.19.0\npid: 12\ncmd: x\npart: 3\n\ndesc: I1 cache: \n\
                    desc: Trigger: Client Request: cullbench-cell dolphin angle-45\n\npositions: line\nevents: Ir\n\
                    summary: 123456789\n\nfl=(1) x\nfn=(1) y\n0 5\n\ntotals: 123456789\n";
        assert_eq!(parse_callgrind(text), Some(("dolphin".into(), "angle-45".into(), 123456789)));
        assert_eq!(parse_callgrind("desc: Trigger: Program termination\nsummary: 5\n"), None);
    }
}
