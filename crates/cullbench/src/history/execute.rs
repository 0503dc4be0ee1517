//! Running the current checkout's experiment files with each stored commit's binary: one task
//! per commit (all experiments of that commit), here or on an engine (`run::engine`).
//!
//! A stored run is skipped when its record says ok (or failed) for the same experiment file
//! (sha256) and binary; an interrupted one (`running`) is resumed with `run --resume`, or run
//! again from scratch when the resume fails. A commit whose binary cannot run the experiment is
//! recorded as `run-failed` with the end of its message, and the sweep goes on.

use super::store::{BuildStatus, RunRecord, RunStatus, Store, sha256_file};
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
        let path =
            path.canonicalize().with_context(|| format!("{}: cannot open the experiment file", path.display()))?;
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("").to_string();
        crate::results::labels::check_experiment_name(&name)
            .map_err(|e| anyhow::anyhow!("{}: the file name: {e}", path.display()))?;
        Ok(ExperimentFile { sha256: sha256_file(&path)?, path, name })
    }
}

/// What the tasks of one `history run` do, written to the store for `history task`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plan {
    pub commits: Vec<String>,
    pub experiments: Vec<ExperimentFile>,
    pub quick: bool,
}

/// Whether `commit`'s run of `exp` is already stored (ok, or failed for this file and binary).
pub fn is_stored(store: &Store, commit: &str, exp: &ExperimentFile) -> Result<bool> {
    let Some(r) = store.run_record(commit, &exp.name)? else { return Ok(false) };
    let Some(b) = store.build_record(commit)? else { return Ok(false) };
    let same = r.experiment_sha256 == exp.sha256 && r.binary_sha256 == b.binary_sha256;
    Ok(same && r.status != RunStatus::Running && (r.status == RunStatus::RunFailed || has_summary(store, commit, exp)))
}

fn has_summary(store: &Store, commit: &str, exp: &ExperimentFile) -> bool {
    store
        .run_dir(commit, &exp.name)
        .is_ok_and(|d| std::fs::symlink_metadata(d.join("summary.csv")).is_ok_and(|m| m.file_type().is_file()))
}

/// Runs every experiment of `plan` with one commit's binary (one task). Errors are the store's
/// (I/O); an experiment the binary cannot run is a `run-failed` record.
pub fn run_commit(store: &Store, plan: &Plan, commit: &str) -> Result<()> {
    let build = store.build_record(commit)?.with_context(|| format!("commit {commit}: not built in the store"))?;
    if build.status != BuildStatus::Built {
        return Ok(());
    }
    // Only a binary this machine built runs (`Store::trusted_binary`).
    let (bin, build) = store.trusted_binary(commit)?;
    for exp in &plan.experiments {
        if is_stored(store, commit, exp)? {
            continue;
        }
        run_one(store, plan, commit, &bin, &build.binary_sha256, exp)?;
    }
    Ok(())
}

fn run_one(store: &Store, plan: &Plan, commit: &str, bin: &Path, bin_sha: &str, exp: &ExperimentFile) -> Result<()> {
    let dir = store.run_dir(commit, &exp.name)?;
    let cwd = store.commit_dir(commit)?;
    let interrupted = store.run_record(commit, &exp.name)?.is_some_and(|r| {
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
    };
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
            if dir.exists() {
                std::fs::remove_dir_all(&dir).with_context(|| format!("{}: cannot remove", dir.display()))?;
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

/// One more measurement of `exp` with `commit`'s (built) binary, for `history bisect`: a run
/// folder `<commit>/bisect/<experiment>-<round>/`, kept (so an interrupted bisect reuses it).
/// `None` when the binary cannot run it.
pub fn extra_round(store: &Store, commit: &str, exp: &ExperimentFile, round: usize) -> Result<Option<PathBuf>> {
    let cwd = store.commit_dir(commit)?;
    let dir = store.checked(&cwd.join("bisect").join(format!("{}-{round}", exp.name)))?;
    let done = dir.join(".complete");
    if done.is_file() {
        return Ok(Some(dir));
    }
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("{}: cannot remove", dir.display()))?;
    }
    crate::results::atomic::create_dir(dir.parent().unwrap_or(&dir))?;
    let (bin, _) = store.trusted_binary(commit)?;
    let o = invoke(&bin, exp, &dir, false, false, &cwd)?;
    if !(matches!(o.status.code(), Some(0 | 1)) && dir.join("summary.csv").is_file()) {
        return Ok(None);
    }
    crate::results::write_atomic(&done, exp.sha256.as_bytes())?;
    Ok(Some(dir))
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
    let todo: Vec<&String> = plan
        .commits
        .iter()
        .filter(|c| plan.experiments.iter().any(|e| !is_stored(store, c, e).unwrap_or(false)))
        .collect();
    progress(&format!("{} commits to run on {}", todo.len(), engine.name()));
    if engine == Engine::Local {
        for (i, c) in todo.iter().enumerate() {
            progress(&format!("[{}/{}] running {}", i + 1, todo.len(), &c[..7.min(c.len())]));
            run_commit(store, plan, c)?;
        }
        return Ok(Vec::new());
    }
    let sub = Plan { commits: todo.iter().map(|c| c.to_string()).collect(), ..plan.clone() };
    let work = store.tasks_dir()?;
    crate::results::atomic::create_dir(&work)?;
    let plan_path = work.join("plan.json");
    crate::results::write_atomic(&plan_path, serde_json::to_string_pretty(&sub)?.as_bytes())?;
    if sub.commits.is_empty() {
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
        count: sub.commits.len(),
        work_dir: &work,
    };
    let outcomes = engine::run_tasks(engine, &tasks)?;
    let mut unfinished = Vec::new();
    for (i, o) in outcomes.iter().enumerate() {
        if *o != Outcome::Exited(0) {
            progress(&format!("task {i} ({}): {o:?}\n{}", sub.commits[i], engine::log_tail(&work, i, 5)));
            unfinished.push(sub.commits[i].clone());
        }
    }
    Ok(unfinished)
}
