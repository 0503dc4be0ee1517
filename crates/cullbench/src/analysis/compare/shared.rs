//! The shared change of an experiment: what code every cell runs did, judged once for the whole
//! experiment instead of cell by cell.
//!
//! One cell's time against the yardstick moves between runs by its rounds' noise (2-8 % a round
//! on this project's shared 2-core machine) and cannot show a few percent on its own. A change
//! to code every cell shares (the shading, the camera, the frame) moves all of them by the same
//! factor, and the cells of one mesh, timed in the same stretch of the run, then agree with each
//! other far better than any one of them with itself. Measured on seven default table2 runs
//! of this machine (21 A/A pairs, two of the runs with a core busy): the median over a table's 35
//! cells of their absolute-time shifts moved by at most 1.2 % (SD 0.5 %), where a single cell's
//! shift had an SD of 1.8 %. Per mesh it moved by up to 4 %: the meshes, not the cells, are the
//! independent units (each mesh's group is timed in its own stretch, with its own yardstick).
//!
//! So: per mesh, the median of its cells' shifts (one cell's own change barely moves it); over
//! the meshes, their mean, with a Student-t interval from the spread between meshes (`G - 1`
//! degrees of freedom), and a run level common to the process that the spread between meshes
//! cannot show (its standard error at least `sqrt 2` times [`TAU_FLOOR_TIME`], the floor of one
//! time's between-run noise in each run, not divided by the meshes).
//!
//! It rests on the yardstick tracking the machine: between runs of one build on this machine
//! the yardstick's own time moved by up to 7.4 % (the mean over a table's meshes), and the
//! cells' times against it by at most 1.1 %, so its move is not added to the variance (half of
//! it, as one cell's time test adds, left a 5 % shared change unseen in 6 of 10 idle pairs). A
//! build that changes the yardstick's own speed (its code is fixed, its placement in the binary
//! is not) would read as every cell changed the other way: the line prints the yardstick's move
//! beside the change, and instruction counts (`ab --metric instructions`) tell the two apart. Meshes
//! where a cell's busy rounds could not be left out are left out, and their cells do not take the
//! verdict. Fewer than [`MIN_MESHES`] meshes (mesh and condition groups): not judged (no spread to
//! judge by). The p-values of a comparison's experiments are adjusted together (Bonferroni), at
//! the comparison's false discovery rate, a family of tests beside the cells' (so a comparison's
//! chance of any false call is at most the sum of the two), and the minimum effect applies as to
//! any cell; the detectable change printed is at least the minimum effect.
//!
//! When an experiment's shared change is slower (or faster), each of its cells whose own time
//! was inconclusive, points the same way and has an interval holding the shared change, and
//! whose ratio (if any) was not judged the other way, takes the shared verdict (its evidence
//! agrees with the rest; on its own it could not tell). Any other cell keeps its own verdict.

use crate::analysis::cells::TAU_FLOOR_TIME;
use crate::analysis::estimate::{Shift, Verdict, judge};
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::collections::BTreeMap;

/// The fewest meshes (groups timed apart) a shared change is judged over.
pub const MIN_MESHES: usize = 3;

/// One cell's absolute-time shift between the runs (new minus baseline, a log).
pub struct CellShift<'a> {
    pub experiment: &'a str,
    pub mesh: &'a str,
    pub d: f64,
    /// The mesh's yardstick move between the runs (a log; NaN without yardsticks).
    pub yard: f64,
    /// Its rounds ran beside another process's load that could not be left out.
    pub busy: bool,
}

/// An experiment's shared change.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SharedChange {
    pub experiment: String,
    /// The meshes it rests on, and their cells.
    pub meshes: usize,
    pub cells: usize,
    /// The change, percent, with its 95 % interval.
    pub change_pct: f64,
    pub low_pct: f64,
    pub high_pct: f64,
    pub p: f64,
    /// `p` times the number of experiments judged (at most 1).
    pub p_adjusted: f64,
    /// The smallest shared change this comparison detects at power 0.8, percent.
    pub detectable_pct: f64,
    /// The yardstick's own mean move over the meshes, percent (the machine's, or the build's).
    pub yardstick_pct: f64,
    /// `None` when not judged.
    pub verdict: Option<Verdict>,
    /// Why not judged (empty when judged).
    pub not_judged: String,
    /// The meshes left out (busy): their cells do not take the verdict.
    #[serde(skip)]
    pub left_out: Vec<String>,
}

impl SharedChange {
    /// One line: `table2: +5.0 % (+3.1 to +6.9) over 5 meshes (35 cells): slower`.
    pub fn describe(&self) -> String {
        match self.verdict {
            None => format!("{}: not judged ({})", self.experiment, self.not_judged),
            Some(v) => format!(
                "{}: {:+.1} % ({:+.1} to {:+.1}) over {} meshes ({} cells): {} (could detect {:.1} %; the \
                 yardstick itself {:+.1} %)",
                self.experiment,
                self.change_pct,
                self.low_pct,
                self.high_pct,
                self.meshes,
                self.cells,
                v.word(),
                self.detectable_pct,
                self.yardstick_pct
            ),
        }
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Each experiment's shared change (in the order the experiments first appear in `cells`), at
/// false discovery rate `fdr` and minimum effect `min_effect` (a log).
pub fn shared_changes(cells: &[CellShift], fdr: f64, min_effect: f64) -> Vec<SharedChange> {
    let mut order: Vec<&str> = Vec::new();
    for c in cells {
        if !order.contains(&c.experiment) {
            order.push(c.experiment);
        }
    }
    let mut out: Vec<(SharedChange, Option<Shift>)> = order.iter().map(|e| one(cells, e)).collect();
    let judged = out.iter().filter(|(_, s)| s.is_some()).count().max(1);
    let alpha_one = fdr / judged as f64;
    let pct = |x: f64| 100.0 * x.exp_m1();
    for (c, s) in &mut out {
        let Some(s) = s else { continue };
        c.p_adjusted = (s.p * judged as f64).min(1.0);
        c.verdict = Some(judge(s, c.p_adjusted, fdr, min_effect));
        let t = |q: f64| StudentsT::new(0.0, 1.0, s.df).map_or(f64::NAN, |t| t.inverse_cdf(q));
        c.detectable_pct = pct(((t(1.0 - alpha_one / 2.0) + t(0.8)) * s.sd).max(min_effect));
    }
    out.into_iter().map(|(c, _)| c).collect()
}

/// One experiment's estimate before the correction (its shift, or why none).
fn one(cells: &[CellShift], experiment: &str) -> (SharedChange, Option<Shift>) {
    let mut by_mesh: BTreeMap<&str, (Vec<f64>, bool, f64)> = BTreeMap::new();
    for c in cells.iter().filter(|c| c.experiment == experiment) {
        let e = by_mesh.entry(c.mesh).or_insert((Vec::new(), false, f64::NAN));
        if c.d.is_finite() {
            e.0.push(c.d);
        }
        e.1 |= c.busy;
        e.2 = c.yard;
    }
    let left_out: Vec<String> = by_mesh.iter().filter(|(_, e)| e.1).map(|(m, _)| m.to_string()).collect();
    let busy = left_out.len();
    let usable: Vec<(&str, Vec<f64>, f64)> =
        by_mesh.into_iter().filter(|(_, (d, b, _))| !b && !d.is_empty()).map(|(m, (d, _, y))| (m, d, y)).collect();
    let mut c = SharedChange {
        experiment: experiment.to_string(),
        meshes: usable.len(),
        cells: usable.iter().map(|(_, d, _)| d.len()).sum(),
        change_pct: f64::NAN,
        low_pct: f64::NAN,
        high_pct: f64::NAN,
        p: f64::NAN,
        p_adjusted: f64::NAN,
        detectable_pct: f64::NAN,
        yardstick_pct: f64::NAN,
        verdict: None,
        not_judged: String::new(),
        left_out,
    };
    let g = usable.len();
    if g < MIN_MESHES {
        let left = if busy > 0 {
            format!("{busy} of {} meshes ran beside another process's load (left out), {g} remain", busy + g)
        } else {
            format!("{g} meshes")
        };
        c.not_judged = format!(
            "{left}: a shared change needs {MIN_MESHES} or more, each timed in its own stretch of the run, to show \
             its spread"
        );
        return (c, None);
    }
    let yards: Vec<f64> = usable.iter().map(|u| u.2).filter(|y| y.is_finite()).collect();
    let yard = if yards.is_empty() { 0.0 } else { yards.iter().sum::<f64>() / yards.len() as f64 };
    let levels: Vec<f64> = usable.into_iter().map(|(_, mut d, _)| median(&mut d)).collect();
    let mean = levels.iter().sum::<f64>() / g as f64;
    let sd = (levels.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (g - 1) as f64).sqrt();
    c.yardstick_pct = 100.0 * yard.exp_m1();
    let se = (sd / (g as f64).sqrt()).max(std::f64::consts::SQRT_2 * TAU_FLOOR_TIME);
    let df = (g - 1) as f64;
    let t = StudentsT::new(0.0, 1.0, df).expect("df >= 2");
    let half = t.inverse_cdf(0.975) * se;
    let p = (2.0 * t.cdf(-(mean / se).abs())).clamp(0.0, 1.0);
    let pct = |x: f64| 100.0 * x.exp_m1();
    (c.change_pct, c.low_pct, c.high_pct, c.p) = (pct(mean), pct(mean - half), pct(mean + half), p);
    (c, Some(Shift { d: mean, sd: se, low: mean - half, high: mean + half, p, df }))
}
