//! `history bisect`: the first commit between a good and a bad one where one cell's ratio (or
//! time, or instruction count) changed, on a noisy machine.
//!
//! Every decision is paired. A round runs the good end, the commit under test and the bad end,
//! each in a fresh process of its build, back to back (the order alternating between rounds), so
//! a slow spell of the machine hits all three. A run gives one value: the log of the cell's
//! time, of its time over its reference's (timed in the same process), or of its count. A round
//! gives the step `s = x_bad - x_good` and the commit's position `e = 2 x_c - x_good - x_bad`,
//! which is `-S` when the commit is at the good level and `+S` at the bad one (`S` the step).
//! The commit is called by the likelihood of its rounds' positions under the two, each round's
//! noise a Student-t of 4 degrees of freedom whose scale is pooled, robustly (median absolute
//! residual), over every round of the search: at least [`MIN_ROUNDS`] rounds are taken, and a
//! wild round (a slow spell caught by one process) neither decides a commit nor widens the noise
//! of the others. While the posterior is below the asked confidence more rounds are run, up to
//! `max_rounds`; the answer's confidence is the product of its steps' probabilities (all of them
//! right), and below the asked one the command prints the answer as INCONCLUSIVE and exits 1.
//! Before the search the two ends are run in paired rounds until the median of their step is
//! three standard errors from zero (or `max_rounds` pass: an error).
//!
//! Instruction counts are deterministic (a build counts itself within 0.005 %): one run a
//! commit, paired with the ends' single runs, decides it against a floor of 0.01 %.
//!
//! The search halves the range as git bisect does, over the commits whose measured code changed,
//! skipping commits that do not build or run.

use super::Commit;
use super::build::ensure_built;
use super::execute::ExperimentFile;
use super::store::{BuildStatus, Store};
use crate::analysis::ab;
use crate::results::escape::terminal;
use anyhow::{Result, bail};
use std::collections::BTreeMap;
use std::path::Path;

/// What is compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    Ratio,
    Time,
    /// The cell's render counted by callgrind (`history::sample`): deterministic, so one run a
    /// commit decides it.
    Instructions,
}

impl Metric {
    /// The noise floor of one run's value (log units): 1 % for the clock, 0.01 % for a count (a
    /// build against itself counts within 0.001-0.005 %, docs/regression-tracking.md).
    pub fn min_tau(self) -> f64 {
        if self == Metric::Instructions { 1e-4 } else { MIN_TAU }
    }
    /// Paired rounds a decision takes at least.
    fn min_rounds(self) -> usize {
        if self == Metric::Instructions { 1 } else { MIN_ROUNDS }
    }
}

/// One fresh run of a commit's build: the log of its value, or `None` when the commit cannot be
/// measured (it does not build, its run fails, or it lacks the cell). The second argument is the
/// commit's run number in this bisect (from 1). The store's ([`store_measure`]) in use; a
/// scripted one in the tests of the search.
pub type Measure<'a> = dyn Fn(&Commit, usize) -> Result<Option<f64>> + 'a;

/// The noise floor of a run of times and ratios (log units).
const MIN_TAU: f64 = 0.01;

/// Paired rounds before a timed step (or the ends' difference) is decided.
pub const MIN_ROUNDS: usize = 3;

/// The store's measurement of `mesh/mode` in `experiment`: a commit is built (or its stored build
/// used), then each call is one fresh process of that build on the experiment as one `ab` round
/// runs it (one repetition), in `<commit>/bisect/<experiment>/run-<k>` of the store (timed), or,
/// with [`Metric::Instructions`], a counted run (one thread, under callgrind) in
/// `<commit>/bisect-instructions/`. A run that fails makes the commit unmeasurable (said on
/// stderr), as a build that fails does.
pub fn store_measure<'a>(
    store: &'a Store,
    repo: &'a Path,
    experiment: &'a ExperimentFile,
    mesh: &'a str,
    mode: &'a str,
    metric: Metric,
) -> impl Fn(&Commit, usize) -> Result<Option<f64>> + 'a {
    move |c: &Commit, k: usize| {
        let built = ensure_built(store, repo, c)?;
        if built.status != BuildStatus::Built {
            return Ok(None);
        }
        let (binary, _) = store.trusted_binary(&c.id)?;
        let (am, dir) = match metric {
            Metric::Instructions => (ab::Metric::Instructions, store.commit_dir(&c.id)?.join("bisect-instructions")),
            _ => (ab::Metric::Time, store.commit_dir(&c.id)?.join("bisect").join(&experiment.name)),
        };
        let dir = store.checked(&dir)?;
        crate::results::atomic::create_dir(&dir)?;
        let copy = super::sample::round_experiment(&experiment.path, &dir, am, false)?;
        let side = ab::Side { rev: c.short().to_string(), commit: Some(c.id.clone()), binary };
        let out = store.checked(&dir.join(format!("run-{k}")))?;
        let s = match super::sample::run_one(&side, &copy, &out, am) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("  {}: {}", c.short(), terminal(&format!("{e:#}")));
                return Ok(None);
            }
        };
        let value = |m: &str| s.values.get(&(mesh.to_string(), m.to_string())).copied().filter(|v| *v > 0.0);
        let Some(v) = value(mode) else { return Ok(None) };
        if metric != Metric::Ratio {
            return Ok(Some(v.ln()));
        }
        let reference = s.rows.iter().find(|r| r.mesh == mesh && r.mode == mode).map(|r| r.reference.clone());
        match reference {
            Some(r) if !r.is_empty() && r != mode => Ok(value(&r).map(|rv| (v / rv).ln())),
            _ => bail!("{mesh}/{mode} is its own reference in {}; bisect its time (--metric time)", experiment.name),
        }
    }
}

/// Degrees of freedom of the per-round Student-t noise: heavy tails, so a wild round (a slow
/// spell of the shared machine caught by one process) counts as little as an outlier should.
const NU: f64 = 4.0;

/// The per-run noise (log units): a robust scale pooled over every group of rounds, each
/// round's residual about its group's median, divided by its statistic's factor (`sqrt 2` for
/// the ends' step, `sqrt 6` for a commit's position); the median absolute residual times 1.4826
/// (the zero residual of an odd group's median left out), floored at the metric's floor.
fn run_scale(groups: &[(&[f64], f64)], floor: f64) -> f64 {
    let mut res: Vec<f64> = Vec::new();
    for &(xs, factor) in groups.iter().filter(|(xs, _)| xs.len() >= 2) {
        let med = median(xs);
        let mut r: Vec<f64> = xs.iter().map(|x| (x - med).abs() / factor).collect();
        if xs.len() % 2 == 1 {
            let zero = r.iter().position(|&v| v == 0.0);
            if let Some(z) = zero {
                r.swap_remove(z);
            }
        }
        res.extend(r);
    }
    if res.is_empty() { floor } else { (1.4826 * median(&res)).max(floor) }
}

fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// P(commit is at the bad level) from its rounds' positions `es`, each `+s` (bad) or `-s` (good)
/// plus Student-t noise of scale `scale` ([`NU`] degrees of freedom); equal priors.
fn p_bad(es: &[f64], scale: f64, s: f64) -> f64 {
    let ll =
        |mu: f64| -> f64 { es.iter().map(|e| -(NU + 1.0) / 2.0 * (((e - mu) / scale).powi(2) / NU).ln_1p()).sum() };
    1.0 / (1.0 + (ll(-s) - ll(s)).exp())
}

pub struct Bisect<'a> {
    /// The cell, for messages.
    pub mesh: String,
    pub mode: String,
    pub metric: Metric,
    pub confidence: f64,
    /// Paired rounds per decision at most (the ends' difference, and each step).
    pub max_rounds: usize,
    pub measure: &'a Measure<'a>,
    pub log: &'a dyn Fn(&str),
}

/// One decided commit, for the report.
pub struct Step {
    pub commit: Commit,
    /// Paired rounds.
    pub rounds: usize,
    /// `exp(median of x_c - x_good)` over its rounds.
    pub factor: f64,
    pub p_bad: f64,
}

pub struct Answer {
    pub first_bad: Commit,
    pub last_good: Commit,
    /// `exp(median step)` from good to bad, over every paired round of the two ends.
    pub factor: f64,
    pub confidence: f64,
    pub steps: Vec<Step>,
    /// Commits skipped because they do not build or cannot run the experiment.
    pub skipped: Vec<Commit>,
    /// Fresh runs made, every commit counted.
    pub runs: usize,
}

/// The search's state: every run of every commit (by index), and the ends' paired steps.
struct Runs {
    x: BTreeMap<usize, Vec<f64>>,
    steps: Vec<f64>,
    /// The rounds' positions of every decided commit (they share the noise of one cell).
    positions: Vec<Vec<f64>>,
}

impl Bisect<'_> {
    /// A fresh run of commit `i`, recorded; false when it cannot be measured.
    fn run_once(&self, commits: &[Commit], i: usize, runs: &mut Runs) -> Result<bool> {
        let have = runs.x.entry(i).or_default();
        match (self.measure)(&commits[i], have.len() + 1)? {
            Some(v) => {
                have.push(v);
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// The last value of commit `i`.
    fn last(runs: &Runs, i: usize) -> f64 {
        *runs.x[&i].last().expect("measured")
    }

    /// One paired round of the two ends (and, with `c`, of the commit between them, run first
    /// when it has no run yet, so a commit that cannot run costs no run of the ends): the ends'
    /// step, and the commit's position. A count is run once: later rounds reuse it.
    fn round(&self, commits: &[Commit], c: Option<usize>, r: usize, runs: &mut Runs) -> Result<Option<f64>> {
        let n = commits.len();
        let counted = self.metric == Metric::Instructions;
        let mut order: Vec<usize> = [Some(0), c, Some(n - 1)].into_iter().flatten().collect();
        if r % 2 == 1 {
            order.reverse();
        }
        if let Some(c) = c
            && runs.x.get(&c).is_none_or(|v| v.is_empty())
        {
            order.retain(|&i| i != c);
            order.insert(0, c);
        }
        for i in order {
            if counted && runs.x.get(&i).is_some_and(|v| !v.is_empty()) {
                continue;
            }
            if !self.run_once(commits, i, runs)? {
                if Some(i) == c {
                    return Ok(None);
                }
                bail!(
                    "commit {} cannot be measured (it does not build, its run fails, or it lacks {}/{})",
                    commits[i].short(),
                    self.mesh,
                    self.mode
                );
            }
        }
        let (g, b) = (Self::last(runs, 0), Self::last(runs, n - 1));
        if !counted || runs.steps.is_empty() {
            runs.steps.push(b - g);
        }
        Ok(Some(c.map_or(0.0, |c| 2.0 * Self::last(runs, c) - g - b)))
    }

    /// Paired rounds of the ends until their step is three standard errors from zero: the step's
    /// median (robust to a wild round) against its standard error from the pooled noise.
    fn ends_differ(&self, commits: &[Commit], runs: &mut Runs) -> Result<()> {
        let n = commits.len();
        loop {
            self.round(commits, None, runs.steps.len(), runs)?;
            let k = runs.steps.len();
            let s = median(&runs.steps);
            let se = 1.2533 * 2f64.sqrt() * self.scale(runs, &[]) / (k as f64).sqrt();
            let z = s.abs() / se;
            (self.log)(&format!(
                "good {} vs bad {}: x{:.4}, z = {z:.1} after {k} paired rounds",
                commits[0].short(),
                commits[n - 1].short(),
                s.exp()
            ));
            if k >= self.metric.min_rounds() && z >= 3.0 {
                return Ok(());
            }
            if k >= self.max_rounds || self.metric == Metric::Instructions {
                bail!(
                    "{}/{} does not differ measurably between {} and {} (x{:.4}, z = {z:.1} after {k} paired rounds)",
                    self.mesh,
                    self.mode,
                    commits[0].short(),
                    commits[n - 1].short(),
                    s.exp()
                );
            }
        }
    }

    /// The per-run noise from every round so far (and `pos`, the rounds of the commit being
    /// decided).
    fn scale(&self, runs: &Runs, pos: &[f64]) -> f64 {
        let r6 = 6f64.sqrt();
        let mut groups: Vec<(&[f64], f64)> = vec![(&runs.steps, 2f64.sqrt()), (pos, r6)];
        groups.extend(runs.positions.iter().map(|p| (p.as_slice(), r6)));
        run_scale(&groups, self.metric.min_tau())
    }

    /// Paired rounds of commit `c` until it is called with probability `want` (or `max_rounds`);
    /// `None` when it cannot be measured.
    fn decide(&self, commits: &[Commit], c: usize, want: f64, runs: &mut Runs) -> Result<Option<Step>> {
        let mut pos = Vec::new();
        loop {
            let Some(e) = self.round(commits, Some(c), pos.len(), runs)? else { return Ok(None) };
            pos.push(e);
            let s = median(&runs.steps);
            let p = p_bad(&pos, 6f64.sqrt() * self.scale(runs, &pos), s);
            let k = pos.len();
            let done = self.metric == Metric::Instructions
                || (k >= self.metric.min_rounds() && p.max(1.0 - p) >= want)
                || k >= self.max_rounds;
            if done {
                // x_c - x_good = (e + s) / 2.
                let factor = ((median(&pos) + s) / 2.0).exp();
                runs.positions.push(pos);
                return Ok(Some(Step { commit: commits[c].clone(), rounds: k, factor, p_bad: p }));
            }
        }
    }

    pub fn run(&self, commits: &[Commit]) -> Result<Answer> {
        let n = commits.len();
        if n < 2 {
            bail!("--good and --bad must be two different commits, the good one an ancestor of the bad one");
        }
        let mut runs = Runs { x: BTreeMap::new(), steps: Vec::new(), positions: Vec::new() };
        self.ends_differ(commits, &mut runs)?;
        let mut skipped: Vec<Commit> = Vec::new();
        let (mut lo, mut hi) = (0, n - 1);
        let mut confidence = 1.0;
        let mut steps = Vec::new();
        // Each step is decided to the asked confidence's share of the search's steps, so that
        // their product (the answer's confidence) can reach it.
        let want = self.confidence.powf(1.0 / ((n - 1) as f64).log2().ceil().max(1.0));
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            // Skip commits that cannot be measured: the others of the range, nearest first.
            let mut order: Vec<usize> =
                (lo + 1..hi).filter(|&i| !skipped.iter().any(|s| s.id == commits[i].id)).collect();
            order.sort_by_key(|&i| (i.abs_diff(mid), i));
            let mut decided = None;
            for c in order {
                if let Some(step) = self.decide(commits, c, want, &mut runs)? {
                    decided = Some((c, step));
                    break;
                }
                (self.log)(&format!("  skipping {} (does not build or run)", commits[c].short()));
                skipped.push(commits[c].clone());
            }
            let Some((c, step)) = decided else { break };
            let subject = crate::results::escape::shorten(&commits[c].subject, 50);
            (self.log)(&format!(
                "{} {subject}: x{:.4} of good, P(bad) = {:.3} after {} paired rounds",
                commits[c].short(),
                step.factor,
                step.p_bad,
                step.rounds
            ));
            confidence *= step.p_bad.max(1.0 - step.p_bad);
            if step.p_bad >= 0.5 {
                hi = c
            } else {
                lo = c
            }
            steps.push(step);
        }
        let factor = median(&runs.steps).exp();
        Ok(Answer {
            first_bad: commits[hi].clone(),
            last_good: commits[lo].clone(),
            factor,
            confidence,
            steps,
            skipped,
            runs: runs.x.values().map(Vec::len).sum(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_commit_is_called_by_the_level_its_rounds_are_near_and_unsure_in_between() {
        let s = -0.6;
        assert!(p_bad(&[-0.58, -0.61, -0.6], 0.05, s) > 0.999);
        assert!(p_bad(&[0.6, 0.57, 0.62], 0.05, s) < 0.001);
        let mid = p_bad(&[0.0, 0.01, -0.01], 0.05, s);
        assert!((mid - 0.5).abs() < 1e-9, "{mid}");
        // Noise as large as the step leaves a near-bad commit uncertain.
        let p = p_bad(&[-0.3, -0.5, -0.2], 1.0, s);
        assert!(p > 0.5 && p < 0.95, "{p}");
        // One wild round (at the good level's side, and far beyond) among bad ones does not make
        // a commit good.
        assert!(p_bad(&[-0.6, -0.62, 1.3, -0.58, -0.61], 0.05, s) > 0.99);
    }

    #[test]
    fn the_noise_is_pooled_robustly_and_floored() {
        assert_eq!(run_scale(&[(&[0.1], 2f64.sqrt())], 0.01), 0.01, "one round: only the floor");
        // Residuals about each median, of a known spread: 0.2 a run in both statistics.
        let steps = [0.0, 0.2 * 2f64.sqrt(), -0.2 * 2f64.sqrt(), 0.2 * 2f64.sqrt(), -0.2 * 2f64.sqrt()];
        let pos = [1.0, 1.0 + 0.2 * 6f64.sqrt(), 1.0 - 0.2 * 6f64.sqrt()];
        let t = run_scale(&[(&steps, 2f64.sqrt()), (&pos, 6f64.sqrt())], 0.01);
        assert!((t - 0.2 * 1.4826).abs() < 1e-9, "{t}");
        // A wild round does not move it.
        let wild = [0.0, 0.2 * 2f64.sqrt(), -0.2 * 2f64.sqrt(), 0.2 * 2f64.sqrt(), 9.0];
        let w = run_scale(&[(&wild, 2f64.sqrt()), (&pos, 6f64.sqrt())], 0.01);
        assert!((w - t).abs() < 1e-9, "{w}");
        assert_eq!(run_scale(&[(&[0.5, 0.5, 0.5], 1.0)], 0.01), 0.01);
    }

    fn commits(n: usize) -> Vec<Commit> {
        (0..n)
            .map(|i| Commit { id: format!("{i:040x}"), subject: format!("commit {i}"), date: String::new() })
            .collect()
    }

    type Calls = std::cell::RefCell<Vec<(usize, usize)>>;

    /// A scripted measurement: commit `i`'s level `level(i)` plus noise of SD `sd` (a fixed
    /// pseudo-random uniform per commit, run and `seed`, splitmix64), plus `wild(i, k)`; `None`
    /// for the commits in `broken`.
    fn seeded<'a>(
        level: &'a dyn Fn(usize) -> f64,
        sd: f64,
        broken: &'a [usize],
        wild: &'a dyn Fn(usize, usize) -> f64,
        calls: &'a Calls,
        seed: u64,
    ) -> impl Fn(&Commit, usize) -> Result<Option<f64>> + 'a {
        move |c: &Commit, k: usize| {
            let i = usize::from_str_radix(&c.id, 16).unwrap();
            calls.borrow_mut().push((i, k));
            if broken.contains(&i) {
                return Ok(None);
            }
            // splitmix64 of (commit, run): independent of the other commits' runs.
            let mut z = (i as u64 + (seed << 20)).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                ^ (k as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            let h = (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            Ok(Some(level(i) + h * sd * 3f64.sqrt() + wild(i, k)))
        }
    }

    fn bisect<'a>(metric: Metric, max_rounds: usize, measure: &'a Measure<'a>) -> Bisect<'a> {
        Bisect { mesh: "m".into(), mode: "x".into(), metric, confidence: 0.95, max_rounds, measure, log: &|_| {} }
    }

    const CALM: &dyn Fn(usize, usize) -> f64 = &|_, _| 0.0;

    #[test]
    fn the_search_finds_a_step_past_broken_commits_and_noise_in_paired_rounds() {
        // 14 commits, a 5 % slowdown from commit 9 on, 1 % noise a run, commits 4 and 7 broken.
        let step = |i: usize| if i >= 9 { 0.05f64.ln_1p() } else { 0.0 };
        let calls = Calls::default();
        let m = seeded(&step, 0.01, &[4, 7], CALM, &calls, 0);
        let cs = commits(14);
        let ans = bisect(Metric::Time, 10, &m).run(&cs).unwrap();
        assert_eq!(ans.first_bad.id, cs[9].id, "{:?}", ans.steps.iter().map(|s| &s.commit.subject).collect::<Vec<_>>());
        assert_eq!(ans.last_good.id, cs[8].id);
        assert!(ans.confidence >= 0.95, "{}", ans.confidence);
        assert!((ans.factor - 1.05).abs() < 0.02, "{}", ans.factor);
        // Every decision took paired rounds, never one run.
        assert!(
            ans.steps.iter().all(|s| s.rounds >= MIN_ROUNDS),
            "{:?}",
            ans.steps.iter().map(|s| s.rounds).collect::<Vec<_>>()
        );
        for s in &ans.steps {
            assert!((s.factor - if s.p_bad > 0.5 { 1.05 } else { 1.0 }).abs() < 0.02, "{}", s.factor);
        }
        // A skipped commit is one the search needed: named in the answer only if it was tried,
        // and it cost one run (the ends are run after the commit in a round).
        assert!(ans.skipped.iter().all(|c| c.id == cs[4].id || c.id == cs[7].id));
        for b in [4, 7] {
            assert!(calls.borrow().iter().filter(|c| c.0 == b).count() <= 1);
        }
        assert_eq!(ans.runs + ans.skipped.len(), calls.borrow().len());
    }

    #[test]
    fn one_wild_run_does_not_decide_a_commit() {
        // 12 commits, a 5 % step at 8, 0.5 % noise; the first commit tried (5, good) has its
        // first run 1.96x slow, as a one-run bisect once took for P(bad) = 1.000.
        let step = |i: usize| if i >= 8 { 0.05f64.ln_1p() } else { 0.0 };
        let wild = |i: usize, k: usize| if (i, k) == (5, 1) { 1.96f64.ln() } else { 0.0 };
        let calls = Calls::default();
        let m = seeded(&step, 0.005, &[], &wild, &calls, 0);
        let cs = commits(12);
        let ans = bisect(Metric::Time, 10, &m).run(&cs).unwrap();
        assert_eq!(ans.first_bad.id, cs[8].id);
        assert!(ans.confidence >= 0.95, "{}", ans.confidence);
        let five = ans.steps.iter().find(|s| s.commit.id == cs[5].id).expect("5 was tried");
        assert!(five.p_bad < 0.05, "{}", five.p_bad);
    }

    #[test]
    fn a_count_decides_each_commit_in_one_run() {
        // Instruction counts: a 1 % step at commit 5 of 11, no noise: one run a commit.
        let step = |i: usize| 1e9f64.ln() + if i >= 5 { 0.01f64.ln_1p() } else { 0.0 };
        let calls = Calls::default();
        let m = seeded(&step, 0.0, &[], CALM, &calls, 0);
        let cs = commits(11);
        let ans = bisect(Metric::Instructions, 10, &m).run(&cs).unwrap();
        assert_eq!(ans.first_bad.id, cs[5].id);
        assert!(ans.confidence > 0.999, "{}", ans.confidence);
        assert!(calls.borrow().iter().all(|&(_, k)| k == 1), "{:?}", calls.borrow());
    }

    #[test]
    fn noise_as_large_as_the_step_gives_no_culprit_and_no_step_is_an_error() {
        // A 3 % step under 6 % noise a run: within 4 rounds a decision the answer's confidence
        // stays under the asked 0.95 (the command then prints INCONCLUSIVE and exits 1), or the
        // ends never differ; with more rounds it may be found, and then it is the right commit.
        let step = |i: usize| if i >= 6 { 0.03f64.ln_1p() } else { 0.0 };
        for max_rounds in [4, 20] {
            let calls = Calls::default();
            let m = seeded(&step, 0.06, &[], CALM, &calls, 0);
            let cs = commits(12);
            match bisect(Metric::Time, max_rounds, &m).run(&cs) {
                Ok(ans) if max_rounds == 4 => assert!(ans.confidence < 0.95, "{}", ans.confidence),
                Ok(ans) => assert!(ans.confidence < 0.95 || ans.first_bad.id == cs[6].id, "{}", ans.confidence),
                Err(e) => assert!(e.to_string().contains("does not differ measurably"), "{e}"),
            }
        }
        // No step at all: the endpoints never differ, an error naming the cell.
        for metric in [Metric::Instructions, Metric::Time] {
            let flat = |_: usize| 0.0;
            let calls = Calls::default();
            let m = seeded(&flat, 0.0, &[], CALM, &calls, 0);
            let e = bisect(metric, 5, &m).run(&commits(5)).err().expect("no step");
            assert!(e.to_string().contains("m/x does not differ measurably"), "{e}");
        }
    }

    #[test]
    fn a_sure_answer_is_right_as_often_as_it_claims() {
        // 200 searches over 12 commits, a 4 % step at a different commit each, 2 % noise a run
        // (uniform), up to 20 rounds a decision: of the answers at confidence 0.95 or more, at
        // most 5 % name a wrong commit (5 of 191 when written; with the noise's scale halved and
        // Gaussian tails, 36 of 200), and most answers are sure.
        let (mut sure, mut wrong) = (0, 0);
        for seed in 0..200u64 {
            let at = 1 + (seed as usize * 7) % 11;
            let step = move |i: usize| if i >= at { 0.04f64.ln_1p() } else { 0.0 };
            let calls = Calls::default();
            let m = seeded(&step, 0.02, &[], CALM, &calls, seed);
            let cs = commits(12);
            let Ok(ans) = bisect(Metric::Time, 20, &m).run(&cs) else { continue };
            if ans.confidence >= 0.95 {
                sure += 1;
                wrong += usize::from(ans.first_bad.id != cs[at].id);
            }
        }
        assert!(sure >= 160, "{sure} of 200 sure");
        assert!(wrong as f64 <= 0.05 * sure as f64, "{wrong} wrong of {sure} sure");
    }
}
