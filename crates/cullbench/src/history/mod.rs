//! Regression tracking over commits (issue 14), what asv gives Python projects:
//! - `store`: the store's layout and records (one folder per machine fingerprint, one per commit);
//! - `build`: each commit built in its own worktree, its binary proven to be that commit's;
//! - `execute`: the experiment file of the current checkout run with each commit's binary, here
//!   or on GNU parallel / a Slurm job array (`run::engine`), resumable;
//! - `series`: the store read back as one row per commit x cell (`history.csv`), with the change
//!   points of each cell's series (`analysis::changepoint`);
//! - `bisect`: the first commit where one cell changed, re-measured where the evidence is weak.
//!
//! - `dashboard`: the static page of the series (with `report::html`, shared with REPORT.html).

pub mod bisect;
pub mod build;
pub mod code;
pub mod confirm;
pub mod dashboard;
pub mod execute;
pub mod sample;
pub mod series;
pub mod store;

use anyhow::{Context, Result, bail};
use std::path::Path;
use std::process::Command;

/// `git -C repo args...`, its trimmed stdout, or an error with git's message.
pub fn git(repo: &Path, args: &[&str]) -> Result<String> {
    let o = Command::new("git")
        .arg("-C")
        .arg(repo)
        .args(args)
        .output()
        .with_context(|| "cannot start git (is it installed?)")?;
    if !o.status.success() {
        bail!("git {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr).trim());
    }
    Ok(String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// A commit: its id, subject and committer date.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Commit {
    pub id: String,
    pub subject: String,
    pub date: String,
}

impl Commit {
    pub fn short(&self) -> &str {
        crate::results::escape::prefix(&self.id, 7)
    }
}

/// The commits of `spec`, oldest first: a range (`A..B`: B's first-parent history after A), or
/// revisions separated by commas or spaces (kept in the order given). No part of `spec` reaches
/// git as an option: a revision may not start with `-`, and every git call here ends its options
/// with `--end-of-options`; every id git answers is checked to be a full hex id.
pub fn commits(repo: &Path, spec: &str) -> Result<Vec<Commit>> {
    let shown = crate::results::escape::excerpt(spec, 80);
    if spec.split([',', ' ', '.']).any(|r| r.starts_with('-')) {
        bail!("--commits {shown:?}: a revision may not start with `-`");
    }
    let ids: Vec<String> = if spec.contains("..") {
        let out = git(repo, &["rev-list", "--reverse", "--first-parent", "--end-of-options", spec])?;
        out.lines().map(str::to_string).collect()
    } else {
        let mut v = Vec::new();
        for rev in spec.split([',', ' ']).filter(|s| !s.is_empty()) {
            v.push(git(repo, &["rev-parse", "--verify", "--end-of-options", &format!("{rev}^{{commit}}")])?);
        }
        v
    };
    if ids.is_empty() {
        bail!("--commits {shown:?}: no commits in it");
    }
    if let Some(bad) = ids.iter().find(|i| !store::is_commit_id(i)) {
        bail!("--commits {shown:?}: git answered {bad:?}, not a commit id");
    }
    ids.iter().map(|id| describe(repo, id)).collect()
}

/// The subject and date of one commit.
pub fn describe(repo: &Path, id: &str) -> Result<Commit> {
    let out = git(repo, &["log", "-1", "--format=%H%x00%s%x00%cI", "--end-of-options", id])?;
    let mut parts = out.splitn(3, '\0');
    let (Some(id), Some(subject), Some(date)) = (parts.next(), parts.next(), parts.next()) else {
        bail!("git log {id}: unexpected output {out:?}");
    };
    Ok(Commit { id: id.into(), subject: subject.into(), date: date.into() })
}
