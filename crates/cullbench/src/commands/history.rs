//! `cullbench history run | report | bisect | task` (see `history`).

use crate::cli::{EngineArgs, HistoryCommand, HistoryRunArgs, HistoryTaskArgs};
use crate::history::execute::{self, ExperimentFile, Plan};
use crate::history::store::{BuildStatus, Store};
use crate::history::{self, build};
use crate::run::engine::Engine;
use crate::run::provenance;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn run(cmd: HistoryCommand) -> Result<ExitCode> {
    match cmd {
        HistoryCommand::Run(a) => history_run(&a),
        HistoryCommand::Task(a) => task(&a),
        HistoryCommand::Report(_) | HistoryCommand::Bisect(_) => bail!("not built yet"),
    }
}

/// The repository of the current checkout.
fn repo() -> Result<PathBuf> {
    let top = history::git(Path::new("."), &["rev-parse", "--show-toplevel"])
        .context("history needs to run inside the git checkout whose commits it builds")?;
    Ok(PathBuf::from(top))
}

/// This machine's store: its fingerprint, with `build` saying how history builds.
pub fn open_store(root: &Path) -> Result<Store> {
    let mut fp = provenance::machine().fingerprint;
    fp.build = format!(
        "history builds: release profile, default cargo features, RUSTFLAGS={:?}",
        std::env::var("RUSTFLAGS").unwrap_or_default()
    );
    Store::open(root, fp)
}

fn engine(a: &EngineArgs) -> Result<Engine> {
    Engine::parse(&a.engine, a.jobs)
}

fn history_run(a: &HistoryRunArgs) -> Result<ExitCode> {
    let engine = engine(&a.engine)?;
    let experiments = a.experiments.iter().map(|p| ExperimentFile::open(p)).collect::<Result<Vec<_>>>()?;
    let repo = repo()?;
    let commits = history::commits(&repo, &a.commits)?;
    let store = open_store(&a.store)?;
    let t0 = std::time::Instant::now();
    let (mut built, mut failed) = (0, 0);
    for (i, c) in commits.iter().enumerate() {
        let r = build::ensure_built(&store, &repo, c)?;
        let what = match r.status {
            BuildStatus::Built => {
                built += 1;
                format!("built ({:?}, {:.0} s)", r.proof.as_ref().expect("a built record has a proof"), r.seconds)
            }
            BuildStatus::BuildFailed => {
                failed += 1;
                format!("does not build: {}", r.message.lines().last().unwrap_or(""))
            }
        };
        eprintln!("[{}/{}] {} {}: {what}", i + 1, commits.len(), c.short(), c.subject.chars().take(60).collect::<String>());
    }
    let plan = Plan {
        commits: commits.iter().map(|c| c.id.clone()).collect(),
        experiments: experiments.clone(),
        quick: a.quick,
    };
    let me = std::env::current_exe().context("cannot find this binary")?;
    let unfinished = execute::run_plan(&store, &plan, engine, &me, &|m| eprintln!("{m}"))?;
    let mut ran_failed = 0;
    for c in &commits {
        for e in &experiments {
            if let Some(r) = store.run_record(&c.id, &e.name)? {
                if r.status != history::store::RunStatus::Ok {
                    ran_failed += 1;
                    eprintln!("{} {}: {:?}: {}", c.short(), e.name, r.status, r.message.lines().last().unwrap_or(""));
                }
            }
        }
    }
    eprintln!(
        "{} commits: {built} built, {failed} do not build; {ran_failed} experiment runs failed; store {} ({:.0} s)",
        commits.len(),
        store.machine_dir().display(),
        t0.elapsed().as_secs_f64()
    );
    if !unfinished.is_empty() {
        bail!("{} tasks did not finish on {}: {}", unfinished.len(), engine.name(), unfinished.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}

fn task(a: &HistoryTaskArgs) -> Result<ExitCode> {
    let text = std::fs::read_to_string(&a.plan).with_context(|| format!("{}: cannot read", a.plan.display()))?;
    let plan: Plan = serde_json::from_str(&text).with_context(|| format!("{}: malformed plan", a.plan.display()))?;
    let commit = plan.commits.get(a.index).with_context(|| format!("--index {}: the plan has {}", a.index, plan.commits.len()))?;
    let store = open_store(&a.store)?;
    execute::run_commit(&store, &plan, commit)?;
    Ok(ExitCode::SUCCESS)
}
