//! Scale-out on an existing engine: a set of numbered tasks (`run --shard K/N` per shard, one
//! commit per task in `history run`) handed to this process, GNU parallel or a Slurm job array,
//! then gathered by the caller. Every engine runs the same generated script, `task.sh INDEX`
//! (under Slurm the index is `$SLURM_ARRAY_TASK_ID`), which runs the task's command, keeps its
//! output in `task-INDEX.log` and its exit status in `task-INDEX.rc`; the caller reads those, so
//! a task that never ran is told apart from one that failed.
//!
//! No user text ever reaches a shell or an engine's own parser: the engines are started in the
//! work folder with fixed arguments only (`parallel ... sh task.sh ::: 0 1 2`, `sbatch
//! --output=/dev/null task.sh`), and the script holds every argument single-quoted, with the
//! task's index spliced in as `"$i"` only where the caller placed an [`Arg::Index`] (a `{i}` in an
//! output path is just text). Tasks are supervised (`run::child`): a heartbeat while they run,
//! and killing cullbench ends them.
//!
//! Timing: tasks that share a machine share its cores, which changes the times they measure.
//! `--jobs` (default 1, at most [`MAX_JOBS`]) bounds the tasks that run at once; raise it only
//! when tasks land on different machines (Slurm nodes, `parallel --sshlogin`).

use super::child;
use anyhow::{Context, Result, bail};
use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The most tasks `--jobs` lets run at once (a 2-core machine runs 1; a cluster a few hundred).
pub const MAX_JOBS: usize = 1024;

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
        if jobs == 0 || jobs > MAX_JOBS {
            bail!("--jobs {jobs}: must be in [1, {MAX_JOBS}]");
        }
        Ok(match name {
            "local" => Engine::Local,
            "parallel" => Engine::Parallel { jobs },
            "slurm" => Engine::Slurm { jobs },
            other => {
                bail!("unknown engine {:?} (local, parallel or slurm)", crate::results::escape::excerpt(other, 40))
            }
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

/// One argument of a task's command (bytes as the OS gives them: a path need not be UTF-8).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Arg {
    /// Passed as it is.
    Text(OsString),
    /// `before`, the task's index, `after` (`--shard 3/4`: `Index("", "/4")`).
    Index(OsString, OsString),
}

impl Arg {
    /// `before`, the index, `after`.
    pub fn index(before: impl Into<OsString>, after: impl Into<OsString>) -> Arg {
        Arg::Index(before.into(), after.into())
    }
}

impl From<&str> for Arg {
    fn from(s: &str) -> Arg {
        Arg::Text(s.into())
    }
}

impl From<String> for Arg {
    fn from(s: String) -> Arg {
        Arg::Text(s.into())
    }
}

impl From<&Path> for Arg {
    fn from(p: &Path) -> Arg {
        Arg::Text(p.as_os_str().to_owned())
    }
}

/// `count` tasks: `program args...`, with task indices `first`, `first + 1`, ...
pub struct Tasks<'a> {
    pub program: &'a Path,
    pub args: Vec<Arg>,
    pub first: usize,
    pub count: usize,
    /// Holds the script, the logs and the exit statuses (an absolute path).
    pub work_dir: &'a Path,
}

/// How each task ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Outcome {
    Exited(i32),
    /// No exit status was written: the engine never ran it, or it was killed.
    NeverFinished,
}

/// A shell word in single quotes, as bytes: inside them sh expands nothing, and a quote is
/// `'\''`. Any byte but NUL (which no path or argument holds) passes through as it is.
fn quote(s: &OsStr) -> Vec<u8> {
    use std::os::unix::ffi::OsStrExt;
    let mut out = vec![b'\''];
    for &b in s.as_bytes() {
        if b == b'\'' {
            out.extend_from_slice(b"'\\''");
        } else {
            out.push(b);
        }
    }
    out.push(b'\'');
    out
}

fn word(a: &Arg) -> Vec<u8> {
    match a {
        Arg::Text(t) => quote(t),
        Arg::Index(before, after) => [quote(before), b"\"$i\"".to_vec(), quote(after)].concat(),
    }
}

fn script(t: &Tasks, cwd: &Path) -> Vec<u8> {
    let cmd: Vec<Vec<u8>> = std::iter::once(quote(t.program.as_os_str())).chain(t.args.iter().map(word)).collect();
    let (dir, cwd) = (quote(t.work_dir.as_os_str()), quote(cwd.as_os_str()));
    let mut s = format!(
        "#!/bin/sh\n# Written by cullbench (run/engine.rs): one task of {}.\ni=\"${{1:-$SLURM_ARRAY_TASK_ID}}\"\n\
         case \"$i\" in ''|*[!0-9]*) echo 'task.sh: no task index' >&2; exit 2;; esac\n",
        t.count
    )
    .into_bytes();
    let line = |s: &mut Vec<u8>, parts: &[&[u8]]| {
        parts.iter().for_each(|p| s.extend_from_slice(p));
        s.push(b'\n');
    };
    // The work folder may hold links planted in it (it sits beside --out): a file this script
    // writes is removed first (a link is removed, never followed), then created anew under
    // noclobber (`set -C`: `>` creates with O_EXCL, which fails on a link put back meanwhile).
    line(&mut s, &[b"rm -f -- ", &dir, b"/task-\"$i\".rc ", &dir, b"/task-\"$i\".log || exit 2"]);
    line(&mut s, &[b"set -C"]);
    line(&mut s, &[b"exec > ", &dir, b"/task-\"$i\".log 2>&1"]);
    line(&mut s, &[b"cd ", &cwd, b" || exit 2"]);
    line(&mut s, &[&cmd.join(&b' ')]);
    line(&mut s, &[b"rc=$?"]);
    line(&mut s, &[b"echo $rc > ", &dir, b"/task-\"$i\".rc"]);
    line(&mut s, &[b"exit $rc"]);
    s
}

/// A fixed program with fixed arguments, started in `dir`, supervised.
fn tool(name: &str, args: &[String], dir: &Path, heartbeat: &Path) -> Result<std::process::ExitStatus> {
    let mut c = Command::new(name);
    c.args(args).current_dir(dir).env(child::HEARTBEAT_ENV, heartbeat);
    child::status(&mut c).with_context(|| {
        format!(
            "cannot start `{name}` (is it installed? Debian: {})",
            match name {
                "parallel" => "parallel",
                "sh" => "dash",
                _ => "slurm-wlm",
            }
        )
    })
}

/// Runs every task on `engine` and returns each one's outcome, in index order. A task's failure
/// is its outcome, not an error; an error is an engine that cannot run at all.
pub fn run_tasks(engine: Engine, t: &Tasks) -> Result<Vec<Outcome>> {
    if !t.work_dir.is_absolute() {
        bail!("internal error: the engine's work folder {} is not absolute", t.work_dir.display());
    }
    crate::results::atomic::create_dir(t.work_dir)?;
    let cwd = std::env::current_dir().context("cannot read the current folder")?;
    let script_path = t.work_dir.join("task.sh");
    crate::results::write_atomic(&script_path, &script(t, &cwd))?;
    let indices: Vec<String> = (t.first..t.first + t.count).map(|i| i.to_string()).collect();
    for i in &indices {
        let _ = std::fs::remove_file(t.work_dir.join(format!("task-{i}.rc")));
    }
    let hb_path = t.work_dir.join("heartbeat");
    let _beat = child::Heartbeat::start(&hb_path).with_context(|| format!("{}: cannot write", hb_path.display()))?;
    let dir = t.work_dir;
    match engine {
        Engine::Local => {
            for i in &indices {
                tool("sh", &["task.sh".into(), i.clone()], dir, &hb_path)?;
            }
        }
        Engine::Parallel { jobs } => {
            let mut args = vec![
                "--will-cite".into(),
                "--jobs".into(),
                jobs.to_string(),
                "sh".into(),
                "task.sh".into(),
                ":::".into(),
            ];
            args.extend(indices.iter().cloned());
            // parallel's exit status counts failed tasks; each task's own status is in its .rc.
            tool("parallel", &args, dir, &hb_path)?;
        }
        Engine::Slurm { jobs } => {
            let last = t.first + t.count - 1;
            // No path in an option: Slurm expands `%` patterns over the whole path of an output
            // file, the user's folder names included (a `%a` in `--out` made it write elsewhere).
            // The script keeps its own output in task-INDEX.log; the job's goes nowhere.
            let args = vec![
                "--wait".into(),
                "--job-name=cullbench".into(),
                format!("--array={}-{last}%{jobs}", t.first),
                "--output=/dev/null".into(),
                "--error=/dev/null".into(),
                "task.sh".into(),
            ];
            let status = tool("sbatch", &args, dir, &hb_path)?;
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
        // The index reaches the command only where an Arg::Index puts it; `{i}`, `$(...)`, `;`
        // and quotes in text stay text.
        let t = Tasks {
            program: Path::new("sh"),
            args: vec![
                "-c".into(),
                "echo \"it's $1 $2\"; exit $1".into(),
                "x".into(),
                Arg::index("", ""),
                "{i} $(id) ; '\"".into(),
            ],
            first: 1,
            count: 3,
            work_dir: &dir,
        };
        let out = run_tasks(Engine::Local, &t).unwrap();
        assert_eq!(out, vec![Outcome::Exited(1), Outcome::Exited(2), Outcome::Exited(3)]);
        assert_eq!(log_tail(&dir, 2, 5), "it's 2 {i} $(id) ; '\"");
        assert!(Engine::parse("slurm", 0).is_err() && Engine::parse("k8s", 1).is_err());
        assert!(Engine::parse("parallel", MAX_JOBS + 1).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
