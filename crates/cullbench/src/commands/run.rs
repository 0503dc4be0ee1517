//! `cullbench run` and `cullbench reproduce`: measure (the run layer), then write the report.

use crate::config::experiment::Experiment;
use crate::report::{self, Group};
use crate::results::escape::terminal;
use crate::results::folders::{PAPER_EXPERIMENTS, load_cells};
use crate::results::{Manifest, SummaryRow, write_csv};
use crate::run::engine::{self, Arg, Engine, Outcome, Tasks};
use crate::run::{self, RunOptions, RunOutcome};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (k, n) = s.split_once('/').with_context(|| format!("--shard {s}: the form is K/N, e.g. 1/4"))?;
    let (k, n): (usize, usize) = (
        k.parse().with_context(|| format!("--shard {s}: K is not a whole number"))?,
        n.parse().with_context(|| format!("--shard {s}: N is not a whole number"))?,
    );
    if n == 0 || k == 0 || k > n {
        bail!("--shard {s}: needs 1 <= K <= N");
    }
    Ok((k, n))
}

/// Runs one experiment into `out` and writes its report, holding the folder's lock throughout.
fn run_and_report(exp: &Experiment, opts: &RunOptions) -> Result<RunOutcome> {
    let _lock = crate::results::lock::lock_exclusive(&opts.out)?;
    run_and_report_locked(exp, opts)
}

/// [`run_and_report`] for a caller that holds the folder's lock.
fn run_and_report_locked(exp: &Experiment, opts: &RunOptions) -> Result<RunOutcome> {
    let o = run::run(exp, opts)?;
    // A sample of `ab` is read for its summary.csv (and counts) only: no tables, plots or report
    // (under Valgrind a fifth of its instructions, and its times are Valgrind's, not the machine's).
    if crate::run::sample_only() {
        return Ok(o);
    }
    report::write_experiment_outputs(&opts.out, exp.name.as_str(), &exp.description, &o.rows, &o.manifest)?;
    Ok(o)
}

/// `run --metric instructions`, after the timed run: the experiment once more in a fresh process
/// of this binary under Valgrind's callgrind (one thread, every cell's render counted, as `ab
/// --metric instructions` samples it), each count written into summary.csv's `instructions`.
/// The counted run's counters must be the timed run's (they do not depend on the threads); its
/// folder is removed afterwards.
fn count_instructions(file: &Path, out: &Path, quick: bool) -> Result<()> {
    use crate::analysis::ab::{Metric, Side};
    let work = out.join("instructions");
    if work.exists() {
        crate::results::atomic::remove_dir(&work)?;
    }
    crate::results::atomic::create_dir(&work)?;
    let copy = crate::history::sample::round_experiment(file, &work, Metric::Instructions, quick)?;
    let me = std::env::current_exe().context("cannot find this binary")?;
    let side = Side { rev: "this build".into(), commit: None, binary: me };
    eprintln!("cullbench: counting each cell's instructions under callgrind (one thread)");
    let s = crate::history::sample::run_one(&side, &copy, &work.join("run"), Metric::Instructions)?;
    let mut rows = crate::results::folders::read_finished(out)?;
    for r in &mut rows {
        let key = (r.mesh.clone(), r.mode.clone());
        let Some(counted) =
            s.rows.iter().find(|c| c.experiment == r.experiment && c.mesh == r.mesh && c.mode == r.mode)
        else {
            bail!("{}: cell {}/{} is missing from the counted run", out.display(), r.mesh, r.mode);
        };
        let changed = crate::analysis::compare::changed_counters(r, counted);
        if !changed.is_empty() {
            bail!(
                "{}: cell {}/{}: the counted run's counters differ: {}",
                out.display(),
                r.mesh,
                r.mode,
                changed.join("; ")
            );
        }
        r.instructions = s.values.get(&key).map(|&ir| ir as u64);
    }
    write_csv(&out.join("summary.csv"), &rows)?;
    crate::results::atomic::remove_dir(&work)?;
    Ok(())
}

fn report_outcome(name: &str, out: &Path, o: &RunOutcome) -> ExitCode {
    eprintln!("cullbench: {name}: {} cells in {}", o.rows.len(), terminal(&out.display().to_string()));
    if o.conservative_failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        for f in &o.conservative_failures {
            eprintln!("cullbench: DIFFERENCE: conservative mode changed the image: {}", terminal(f));
        }
        ExitCode::from(1)
    }
}

/// Where a run writes: `--out`, `--resume`, `--overwrite`.
pub struct Folder {
    pub out: Option<PathBuf>,
    pub resume: bool,
    pub overwrite: bool,
}

/// `cullbench run`; with `baseline` (a folder and a time tolerance), the finished run is then
/// compared with it (exit 1 if either the run or the comparison found a difference). The
/// baseline is checked before the sweep, so a wrong path fails now, not after it.
pub fn run(
    file: &Path,
    folder: Folder,
    quick: bool,
    shard: Option<&str>,
    baseline: Option<(&Path, crate::analysis::compare::Options)>,
    count: bool,
) -> Result<ExitCode> {
    let exp = Experiment::load(file, quick)?;
    let shard = shard.map(parse_shard).transpose()?;
    if let Some((base, _)) = baseline {
        load_cells(base).with_context(|| format!("--baseline {}", base.display()))?;
    }
    let out = folder.out.unwrap_or_else(|| PathBuf::from("results/latest").join(&exp.name));
    let opts = RunOptions { out: out.clone(), resume: folder.resume, overwrite: folder.overwrite, quick, shard };
    // The lock is held until the counts are in: a second writer let in between the timed run
    // and the counted one would have its summary.csv rewritten with this run's rows.
    let lock = crate::results::lock::lock_exclusive(&out)?;
    let o = run_and_report_locked(&exp, &opts)?;
    if count {
        count_instructions(file, &out, quick)?;
    }
    drop(lock);
    let code = report_outcome(&exp.name, &out, &o);
    match baseline {
        None => Ok(code),
        Some((base, options)) => {
            let ask = super::compare::Ask { options, format: "md", require_judged: false };
            let cmp = super::compare::run(base, &out, &ask)?;
            Ok(if code != ExitCode::SUCCESS { code } else { cmp })
        }
    }
}

/// `run --shards N --engine E`: one task per shard (`run FILE --shard K/N --resume`, so a
/// repeated command after an interruption keeps every finished cell) on the engine, then the
/// shards merged into `out`, as `cullbench merge` does. Exit 1 when a shard found a corrupted
/// cell; an error when a shard failed (its log is shown) or the engine could not run.
pub fn run_sharded(file: &Path, out: Option<PathBuf>, quick: bool, shards: usize, engine: Engine) -> Result<ExitCode> {
    if shards == 0 || shards > crate::results::limits::MAX_THREADS {
        bail!("--shards {shards}: must be in [1, {}]", crate::results::limits::MAX_THREADS);
    }
    let exp = Experiment::load(file, quick)?;
    let groups = exp.groups().len();
    if shards > groups {
        bail!(
            "--shards {shards}: {} has {groups} mesh groups (meshes x conditions) to share out, so at most {groups} \
             shards; a shard with none would have nothing to merge",
            file.display()
        );
    }
    let out = out.unwrap_or_else(|| PathBuf::from("results/latest").join(&exp.name));
    let out = std::path::absolute(&out).with_context(|| format!("--out {}: bad path", out.display()))?;
    if std::fs::read_dir(&out).is_ok_and(|mut d| d.next().is_some()) {
        bail!("--out {}: holds files; shards merge into a new folder", out.display());
    }
    let name = out.file_name().map_or("run".into(), |n| n.to_string_lossy().into_owned());
    let work = out.with_file_name(format!("{name}.shards"));
    // The work folder and the shards' folders in it are written by this process and its tasks:
    // a link there (planted beside --out) would send them elsewhere.
    if work.symlink_metadata().is_ok_and(|m| m.file_type().is_symlink()) {
        bail!(
            "{}: is a symbolic link; the shards' work folder must be a real folder (remove the link)",
            work.display()
        );
    }
    // One sharded run per output: a second one (or a rerun while the first still runs) is refused.
    let _lock = crate::results::lock::lock_exclusive(&work)?;
    for k in 1..=shards {
        crate::results::atomic::check_guarded(&work.join(k.to_string()), false)?;
    }
    let file_abs = file.canonicalize().with_context(|| format!("{}: cannot open", file.display()))?;
    let mut args: Vec<Arg> =
        vec!["run".into(), file_abs.as_path().into(), "--shard".into(), Arg::index("", format!("/{shards}"))];
    let mut shard_dir = work.as_os_str().to_owned();
    shard_dir.push("/");
    args.extend(["--out".into(), Arg::index(shard_dir, ""), "--resume".into()]);
    if quick {
        args.push("--quick".into());
    }
    let me = std::env::current_exe().context("cannot find this binary")?;
    let tasks = Tasks { program: &me, args, first: 1, count: shards, work_dir: &work };
    eprintln!("cullbench: {}: {shards} shards on {}", exp.name, engine.name());
    let outcomes = engine::run_tasks(engine, &tasks)?;
    let mut failed = Vec::new();
    for (k, o) in outcomes.iter().enumerate() {
        if !matches!(o, Outcome::Exited(0 | 1)) {
            failed.push(format!("shard {}/{shards}: {o:?}\n{}", k + 1, engine::log_tail(&work, k + 1, 8)));
        }
    }
    if !failed.is_empty() {
        bail!(
            "{} of {shards} shards failed (their finished cells are kept in {}):\n{}",
            failed.len(),
            work.display(),
            failed.join("\n")
        );
    }
    let dirs: Vec<PathBuf> =
        (1..=shards).map(|k| work.join(k.to_string())).filter(|d| d.join("summary.csv").is_file()).collect();
    let code = super::merge::run(&dirs, &out)?;
    drop(_lock);
    crate::results::atomic::remove_dir(&work)?;
    let corrupted = outcomes.contains(&Outcome::Exited(1));
    Ok(if corrupted { ExitCode::from(1) } else { code })
}

fn experiments_dir() -> Result<PathBuf> {
    let here = PathBuf::from("experiments");
    if here.join(PAPER_EXPERIMENTS[0]).is_file() {
        return Ok(here);
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments");
    if src.join(PAPER_EXPERIMENTS[0]).is_file() {
        return Ok(src);
    }
    bail!("experiments/{}: not found; run reproduce from the cullbench checkout", PAPER_EXPERIMENTS[0])
}

/// The title of a reproduce folder's REPORT.md.
pub const REPRODUCE_TITLE: &str = "cullbench: the paper's Tables 1 and 2 reproduced";

/// `cullbench reproduce`: the paper's experiments, each into its sub-folder, and one report over
/// all of them.
pub fn reproduce(folder: Folder, quick: bool) -> Result<ExitCode> {
    let (resume, overwrite) = (folder.resume, folder.overwrite);
    let out = folder.out.unwrap_or_else(|| PathBuf::from("results/latest"));
    let _lock = crate::results::lock::lock_exclusive(&out)?;
    let dir = experiments_dir()?;
    let mut code = ExitCode::SUCCESS;
    let mut exps = Vec::new();
    for f in PAPER_EXPERIMENTS {
        let exp = Experiment::load(&dir.join(f), quick)?;
        let sub = out.join(&exp.name);
        let o = run_and_report(&exp, &RunOptions { out: sub.clone(), resume, overwrite, quick, shard: None })?;
        if report_outcome(&exp.name, &sub, &o) != ExitCode::SUCCESS {
            code = ExitCode::from(1);
        }
        exps.push((exp, o.rows, o.manifest));
    }
    let manifests: Vec<Manifest> = exps.iter().map(|(_, _, m)| m.clone()).collect();
    let groups: Vec<Group> = exps
        .iter()
        .map(|(e, rows, _)| Group { name: &e.name, description: &e.description, rows, prefix: format!("{}/", e.name) })
        .collect();
    report::write_outputs(&out, REPRODUCE_TITLE, &groups, &manifests)?;
    let all: Vec<SummaryRow> = exps.iter().flat_map(|(_, r, _)| r.iter().cloned()).collect();
    write_csv(&out.join("summary.csv"), &all)?;
    eprintln!("cullbench: report in {}", terminal(&out.join("REPORT.md").display().to_string()));
    Ok(code)
}
