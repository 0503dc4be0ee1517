//! Scale-out on an existing engine: a set of numbered tasks (`run --shard K/N` per shard, one
//! commit per task in `history run`) handed to this process, GNU parallel or a Slurm job array,
//! then gathered by the caller. Every engine runs the same generated script, `task.sh INDEX`
//! (under Slurm the index is `$SLURM_ARRAY_TASK_ID`), which runs the task's command, keeps its
//! output in `task-INDEX.log` and its exit status in `task-INDEX.rc`; the caller reads those, so
//! a task that never ran is told apart from one that failed.
//!
//! Timing: tasks that share a machine share its cores, which changes the times they measure.
//! `--jobs` (default 1) bounds the tasks that run at once; raise it only when tasks land on
//! different machines (Slurm nodes, `parallel --sshlogin`).

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Where tasks run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// One after the other, in this process's machine.
    Local,
    /// `parallel --jobs J` (GNU parallel).
    Parallel { jobs: usize },
    /// `sbatch --wait --array=...%J` (one array task per task).
    Slurm { jobs: usize },
}

impl Engine {
    pub fn parse(name: &str, jobs: usize) -> Result<Engine> {
        if jobs == 0 {
            bail!("--jobs must be at least 1");
        }
        Ok(match name {
            "local" => Engine::Local,
            "parallel" => Engine::Parallel { jobs },
            "slurm" => Engine::Slurm { jobs },
            other => bail!("unknown engine {other:?} (local, parallel or slurm)"),
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Engine::Local => "local",
            Engine::Parallel { .. } => "parallel",
            Engine::Slurm { .. } => "slurm",
        }
    }
}

/// `count` tasks: `program args...`, where `{i}` in an argument is replaced by the task's index
/// (`first`, `first + 1`, ...).
pub struct Tasks<'a> {
    pub program: &'a Path,
    pub args: Vec<String>,
    pub first: usize,
    pub count: usize,
    /// Holds the script, the logs and the exit statuses.
    pub work_dir: &'a Path,
}

/// How each task ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    Exited(i32),
    /// No exit status was written: the engine never ran it, or it was killed.
    NeverFinished,
}

/// A shell word in single quotes.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn script(t: &Tasks) -> String {
    let word = |a: &str| a.split("{i}").map(quote).collect::<Vec<_>>().join("\"$i\"");
    let cmd: Vec<String> =
        std::iter::once(quote(&t.program.to_string_lossy())).chain(t.args.iter().map(|a| word(a))).collect();
    let dir = quote(&t.work_dir.to_string_lossy());
    format!(
        "#!/bin/sh\n# Written by cullbench (run/engine.rs): one task of {count}.\ni=\"${{1:-$SLURM_ARRAY_TASK_ID}}\"\n\
         [ -n \"$i\" ] || {{ echo 'task.sh: no task index' >&2; exit 2; }}\n\
         rm -f {dir}/task-\"$i\".rc\n{cmd} > {dir}/task-\"$i\".log 2>&1\nrc=$?\n\
         echo $rc > {dir}/task-\"$i\".rc\nexit $rc\n",
        count = t.count,
        cmd = cmd.join(" "),
    )
}

fn tool(name: &str, args: &[String]) -> Result<std::process::ExitStatus> {
    Command::new(name).args(args).status().with_context(|| {
        format!(
            "cannot start `{name}` (is it installed? Debian: {})",
            if name == "parallel" { "parallel" } else { "slurm-wlm" }
        )
    })
}

/// Runs every task on `engine` and returns each one's outcome, in index order. A task's failure
/// is its outcome, not an error; an error is an engine that cannot run at all.
pub fn run_tasks(engine: Engine, t: &Tasks) -> Result<Vec<Outcome>> {
    std::fs::create_dir_all(t.work_dir).with_context(|| format!("{}: cannot create", t.work_dir.display()))?;
    let script_path = t.work_dir.join("task.sh");
    std::fs::write(&script_path, script(t)).with_context(|| format!("{}: cannot write", script_path.display()))?;
    let sp = script_path.to_string_lossy().to_string();
    let indices: Vec<String> = (t.first..t.first + t.count).map(|i| i.to_string()).collect();
    for i in &indices {
        let _ = std::fs::remove_file(t.work_dir.join(format!("task-{i}.rc")));
    }
    match engine {
        Engine::Local => {
            for i in &indices {
                Command::new("sh").arg(&sp).arg(i).status().context("cannot start sh")?;
            }
        }
        Engine::Parallel { jobs } => {
            let mut args =
                vec!["--will-cite".into(), "--jobs".into(), jobs.to_string(), "sh".into(), sp.clone(), ":::".into()];
            args.extend(indices.iter().cloned());
            // parallel's exit status counts failed tasks; each task's own status is in its .rc.
            tool("parallel", &args)?;
        }
        Engine::Slurm { jobs } => {
            let last = t.first + t.count - 1;
            let log = t.work_dir.join("slurm-%a.out").to_string_lossy().to_string();
            let args = vec![
                "--wait".into(),
                "--job-name=cullbench".into(),
                format!("--array={}-{last}%{jobs}", t.first),
                format!("--output={log}"),
                format!("--chdir={}", t.work_dir.display()),
                sp.clone(),
            ];
            let status = tool("sbatch", &args)?;
            if !status.success() && indices.iter().all(|i| !t.work_dir.join(format!("task-{i}.rc")).exists()) {
                bail!("sbatch failed ({status}) and no task ran; see `sinfo` and {}", t.work_dir.display());
            }
        }
    }
    Ok(indices.iter().map(|i| outcome(&t.work_dir.join(format!("task-{i}.rc")))).collect())
}

fn outcome(rc: &Path) -> Outcome {
    match std::fs::read_to_string(rc).ok().and_then(|s| s.trim().parse().ok()) {
        Some(c) => Outcome::Exited(c),
        None => Outcome::NeverFinished,
    }
}

/// The last `n` lines of `text` (a command's output, for an error message or a record).
pub fn last_lines(text: &str, n: usize) -> String {
    let v: Vec<&str> = text.lines().collect();
    v[v.len().saturating_sub(n)..].join("\n")
}

/// The last `lines` lines of a task's log, for an error message.
pub fn log_tail(work_dir: &Path, index: usize, lines: usize) -> String {
    let p: PathBuf = work_dir.join(format!("task-{index}.log"));
    last_lines(&std::fs::read_to_string(p).unwrap_or_default(), lines)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_tasks_get_their_index_and_keep_their_status() {
        let dir = std::env::temp_dir().join(format!("cullbench-engine-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let t = Tasks {
            program: Path::new("sh"),
            args: vec!["-c".into(), "echo \"it's {i}\"; exit {i}".into()],
            first: 1,
            count: 3,
            work_dir: &dir,
        };
        let out = run_tasks(Engine::Local, &t).unwrap();
        assert_eq!(out, vec![Outcome::Exited(1), Outcome::Exited(2), Outcome::Exited(3)]);
        assert_eq!(log_tail(&dir, 2, 5), "it's 2");
        assert!(Engine::parse("slurm", 0).is_err() && Engine::parse("k8s", 1).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
