//! `cullbench history run | report | bisect | task` (see `history`).

use crate::cli::{
    EngineArgs, HistoryBisectArgs, HistoryCommand, HistoryConfirmArgs, HistoryReportArgs, HistoryRunArgs,
    HistoryTaskArgs,
};
use crate::history::execute::{self, ExperimentFile, Plan};
use crate::history::store::{BuildStatus, Store};
use crate::history::{self, build};
// Every line this file prints is one line: names, subjects and records of a store go through
// `one_line` (a line feed in a subject printed a second, forged "confirmed change" line).
use crate::results::escape::{md, one_line as terminal};
use crate::run::engine::Engine;
use crate::run::provenance;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn run(cmd: HistoryCommand) -> Result<ExitCode> {
    match cmd {
        HistoryCommand::Run(a) => history_run(&a),
        HistoryCommand::Task(a) => task(&a),
        HistoryCommand::Report(a) => report(&a),
        HistoryCommand::Bisect(a) => bisect(&a),
        HistoryCommand::Confirm(a) => confirm(&a),
    }
}

/// The repository of the current checkout.
pub fn repo() -> Result<PathBuf> {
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
    let mut store = open_store(&a.store)?;
    // One history run (or bisect) per store at a time: two would build into one worktree
    // folder and record each other's failures.
    let _lock = crate::results::lock::lock_exclusive(&store.root)?;
    if let Some(t) = &a.target_dir {
        store.target = std::path::absolute(t).with_context(|| format!("--target-dir {}", t.display()))?;
    }
    let t0 = std::time::Instant::now();
    // Engine tasks run this binary; copy it first, because a build into --target-dir can replace
    // the very file this process was started from.
    let me = task_program(&store)?;
    // Binaries given with --binary, each matched to the commit it names.
    let mut adopted: Vec<(String, PathBuf)> = Vec::new();
    for b in &a.binaries {
        // One file, named by its absolute path, is both asked what it is and copied: a bare name
        // was started through PATH but copied from the current folder (another program).
        let b = &std::path::absolute(b).with_context(|| format!("--binary {}: bad path", b.display()))?;
        if !b.is_file() {
            bail!("--binary {}: not a file", b.display());
        }
        let info = build::build_info(b).with_context(|| {
            format!("--binary {}: it does not say which commit it is (`version --json`)", b.display())
        })?;
        let Some(c) = commits.iter().find(|c| info.is_clean_build_of(&c.id)) else {
            bail!("--binary {}: it says it is {}, not a clean build of any of --commits", b.display(), info.describe());
        };
        adopted.push((c.id.clone(), b.clone()));
    }
    let measured = build_all(&store, &repo, &commits, &adopted)?;
    let plan = Plan {
        commits: measured.iter().map(|c| c.id.clone()).collect(),
        experiments: experiments.clone(),
        quick: a.quick,
        rounds: a.rounds.into(),
    };
    let unfinished = if a.metric == "instructions" {
        Vec::new()
    } else {
        execute::run_plan(&store, &plan, engine, &me, &|m| eprintln!("{}", terminal(m)))?
    };
    if a.metric != "time" {
        for (i, c) in measured.iter().enumerate() {
            eprintln!("[{}/{}] counting {} (callgrind)", i + 1, measured.len(), c.short());
            execute::count_commit(&store, &plan, &c.id)?;
        }
    }
    let mut ran_failed = 0;
    for c in &measured {
        for e in &experiments {
            for round in 0..usize::from(a.rounds) {
                if let Some(r) = store.run_record(&c.id, &e.name, round)?
                    && r.status != history::store::RunStatus::Ok
                {
                    ran_failed += 1;
                    let last = r.message.lines().last().unwrap_or("");
                    eprintln!("{} {} round {}: {:?}: {}", c.short(), e.name, round + 1, r.status, terminal(last));
                }
            }
        }
    }
    eprintln!(
        "{} commits ({} measured, the others the same code as their parent); {ran_failed} experiment runs failed; \
         store {} ({:.0} s)",
        commits.len(),
        measured.len(),
        store.machine_dir().display(),
        t0.elapsed().as_secs_f64()
    );
    if !unfinished.is_empty() {
        bail!("{} tasks did not finish on {}: {}", unfinished.len(), engine.name(), unfinished.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}

/// Builds (or finds built, or adopts) every commit whose measured code differs from its first
/// parent's, and records the others as the same code (`history::code`). Returns the commits
/// that built.
fn build_all(
    store: &Store,
    repo: &Path,
    commits: &[history::Commit],
    adopted: &[(String, PathBuf)],
) -> Result<Vec<history::Commit>> {
    let same = history::code::same_code(repo, commits)?;
    let mut measured = Vec::new();
    for (i, (c, same)) in commits.iter().zip(&same).enumerate() {
        let what = if let Some(m) = same {
            build::same_code(store, c, m)?;
            format!("same code as {}: reuses its measurement", crate::results::escape::prefix(m, 7))
        } else {
            let r = match adopted.iter().find(|(id, _)| *id == c.id) {
                Some((_, b)) => build::adopt(store, c, b)?,
                None => build::ensure_built(store, repo, c)?,
            };
            match r.status {
                BuildStatus::Built => {
                    measured.push(c.clone());
                    format!("built ({:?}, {:.0} s)", r.proof.as_ref().expect("a built record has a proof"), r.seconds)
                }
                _ => format!("does not build: {}", terminal(r.message.lines().last().unwrap_or(""))),
            }
        };
        eprintln!("[{}/{}] {} {}: {what}", i + 1, commits.len(), c.short(), terminal(&short_subject(&c.subject)));
    }
    Ok(measured)
}

/// A copy of this binary in the store, for engine tasks (`/proc/self/exe` still reads when the
/// file was replaced since this process started).
fn task_program(store: &Store) -> Result<PathBuf> {
    let dir = store.tasks_dir()?;
    crate::results::atomic::create_dir(&dir)?;
    let dest = dir.join("cullbench");
    let me = std::env::current_exe().context("cannot find this binary")?;
    let src = if Path::new("/proc/self/exe").exists() { PathBuf::from("/proc/self/exe") } else { me };
    crate::results::atomic::copy_file(&src, &dest)?;
    Ok(dest)
}

fn task(a: &HistoryTaskArgs) -> Result<ExitCode> {
    let text = std::fs::read_to_string(&a.plan).with_context(|| format!("{}: cannot read", a.plan.display()))?;
    let tp: execute::TaskPlan =
        serde_json::from_str(&text).with_context(|| format!("{}: malformed plan", a.plan.display()))?;
    let plan = &tp.plan;
    for c in plan.commits.iter().chain(tp.units.iter().map(|u| &u.commit)) {
        crate::history::store::check_commit_id(c, &a.plan)?;
    }
    for e in &plan.experiments {
        crate::results::labels::check_experiment_name(&e.name)
            .map_err(|m| anyhow::anyhow!("{}: experiment name {m}", a.plan.display()))?;
    }
    let n = tp.units.len().max(if tp.units.is_empty() { plan.commits.len() } else { 0 });
    let unit = tp.unit(a.index).with_context(|| format!("--index {}: the plan has {n} tasks", a.index))?;
    let store = open_store(&a.store)?;
    execute::run_commit(&store, plan, &unit.commit, unit.round)?;
    Ok(ExitCode::SUCCESS)
}

fn report(a: &HistoryReportArgs) -> Result<ExitCode> {
    let repo = repo().ok();
    let machines = crate::history::series::read_store(&a.store, repo.as_deref())?;
    if machines.iter().all(|m| m.commits.is_empty()) {
        bail!("{}: no stored commits (run `cullbench history run` first)", a.store.display());
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}: cannot create", a.out.display()))?;
    // The store by its folder's name: a published page names no path of the machine it ran on.
    let name = a.store.file_name().map_or_else(|| a.store.display().to_string(), |n| n.to_string_lossy().into_owned());
    let html = crate::history::dashboard::page(&machines, &name);
    crate::results::write_atomic(&a.out.join("index.html"), html.as_bytes())?;
    crate::history::series::write_csv(&machines, &a.out.join("history.csv"))?;
    // Only confirmed steps are change points; the others are counted, by what their ab said.
    let (mut unchecked, mut unconfirmed) = (0, 0);
    for m in &machines {
        for s in &m.series {
            for (metric, steps) in [("ratio", &s.ratio_changes), ("time", &s.time_changes)] {
                for st in steps {
                    let history::series::Check::Confirmed { factor, low, high, rounds } = st.check else {
                        if st.check == history::series::Check::NotChecked {
                            unchecked += 1;
                        } else {
                            unconfirmed += 1;
                        }
                        continue;
                    };
                    let p = &m.points[st.cp.index];
                    println!(
                        "{}: {}/{} {metric} {} (ab x{factor:.3}, 95 % CI {low:.3}-{high:.3}, {rounds} rounds) at {} {}",
                        terminal(&s.experiment),
                        terminal(&s.mesh),
                        terminal(&s.mode),
                        crate::history::dashboard::describe_factor(factor),
                        terminal(p.commit.get(..7).unwrap_or("")),
                        terminal(&p.subject)
                    );
                }
            }
        }
    }
    for m in &machines {
        for s in &m.series {
            for w in &s.instruction_changes {
                let p = &m.points[w.index];
                let clock = match &w.clock {
                    history::series::Check::Confirmed { factor, low, high, .. } => {
                        format!("the clock moved too: ab time x{factor:.3} ({low:.3}-{high:.3})")
                    }
                    history::series::Check::NotConfirmed { verdict, .. } => format!("ab time: {verdict}"),
                    history::series::Check::NotChecked => "clock not checked".into(),
                };
                println!(
                    "{}: {}/{} instructions {:+.2} % at {} {} ({})",
                    terminal(&s.experiment),
                    terminal(&s.mesh),
                    terminal(&s.mode),
                    100.0 * (w.factor - 1.0),
                    terminal(p.commit.get(..7).unwrap_or("")),
                    terminal(&p.subject),
                    terminal(&clock)
                );
            }
        }
    }
    if unchecked + unconfirmed > 0 {
        eprintln!(
            "not listed: {unconfirmed} steps of the fit that their ab did not confirm, {unchecked} not yet checked \
             (`cullbench history confirm EXPERIMENT... --store {}`)",
            terminal(&a.store.display().to_string())
        );
    }
    eprintln!("wrote {} and history.csv", terminal(&a.out.join("index.html").display().to_string()));
    Ok(ExitCode::SUCCESS)
}

/// The pairs of measured commits (before, after) around the fit's unchecked steps in `m`, per
/// experiment of `names`.
fn unchecked_steps(m: &history::series::Machine, names: &[String]) -> Vec<(String, String, String)> {
    use history::series::Check;
    let mut todo: Vec<(String, String, String)> = Vec::new();
    for s in m.series.iter().filter(|s| names.contains(&s.experiment)) {
        let steps = s.ratio_changes.iter().chain(&s.time_changes);
        let steps = steps.filter(|st| st.check == Check::NotChecked).map(|st| (st.before, st.cp.index));
        // A change of the work, to see whether it moved the clock.
        let work = s.instruction_changes.iter().filter(|w| w.clock == Check::NotChecked).map(|w| (w.before, w.index));
        for (before, after) in steps.chain(work) {
            let key = (s.experiment.clone(), m.points[before].commit.clone(), m.points[after].commit.clone());
            if !todo.contains(&key) {
                todo.push(key);
            }
        }
    }
    todo
}

fn confirm(a: &HistoryConfirmArgs) -> Result<ExitCode> {
    use crate::analysis::ab::{Metric, Side};
    use history::confirm::{Confirmation, ConfirmedCell, Judged};
    let exps = a.experiments.iter().map(|p| ExperimentFile::open(p)).collect::<Result<Vec<_>>>()?;
    let names: Vec<String> = exps.iter().map(|e| e.name.clone()).collect();
    let repo = repo()?;
    let store = open_store(&a.store)?;
    let _lock = crate::results::lock::lock_exclusive(&store.root)?;
    let machines = history::series::read_store(&store.root, Some(&repo))?;
    let Some(m) = machines.iter().find(|m| m.id == store.fingerprint.id()) else {
        bail!("{}: nothing stored for this machine (fingerprint {})", a.store.display(), store.fingerprint.id());
    };
    let todo = unchecked_steps(m, &names);
    eprintln!("history confirm: {} ab runs for the unchecked change points of {}", todo.len(), names.join(", "));
    let o = super::ab::Options {
        metric: Metric::Time,
        margin: a.margin,
        precision: a.precision,
        min_rounds: a.min_rounds.max(2),
        max_rounds: a.max_rounds.max(a.min_rounds.max(2)),
        budget_s: a.budget_s,
        quick: false,
    };
    for (exp_name, before, after) in todo {
        let exp = exps.iter().find(|e| e.name == exp_name).expect("only the given experiments are confirmed");
        let side = |c: &str| -> Result<Side> {
            let (binary, _) = store.trusted_binary(c)?;
            Ok(Side { rev: crate::results::escape::prefix(c, 7).to_string(), commit: Some(c.to_string()), binary })
        };
        let dir = history::confirm::dir(&store.machine_dir(), &before, &after);
        let out = store.checked(&dir.join(&exp.name))?;
        eprintln!(
            "history confirm: {exp_name}: ab {} {}",
            crate::results::escape::prefix(&before, 7),
            crate::results::escape::prefix(&after, 7)
        );
        let t0 = std::time::Instant::now();
        let measured = super::ab::measure(side(&before)?, side(&after)?, std::slice::from_ref(exp), &out, &o, &|l| {
            eprintln!("  {}", terminal(l))
        })?;
        let reference = |_: &str, mesh: &str, mode: &str| -> Option<String> {
            m.points
                .iter()
                .find(|p| p.experiment == exp_name && p.mesh == mesh && p.mode == mode)
                .map(|p| p.reference.clone())
        };
        let ratios = super::ab::ratio_changes(&measured.pairs, &reference, a.margin);
        let judged = |c: &crate::analysis::ab::Change| Judged {
            verdict: c.verdict.word().to_string(),
            factor: c.d.exp(),
            low: c.low.exp(),
            high: c.high.exp(),
            rounds: c.rounds,
        };
        let times = super::ab::changes(&measured.pairs, a.margin);
        let cells = measured
            .pairs
            .keys()
            .zip(times.iter().zip(&ratios))
            .map(|((_, mesh, mode), (t, r))| ConfirmedCell {
                mesh: mesh.clone(),
                mode: mode.clone(),
                time: t.as_ref().map(judged),
                ratio: r.as_ref().map(judged),
            })
            .collect();
        let c = Confirmation {
            experiment: exp_name.clone(),
            experiment_sha256: exp.sha256.clone(),
            base: before.clone(),
            head: after.clone(),
            rounds: measured.report.rounds,
            seconds: t0.elapsed().as_secs_f64(),
            cells,
        };
        crate::results::write_atomic(
            &store.checked(&dir.join(format!("{exp_name}.json")))?,
            serde_json::to_string_pretty(&c)?.as_bytes(),
        )?;
        crate::results::write_atomic(&out.join("ab.md"), crate::report::ab::markdown(&measured.report).as_bytes())?;
    }
    eprintln!("history confirm: done; `history report` lists the confirmed change points");
    Ok(ExitCode::SUCCESS)
}

/// A commit subject cut to 72 characters for a table or a line.
fn short_subject(s: &str) -> String {
    crate::results::escape::shorten(s, 72)
}

fn bisect(a: &HistoryBisectArgs) -> Result<ExitCode> {
    use crate::history::bisect::{Bisect, Metric, store_measure};
    let metric = match a.metric.as_str() {
        "ratio" => Metric::Ratio,
        "time" => Metric::Time,
        "instructions" => Metric::Instructions,
        other => bail!("--metric {other:?}: ratio, time or instructions"),
    };
    if !(a.confidence > 0.5 && a.confidence < 1.0) {
        bail!("--confidence {}: must be in (0.5, 1)", a.confidence);
    }
    let (mesh, mode) = a.cell.split_once('/').with_context(|| format!("--cell {:?}: MESH/MODE", a.cell))?;
    let experiment = ExperimentFile::open(&a.experiment)?;
    let repo = repo()?;
    let good = history::commits(&repo, &a.good)?.remove(0);
    let bad = history::commits(&repo, &a.bad)?.remove(0);
    let mut commits = vec![good.clone()];
    commits.extend(history::commits(&repo, &format!("{}..{}", good.id, bad.id))?);
    if commits.last().map(|c| &c.id) != Some(&bad.id) {
        bail!("--good {} is not an ancestor of --bad {} on its first-parent line", good.short(), bad.short());
    }
    // A commit whose measured code is its parent's cannot be the first bad one: the search runs
    // over the measured commits only (the good end always measured).
    let same = history::code::same_code(&repo, &commits)?;
    let all = commits.len();
    let commits: Vec<history::Commit> = commits
        .into_iter()
        .zip(same)
        .enumerate()
        .filter(|(i, (_, s))| *i == 0 || s.is_none())
        .map(|(_, (c, _))| c)
        .collect();
    if commits.len() < all {
        eprintln!(
            "{} of the {all} commits have their parent's measured code and are not measured",
            all - commits.len()
        );
    }
    let store = open_store(&a.store)?;
    let _lock = crate::results::lock::lock_exclusive(&store.root)?;
    eprintln!("bisecting {}/{} ({}) over {} commits", terminal(mesh), terminal(mode), a.metric, commits.len());
    let measure = store_measure(&store, &repo, &experiment, mesh, mode, metric);
    let b = Bisect {
        measure: &measure,
        mesh: mesh.into(),
        mode: mode.into(),
        metric,
        confidence: a.confidence,
        max_rounds: a.max_rounds.into(),
        log: &|m| eprintln!("{}", terminal(m)),
    };
    let ans = b.run(&commits)?;
    println!("| commit | subject | paired rounds | {} of good | P(bad) |\n|---|---|---|---|---|", a.metric);
    for s in &ans.steps {
        println!(
            "| `{}` | {} | {} | x{:.4} | {:.3} |",
            s.commit.short(),
            md(&short_subject(&s.commit.subject)),
            s.rounds,
            s.factor,
            s.p_bad
        );
    }
    // Below the asked confidence the search has a most likely answer, not a culprit: said so,
    // and exit 1.
    let sure = ans.confidence >= a.confidence;
    println!(
        "\n{} {}/{} changed ({}, x{:.3} from good to bad): {} {}\n(last good {}; confidence {:.3}, the \
         product of {} steps' probabilities; {} runs{}{})",
        if sure { "first commit where" } else { "INCONCLUSIVE: the most likely first commit where" },
        mesh,
        mode,
        a.metric,
        ans.factor,
        ans.first_bad.id,
        terminal(&short_subject(&ans.first_bad.subject)),
        ans.last_good.short(),
        ans.confidence,
        ans.steps.len(),
        ans.runs,
        if ans.skipped.is_empty() {
            String::new()
        } else {
            format!("; skipped {}", ans.skipped.iter().map(|c| c.short().to_string()).collect::<Vec<_>>().join(", "))
        },
        if sure { String::new() } else { format!(", under the asked {}", a.confidence) }
    );
    Ok(if sure { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
