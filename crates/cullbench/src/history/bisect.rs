//! `history bisect`: the first commit between a good and a bad one where one cell's ratio (or
//! time) changed, on a noisy machine.
//!
//! Each commit's measurements are runs of the experiment with its binary (the first is the
//! store's `history run` rounds, reused when present, and more are more rounds of it). A run
//! gives one value, the mean over its repetitions of the log ratio (each repetition's cell time
//! over its reference's, timed back to back) or of the log time, with its standard error.
//! Commits are compared by their mean value over runs with a variance that includes the
//! between-run noise tau^2 (estimated from every commit measured twice or more, floored at 1 %),
//! because one run's repetitions share the machine's state and understate it.
//!
//! A commit is classified as good or bad by the posterior probability of the two levels (the good
//! and the bad endpoint's means, equal priors, Gaussian likelihoods). While that probability is
//! below the asked confidence, the commit and both endpoints are measured again, interleaved
//! (good, commit, bad: so a slow spell of the machine hits all three), up to `max_rounds`. The
//! search then halves the range as git bisect does, skipping commits that do not build or run;
//! the answer's confidence is the product of its steps' probabilities (all of them right).

use super::Commit;
use super::build::ensure_built;
use super::execute::{self, ExperimentFile, Plan};
use super::series::read_table;
use super::store::{BuildStatus, RunStatus, Store};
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
    /// The between-run noise floor (log units): 1 % for the clock, 0.01 % for a count (a build
    /// against itself counts within 0.001-0.005 %, docs/regression-tracking.md).
    pub fn min_tau(self) -> f64 {
        if self == Metric::Instructions { 1e-4 } else { MIN_TAU }
    }
}

/// Where a commit's runs come from: its run number `round` (from 1), or `None` when the commit
/// cannot be measured (it does not build, or its run lacks the cell). The store's
/// ([`store_measure`]) in use; a scripted one in the tests of the search.
pub type Measure<'a> = dyn Fn(&Commit, usize) -> Result<Option<RunValue>> + 'a;

/// One run's value: the mean log and its standard error.
#[derive(Clone, Copy, Debug)]
pub struct RunValue {
    pub mean: f64,
    pub se: f64,
}

/// The between-run noise floor of times and ratios (log units).
const MIN_TAU: f64 = 0.01;

/// The value of `mesh/mode` in one run folder (`None` when the run lacks the cell).
pub fn run_value(dir: &Path, mesh: &str, mode: &str, metric: Metric) -> Result<Option<RunValue>> {
    let summary = read_table(dir, "summary.csv")?;
    let Some(row) = summary
        .iter()
        .find(|r| r.get("mesh").map(String::as_str) == Some(mesh) && r.get("mode").map(String::as_str) == Some(mode))
    else {
        return Ok(None);
    };
    let reference = row.get("reference").cloned().unwrap_or_default();
    let raw = read_table(dir, "raw.csv")?;
    let times = |m: &str| -> BTreeMap<String, f64> {
        raw.iter()
            .filter(|r| r.get("mesh").map(String::as_str) == Some(mesh) && r.get("mode").map(String::as_str) == Some(m))
            .filter_map(|r| Some((r.get("repetition")?.clone(), r.get("time_s")?.parse::<f64>().ok()?)))
            .filter(|(_, t)| *t > 0.0 && t.is_finite())
            .collect()
    };
    let cell = times(mode);
    let logs: Vec<f64> = match metric {
        Metric::Time => cell.values().map(|t| t.ln()).collect(),
        Metric::Instructions => bail!("{}: a run folder holds times; counts come from a counted run", dir.display()),
        Metric::Ratio => {
            if reference.is_empty() || reference == mode {
                bail!("{}: {mesh}/{mode} is its own reference; bisect its time (--metric time)", dir.display());
            }
            let r = times(&reference);
            cell.iter().filter_map(|(k, t)| r.get(k).map(|rt| (t / rt).ln())).collect()
        }
    };
    if logs.len() < 2 {
        return Ok(None);
    }
    let n = logs.len() as f64;
    let mean = logs.iter().sum::<f64>() / n;
    let var = logs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    Ok(Some(RunValue { mean, se: (var / n).sqrt() }))
}

/// The between-run variance, from every commit with two or more runs.
fn tau2(all: &BTreeMap<usize, Vec<RunValue>>, min_tau: f64) -> f64 {
    let (mut num, mut df) = (0.0, 0.0);
    for runs in all.values().filter(|r| r.len() >= 2) {
        let m = runs.iter().map(|r| r.mean).sum::<f64>() / runs.len() as f64;
        let ss: f64 = runs.iter().map(|r| (r.mean - m).powi(2)).sum();
        let within: f64 = runs.iter().map(|r| r.se * r.se).sum::<f64>() / runs.len() as f64;
        num += (ss - within * (runs.len() - 1) as f64).max(0.0);
        df += (runs.len() - 1) as f64;
    }
    if df == 0.0 { min_tau * min_tau } else { (num / df).max(min_tau * min_tau) }
}

/// A commit's mean over its runs and that mean's variance.
fn level(runs: &[RunValue], tau2: f64) -> (f64, f64) {
    let k = runs.len() as f64;
    let m = runs.iter().map(|r| r.mean).sum::<f64>() / k;
    let within = runs.iter().map(|r| r.se * r.se).sum::<f64>() / k;
    (m, (within + tau2) / k)
}

/// P(commit is at the bad level), from the three levels.
fn p_bad(good: (f64, f64), x: (f64, f64), bad: (f64, f64)) -> f64 {
    let ll = |lvl: (f64, f64)| -(x.0 - lvl.0).powi(2) / (2.0 * (x.1 + lvl.1)) - 0.5 * (x.1 + lvl.1).ln();
    let d = ll(good) - ll(bad);
    1.0 / (1.0 + d.exp())
}

pub struct Bisect<'a> {
    /// The cell, for messages.
    pub mesh: String,
    pub mode: String,
    pub metric: Metric,
    pub confidence: f64,
    pub max_rounds: usize,
    pub measure: &'a Measure<'a>,
    pub log: &'a dyn Fn(&str),
}

/// The store's measurement of `mesh/mode` in `experiment`: a commit is built (or its stored build
/// used), its runs are the store's `history run` rounds (run where missing); with
/// [`Metric::Instructions`] each is a counted run of the build (one
/// thread, under callgrind) in `<commit>/bisect-instructions/`.
pub fn store_measure<'a>(
    store: &'a Store,
    repo: &'a Path,
    experiment: &'a ExperimentFile,
    mesh: &'a str,
    mode: &'a str,
    metric: Metric,
) -> impl Fn(&Commit, usize) -> Result<Option<RunValue>> + 'a {
    move |c: &Commit, round: usize| {
        let built = ensure_built(store, repo, c)?;
        if built.status != BuildStatus::Built {
            return Ok(None);
        }
        if metric == Metric::Instructions {
            let (binary, _) = store.trusted_binary(&c.id)?;
            let dir = store.commit_dir(&c.id)?.join("bisect-instructions");
            crate::results::atomic::create_dir(&dir)?;
            let copy = super::sample::round_experiment(
                &experiment.path,
                &dir,
                crate::analysis::ab::Metric::Instructions,
                false,
            )?;
            let side = crate::analysis::ab::Side { rev: c.short().to_string(), commit: Some(c.id.clone()), binary };
            let out = dir.join(format!("round-{round}"));
            let s = super::sample::run_one(&side, &copy, &out, crate::analysis::ab::Metric::Instructions)?;
            return Ok(s
                .values
                .get(&(mesh.to_string(), mode.to_string()))
                .map(|&ir| RunValue { mean: ir.ln(), se: 0.0 }));
        }
        // Round r of the bisect is round r - 1 of `history run` (the same folders: what one
        // measures, the other reads).
        let plan = Plan { commits: vec![c.id.clone()], experiments: vec![experiment.clone()], quick: false, rounds: 1 };
        execute::run_commit(store, &plan, &c.id, round - 1)?;
        let ok = store.run_record(&c.id, &experiment.name, round - 1)?.is_some_and(|r| r.status == RunStatus::Ok);
        if !ok {
            return Ok(None);
        }
        let dir = store.run_dir(&c.id, &experiment.name, round - 1)?;
        run_value(&dir, mesh, mode, metric)
    }
}

/// One measured commit, for the report.
pub struct Step {
    pub commit: Commit,
    pub runs: usize,
    /// exp(mean log value).
    pub value: f64,
    pub p_bad: f64,
}

pub struct Answer {
    pub first_bad: Commit,
    pub last_good: Commit,
    /// `exp(bad level - good level)`.
    pub factor: f64,
    pub confidence: f64,
    pub steps: Vec<Step>,
    /// Commits skipped because they do not build or cannot run the experiment.
    pub skipped: Vec<Commit>,
}

impl Bisect<'_> {
    /// The runs of commit `c`: at least `want` (measuring more if needed); false when it cannot run.
    fn measure(&self, c: &Commit, want: usize, have: &mut Vec<RunValue>) -> Result<bool> {
        while have.len() < want {
            let round = have.len() + 1;
            if round > 1 {
                (self.log)(&format!("  measuring {} again (round {round})", c.short()));
            }
            match (self.measure)(c, round)? {
                Some(v) => have.push(v),
                None => return Ok(false),
            }
        }
        Ok(true)
    }

    pub fn run(&self, commits: &[Commit]) -> Result<Answer> {
        let n = commits.len();
        if n < 2 {
            bail!("--good and --bad must be two different commits, the good one an ancestor of the bad one");
        }
        let mut runs: BTreeMap<usize, Vec<RunValue>> = BTreeMap::new();
        let mut skipped = Vec::new();
        for i in [0, n - 1] {
            if !self.measure(&commits[i], 1, runs.entry(i).or_default())? {
                bail!(
                    "commit {} cannot be measured (it does not build, or its run lacks {}/{})",
                    commits[i].short(),
                    self.mesh,
                    self.mode
                );
            }
        }
        // The endpoints must differ: re-measure both until they do, or give up.
        loop {
            let t2 = tau2(&runs, self.metric.min_tau());
            let (g, b) = (level(&runs[&0], t2), level(&runs[&(n - 1)], t2));
            let z = (b.0 - g.0).abs() / (g.1 + b.1).sqrt();
            (self.log)(&format!(
                "good {} vs bad {}: x{:.3}, z = {z:.1}",
                commits[0].short(),
                commits[n - 1].short(),
                (b.0 - g.0).exp()
            ));
            if z >= 3.0 {
                break;
            }
            let k = runs[&0].len();
            if k > self.max_rounds {
                bail!(
                    "{}/{} does not differ measurably between {} and {} (x{:.3}, z = {z:.1} after {k} runs each)",
                    self.mesh,
                    self.mode,
                    commits[0].short(),
                    commits[n - 1].short(),
                    (b.0 - g.0).exp()
                );
            }
            for i in [0, n - 1] {
                self.measure(&commits[i], k + 1, runs.get_mut(&i).expect("measured"))?;
            }
        }
        let (mut lo, mut hi) = (0, n - 1);
        let mut confidence = 1.0;
        let mut steps = Vec::new();
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            // Skip commits that cannot be measured: the others of the range, nearest first.
            let mut order: Vec<usize> = (lo + 1..hi).collect();
            order.sort_by_key(|&i| (i.abs_diff(mid), i));
            let mut chosen = None;
            for c in order {
                if skipped.iter().any(|s: &Commit| s.id == commits[c].id) {
                    continue;
                }
                if self.measure(&commits[c], 1, runs.entry(c).or_default())? {
                    chosen = Some(c);
                    break;
                }
                runs.remove(&c);
                (self.log)(&format!("  skipping {} (does not build or run)", commits[c].short()));
                skipped.push(commits[c].clone());
            }
            let Some(c) = chosen else { break };
            let p = loop {
                let t2 = tau2(&runs, self.metric.min_tau());
                let (g, x, b) = (level(&runs[&0], t2), level(&runs[&c], t2), level(&runs[&(n - 1)], t2));
                let p = p_bad(g, x, b);
                if p.max(1.0 - p) >= self.confidence || runs[&c].len() > self.max_rounds {
                    break p;
                }
                // Weak evidence: measure good, this commit and bad again, interleaved.
                for i in [0, c, n - 1] {
                    let want = runs[&i].len() + 1;
                    self.measure(&commits[i], want, runs.get_mut(&i).expect("measured"))?;
                }
            };
            let t2 = tau2(&runs, self.metric.min_tau());
            let (m, g) = (level(&runs[&c], t2).0, level(&runs[&0], t2).0);
            let subject: String = commits[c].subject.chars().take(50).collect();
            (self.log)(&format!("{} {subject}: x{:.3} of good, P(bad) = {p:.3}", commits[c].short(), (m - g).exp()));
            steps.push(Step { commit: commits[c].clone(), runs: runs[&c].len(), value: m.exp(), p_bad: p });
            confidence *= p.max(1.0 - p);
            if p >= 0.5 { hi = c } else { lo = c }
        }
        let t2 = tau2(&runs, self.metric.min_tau());
        let factor = (level(&runs[&(n - 1)], t2).0 - level(&runs[&0], t2).0).exp();
        Ok(Answer {
            first_bad: commits[hi].clone(),
            last_good: commits[lo].clone(),
            factor,
            confidence,
            steps,
            skipped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rv(mean: f64) -> RunValue {
        RunValue { mean, se: 0.01 }
    }

    #[test]
    fn a_commit_is_called_by_the_level_it_is_near_and_unsure_in_between() {
        let (good, bad) = (level(&[rv(0.0)], 0.0001), level(&[rv(-0.6)], 0.0001));
        assert!(p_bad(good, level(&[rv(-0.58)], 0.0001), bad) > 0.999);
        assert!(p_bad(good, level(&[rv(0.03)], 0.0001), bad) < 0.001);
        let mid = p_bad(good, level(&[rv(-0.3)], 0.0001), bad);
        assert!((mid - 0.5).abs() < 1e-9, "{mid}");
        // Between-run noise as large as the step leaves a near-bad commit uncertain.
        let noisy = 0.3f64.powi(2);
        let p = p_bad(level(&[rv(0.0)], noisy), level(&[rv(-0.45)], noisy), level(&[rv(-0.6)], noisy));
        assert!(p > 0.5 && p < 0.95, "{p}");
    }

    #[test]
    fn between_run_noise_comes_from_repeated_commits_and_is_floored() {
        let mut runs = BTreeMap::new();
        runs.insert(0, vec![rv(0.0)]);
        assert_eq!(tau2(&runs, MIN_TAU), MIN_TAU * MIN_TAU, "one run a commit: only the floor");
        runs.insert(1, vec![rv(0.0), rv(0.2), rv(-0.2)]);
        let t = tau2(&runs, MIN_TAU).sqrt();
        assert!((t - 0.2).abs() < 0.01, "{t}");
    }

    fn commits(n: usize) -> Vec<Commit> {
        (0..n)
            .map(|i| Commit { id: format!("{i:040x}"), subject: format!("commit {i}"), date: String::new() })
            .collect()
    }

    /// A scripted measurement: commit `i`'s level `level(i)` plus noise of `sd` (a fixed
    /// pseudo-random sequence per commit and round); `None` for the commits in `broken`.
    fn scripted<'a>(
        level: &'a dyn Fn(usize) -> f64,
        sd: f64,
        broken: &'a [usize],
        calls: &'a std::cell::RefCell<Vec<(usize, usize)>>,
    ) -> impl Fn(&Commit, usize) -> Result<Option<RunValue>> + 'a {
        move |c: &Commit, round: usize| {
            let i = usize::from_str_radix(&c.id, 16).unwrap();
            calls.borrow_mut().push((i, round));
            if broken.contains(&i) {
                return Ok(None);
            }
            // A uniform in (-1, 1) from (i, round), scaled to the SD asked.
            let h = ((i as u64 * 2654435761 + round as u64 * 40503) % 1000) as f64 / 500.0 - 1.0;
            Ok(Some(RunValue { mean: level(i) + h * sd * 3f64.sqrt(), se: sd / 3.0 }))
        }
    }

    fn bisect<'a>(metric: Metric, measure: &'a Measure<'a>) -> Bisect<'a> {
        Bisect { mesh: "m".into(), mode: "x".into(), metric, confidence: 0.95, max_rounds: 3, measure, log: &|_| {} }
    }

    #[test]
    fn the_search_finds_a_step_past_broken_commits_and_noise() {
        // 14 commits, a 5 % slowdown from commit 9 on, 1 % noise a run, commits 4 and 7 broken.
        let step = |i: usize| if i >= 9 { 0.05f64.ln_1p() } else { 0.0 };
        let calls = std::cell::RefCell::new(Vec::new());
        let m = scripted(&step, 0.01, &[4, 7], &calls);
        let cs = commits(14);
        let ans = bisect(Metric::Time, &m).run(&cs).unwrap();
        assert_eq!(ans.first_bad.id, cs[9].id, "{:?}", ans.steps.iter().map(|s| &s.commit.subject).collect::<Vec<_>>());
        assert_eq!(ans.last_good.id, cs[8].id);
        assert!(ans.confidence >= 0.95, "{}", ans.confidence);
        assert!((ans.factor - 1.05).abs() < 0.02, "{}", ans.factor);
        // Far fewer runs than a linear scan of 14 commits twice.
        assert!(calls.borrow().len() < 20, "{:?}", calls.borrow());
        // A skipped commit is one the search needed: named in the answer only if it was tried.
        assert!(ans.skipped.iter().all(|c| c.id == cs[4].id || c.id == cs[7].id));
    }

    #[test]
    fn a_count_decides_each_commit_in_one_run() {
        // Instruction counts: a 1 % step at commit 5 of 11, no noise: one run a commit.
        let step = |i: usize| 1e9f64.ln() + if i >= 5 { 0.01f64.ln_1p() } else { 0.0 };
        let calls = std::cell::RefCell::new(Vec::new());
        let m = scripted(&step, 0.0, &[], &calls);
        let cs = commits(11);
        let ans = bisect(Metric::Instructions, &m).run(&cs).unwrap();
        assert_eq!(ans.first_bad.id, cs[5].id);
        assert!(ans.confidence > 0.999, "{}", ans.confidence);
        assert!(calls.borrow().iter().all(|&(_, round)| round == 1), "{:?}", calls.borrow());
    }

    #[test]
    fn noise_as_large_as_the_step_gives_no_culprit_and_no_step_is_an_error() {
        // A 3 % step under 6 % noise a run: the answer's confidence stays under the asked 0.95
        // (the command then prints INCONCLUSIVE and exits 1).
        let step = |i: usize| if i >= 6 { 0.03f64.ln_1p() } else { 0.0 };
        let calls = std::cell::RefCell::new(Vec::new());
        let m = scripted(&step, 0.06, &[], &calls);
        match bisect(Metric::Time, &m).run(&commits(12)) {
            Ok(ans) => assert!(ans.confidence < 0.95, "{}", ans.confidence),
            Err(e) => assert!(e.to_string().contains("does not differ measurably"), "{e}"),
        }
        // No step at all: the endpoints never differ, an error naming the cell.
        let flat = |_: usize| 0.0;
        let calls = std::cell::RefCell::new(Vec::new());
        let m = scripted(&flat, 0.0, &[], &calls);
        let e = bisect(Metric::Instructions, &m).run(&commits(5)).err().expect("no step");
        assert!(e.to_string().contains("m/x does not differ measurably"), "{e}");
    }
}
