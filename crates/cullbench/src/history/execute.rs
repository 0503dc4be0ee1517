//! Running the current checkout's experiment files with each stored commit's binary: one task
//! per commit (all experiments of that commit), here or on an engine (`run::engine`).
//!
//! A stored run is skipped when its record says ok (or failed) for the same experiment file
//! (sha256) and binary; an interrupted one (`running`) is resumed with `run --resume`, or run
//! again from scratch when the resume fails. A commit whose binary cannot run the experiment is
//! recorded as `run-failed` with the end of its message, and the sweep goes on.

use super::store::{BuildStatus, RunRecord, RunStatus, Store};
use crate::run::engine::{self, Arg, Engine, Outcome, Tasks};
use crate::run::provenance::now_rfc3339;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// An experiment file as history runs it: its absolute path, name (the file stem, which names
/// its folder in the store) and content hash.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ExperimentFile {
    pub path: PathBuf,
    pub name: String,
    pub sha256: String,
}

impl ExperimentFile {
    pub fn open(path: &Path) -> Result<ExperimentFile> {
        use crate::results::input::{MAX_CONFIG_BYTES, read_input};
        use sha2::Digest;
        // A regular file of capped size, as `run` reads it (a FIFO blocked and /dev/zero never
        // ended); the hash is of the bytes read.
        let bytes = read_input(path, "experiment file", MAX_CONFIG_BYTES)?;
        let path =
            path.canonicalize().with_context(|| format!("{}: cannot open the experiment file", path.display()))?;
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("").to_string();
        crate::results::labels::check_experiment_name(&name)
            .map_err(|e| anyhow::anyhow!("{}: the file name: {e}", path.display()))?;
        let sha256 = sha2::Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        Ok(ExperimentFile { sha256, path, name })
    }
}

/// What the tasks of one `history run` do, written to the store for `history task`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plan {
    pub commits: Vec<String>,
    pub experiments: Vec<ExperimentFile>,
    pub quick: bool,
    /// How many rounds each commit runs every experiment ([`units`]).
    #[serde(default = "one")]
    pub rounds: usize,
}

fn one() -> usize {
    1
}

/// One task: a commit's round (every experiment once).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Unit {
    pub round: usize,
    pub commit: String,
}

/// The order the rounds run in: round 0 of every commit, then round 1, and so on, each round
/// visiting the commits in its own shuffled order (sorted by the sha256 of the round and the
/// commit id: deterministic, and unrelated to the commits' order), so that a drift of the
/// machine lands on commits at random instead of lining up with the history.
pub fn units(commits: &[String], rounds: usize) -> Vec<Unit> {
    use sha2::Digest;
    let mut out = Vec::with_capacity(commits.len() * rounds);
    for round in 0..rounds {
        let mut r: Vec<(Vec<u8>, &String)> = commits
            .iter()
            .map(|c| (sha2::Sha256::digest(format!("cullbench history round {round} {c}")).to_vec(), c))
            .collect();
        r.sort();
        out.extend(r.into_iter().map(|(_, c)| Unit { round, commit: c.clone() }));
    }
    out
}

/// Whether `commit`'s run of `exp` in `round` is already stored (ok, or failed for this file and
/// binary).
pub fn is_stored(store: &Store, commit: &str, exp: &ExperimentFile, round: usize) -> Result<bool> {
    let Some(r) = store.run_record(commit, &exp.name, round)? else { return Ok(false) };
    let Some(b) = store.build_record(commit)? else { return Ok(false) };
    let same = r.experiment_sha256 == exp.sha256 && r.binary_sha256 == b.binary_sha256;
    Ok(same
        && r.status != RunStatus::Running
        && (r.status == RunStatus::RunFailed || has_summary(store, commit, exp, round)))
}

fn has_summary(store: &Store, commit: &str, exp: &ExperimentFile, round: usize) -> bool {
    store
        .run_dir(commit, &exp.name, round)
        .is_ok_and(|d| std::fs::symlink_metadata(d.join("summary.csv")).is_ok_and(|m| m.file_type().is_file()))
}

/// Runs every experiment of `plan` with one commit's binary, in one round (one task). Errors
/// are the store's (I/O); an experiment the binary cannot run is a `run-failed` record. Round
/// k > 0 of an experiment runs only where round 0 ran it.
pub fn run_commit(store: &Store, plan: &Plan, commit: &str, round: usize) -> Result<()> {
    let build = store.build_record(commit)?.with_context(|| format!("commit {commit}: not built in the store"))?;
    if build.status != BuildStatus::Built {
        return Ok(());
    }
    // Only a binary this machine built runs (`Store::trusted_binary`).
    let (bin, build) = store.trusted_binary(commit)?;
    for exp in &plan.experiments {
        if is_stored(store, commit, exp, round)? {
            continue;
        }
        if round > 0 && store.run_record(commit, &exp.name, 0)?.is_some_and(|r| r.status == RunStatus::RunFailed) {
            continue;
        }
        run_one(store, plan, commit, round, &bin, &build.binary_sha256, exp)?;
    }
    Ok(())
}

fn run_one(
    store: &Store,
    plan: &Plan,
    commit: &str,
    round: usize,
    bin: &Path,
    bin_sha: &str,
    exp: &ExperimentFile,
) -> Result<()> {
    let dir = store.run_dir(commit, &exp.name, round)?;
    let cwd = store.commit_dir(commit)?;
    let interrupted = store.run_record(commit, &exp.name, round)?.is_some_and(|r| {
        r.status == RunStatus::Running && r.experiment_sha256 == exp.sha256 && r.binary_sha256 == bin_sha
    });
    let mut rec = RunRecord {
        commit: commit.into(),
        experiment: exp.name.clone(),
        experiment_sha256: exp.sha256.clone(),
        binary_sha256: bin_sha.into(),
        status: RunStatus::Running,
        exit_code: None,
        seconds: 0.0,
        started: now_rfc3339(),
        message: String::new(),
        round,
    };
    crate::results::atomic::create_dir(&store.round_dir(commit, round)?)?;
    store.save_run(&rec)?;
    let start = Instant::now();
    let mut out = None;
    if interrupted && dir.exists() {
        let o = invoke(bin, exp, &dir, plan.quick, true, &cwd)?;
        if o.status.success() {
            out = Some(o);
        }
    }
    let o = match out {
        Some(o) => o,
        None => {
            if dir.symlink_metadata().is_ok() {
                crate::results::atomic::remove_dir(&dir)?;
            }
            invoke(bin, exp, &dir, plan.quick, false, &cwd)?
        }
    };
    rec.seconds = start.elapsed().as_secs_f64();
    rec.exit_code = o.status.code();
    // Exit 1 is "ran and found a difference" (a corrupted cell): the run folder is complete.
    let ran = matches!(o.status.code(), Some(0 | 1)) && dir.join("summary.csv").is_file();
    rec.status = if ran { RunStatus::Ok } else { RunStatus::RunFailed };
    if !ran {
        rec.message = engine::last_lines(&String::from_utf8_lossy(&o.stderr), 6);
    }
    store.save_run(&rec)
}

fn invoke(
    bin: &Path,
    exp: &ExperimentFile,
    dir: &Path,
    quick: bool,
    resume: bool,
    cwd: &Path,
) -> Result<std::process::Output> {
    let mut c = Command::new(bin);
    c.current_dir(cwd).arg("run").arg(&exp.path).arg("--out").arg(dir);
    if quick {
        c.arg("--quick");
    }
    if resume {
        c.arg("--resume");
    }
    crate::run::child::output(&mut c).with_context(|| format!("{}: cannot start", bin.display()))
}

/// Runs `plan` on `engine`: here, one commit after the other, or one task per commit through
/// `self_exe history task`. Returns the commits whose task did not finish (engine trouble).
pub fn run_plan(
    store: &Store,
    plan: &Plan,
    engine: Engine,
    self_exe: &Path,
    progress: &dyn Fn(&str),
) -> Result<Vec<String>> {
    let todo: Vec<Unit> = units(&plan.commits, plan.rounds)
        .into_iter()
        .filter(|u| plan.experiments.iter().any(|e| !is_stored(store, &u.commit, e, u.round).unwrap_or(false)))
        .collect();
    progress(&format!(
        "{} commit rounds to run on {} ({} commits, {} rounds, each round in its own shuffled order)",
        todo.len(),
        engine.name(),
        plan.commits.len(),
        plan.rounds
    ));
    if engine == Engine::Local {
        for (i, u) in todo.iter().enumerate() {
            let short = crate::results::escape::prefix(&u.commit, 7);
            progress(&format!("[{}/{}] running {short} (round {})", i + 1, todo.len(), u.round + 1));
            run_commit(store, plan, &u.commit, u.round)?;
        }
        return Ok(Vec::new());
    }
    let sub = TaskPlan { plan: plan.clone(), units: todo };
    let work = store.tasks_dir()?;
    crate::results::atomic::create_dir(&work)?;
    let plan_path = work.join("plan.json");
    crate::results::write_atomic(&plan_path, serde_json::to_string_pretty(&sub)?.as_bytes())?;
    if sub.units.is_empty() {
        return Ok(Vec::new());
    }
    let tasks = Tasks {
        program: self_exe,
        args: vec![
            "history".into(),
            "task".into(),
            "--store".into(),
            store.root.as_path().into(),
            "--plan".into(),
            plan_path.as_path().into(),
            "--index".into(),
            Arg::index("", ""),
        ],
        first: 0,
        count: sub.units.len(),
        work_dir: &work,
    };
    let outcomes = engine::run_tasks(engine, &tasks)?;
    let mut unfinished = Vec::new();
    for (i, o) in outcomes.iter().enumerate() {
        if *o != Outcome::Exited(0) {
            let u = &sub.units[i];
            progress(&format!(
                "task {i} ({} round {}): {o:?}\n{}",
                u.commit,
                u.round + 1,
                engine::log_tail(&work, i, 5)
            ));
            unfinished.push(format!("{} round {}", u.commit, u.round + 1));
        }
    }
    Ok(unfinished)
}

/// A commit's counted run of one experiment (`history run --metric instructions`): each cell's
/// render counted by callgrind, one thread (`history::sample`), in
/// `<commit>/instructions/<experiment>/`, the counts in `<commit>/instructions/<experiment>.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CountRecord {
    pub commit: String,
    pub experiment: String,
    pub experiment_sha256: String,
    pub binary_sha256: String,
    /// ok, or why there are no counts (a build before counting, valgrind missing).
    pub status: String,
    pub message: String,
    /// `mesh/mode` -> instructions of its render.
    pub counts: std::collections::BTreeMap<String, u64>,
    pub seconds: f64,
}

/// The stored count record of `commit`'s run of `experiment`, if any (read as every record is).
pub fn count_record(store: &Store, commit: &str, experiment: &str) -> Result<Option<CountRecord>> {
    crate::results::labels::check_experiment_name(experiment).map_err(anyhow::Error::msg)?;
    let dir = store.checked(&store.commit_dir(commit)?.join("instructions"))?;
    if !dir.is_dir() {
        return Ok(None);
    }
    super::store::read_record(&dir.join(format!("{experiment}.json")))
}

/// Counts every experiment of `plan` with one commit's binary, unless counted already for this
/// file and binary. Counts are deterministic, so one run a commit, here, one after another.
pub fn count_commit(store: &Store, plan: &Plan, commit: &str) -> Result<()> {
    use crate::analysis::ab::{Metric, Side};
    let (binary, build) = store.trusted_binary(commit)?;
    let dir = store.checked(&store.commit_dir(commit)?.join("instructions"))?;
    crate::results::atomic::create_dir(&dir)?;
    for exp in &plan.experiments {
        if count_record(store, commit, &exp.name)?
            .is_some_and(|r| r.experiment_sha256 == exp.sha256 && r.binary_sha256 == build.binary_sha256)
        {
            continue;
        }
        let t0 = Instant::now();
        let side = Side {
            rev: crate::results::escape::prefix(commit, 7).to_string(),
            commit: Some(commit.into()),
            binary: binary.clone(),
        };
        let work = store.checked(&dir.join(format!("{}-experiment", exp.name)))?;
        crate::results::atomic::create_dir(&work)?;
        let copy = super::sample::round_experiment(&exp.path, &work, Metric::Instructions, plan.quick)?;
        let out = store.checked(&dir.join(&exp.name))?;
        let (status, message, counts) = match super::sample::run_one(&side, &copy, &out, Metric::Instructions) {
            Ok(s) => {
                let counts = s.values.iter().map(|((mesh, mode), v)| (format!("{mesh}/{mode}"), *v as u64)).collect();
                ("ok".to_string(), String::new(), counts)
            }
            Err(e) => ("no-counts".to_string(), format!("{e:#}"), Default::default()),
        };
        let rec = CountRecord {
            commit: commit.into(),
            experiment: exp.name.clone(),
            experiment_sha256: exp.sha256.clone(),
            binary_sha256: build.binary_sha256.clone(),
            status,
            message,
            counts,
            seconds: t0.elapsed().as_secs_f64(),
        };
        crate::results::write_atomic(
            &store.checked(&dir.join(format!("{}.json", exp.name)))?,
            serde_json::to_string_pretty(&rec)?.as_bytes(),
        )?;
    }
    Ok(())
}

/// The plan an engine's tasks read (`history task --index I` runs `units[I]`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TaskPlan {
    #[serde(flatten)]
    pub plan: Plan,
    /// Empty in a plan of a build before rounds: then task I is round 0 of commit I.
    #[serde(default)]
    pub units: Vec<Unit>,
}

impl TaskPlan {
    pub fn unit(&self, index: usize) -> Option<Unit> {
        if self.units.is_empty() {
            return self.plan.commits.get(index).map(|c| Unit { round: 0, commit: c.clone() });
        }
        self.units.get(index).cloned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_round_visits_every_commit_once_in_its_own_order() {
        let commits: Vec<String> = (0..8).map(|i| format!("{i:040x}")).collect();
        let u = units(&commits, 3);
        assert_eq!(u.len(), 24);
        let order = |r: usize| -> Vec<&str> { u.iter().filter(|x| x.round == r).map(|x| x.commit.as_str()).collect() };
        for r in 0..3 {
            let mut o = order(r);
            assert_eq!(u[8 * r..8 * r + 8].iter().filter(|x| x.round == r).count(), 8, "rounds run one after another");
            o.sort();
            assert_eq!(o, commits.iter().map(String::as_str).collect::<Vec<_>>());
        }
        assert_ne!(order(0), order(1));
        assert_ne!(order(0), commits.iter().map(String::as_str).collect::<Vec<_>>(), "not the history's order");
        assert_eq!(units(&commits, 3), u, "deterministic");
    }
}
