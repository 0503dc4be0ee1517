//! The history store:
//! ```text
//! STORE/
//!   .build/target/                 the cargo target folder all commits' builds share (dependencies)
//!   .build/worktrees/<commit>/     a commit's worktree, while it builds
//!   <fingerprint id>/              one machine (and build settings), see `Fingerprint`
//!     fingerprint.toml
//!     <commit>/build.json          how the commit's build went ([`BuildRecord`])
//!     <commit>/cullbench           its binary
//!     <commit>/<experiment>.json   how its run of one experiment went ([`RunRecord`])
//!     <commit>/<experiment>/       the run folder
//! ```
//! Records are written atomically; a run record says `running` until the run ends, so an
//! interrupted run is found and resumed.

use super::Commit;
use crate::results::manifest::Fingerprint;
use crate::results::{BuildInfo, write_atomic};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum BuildStatus {
    Built,
    BuildFailed,
}

/// How the binary is known to be the commit's build.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Proof {
    /// `cullbench version --json` names this commit, clean, for both crates.
    Embedded,
    /// The commit predates the embedded build commit: the binary is known fresh only because
    /// both crates' artefacts were removed (`cargo clean -p`) before the build and the binary is
    /// newer than the build's start.
    CleanRebuild,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BuildRecord {
    pub commit: Commit,
    pub status: BuildStatus,
    pub proof: Option<Proof>,
    pub build_info: Option<BuildInfo>,
    pub binary_sha256: String,
    pub seconds: f64,
    /// Why it failed (the end of cargo's output), or empty.
    pub message: String,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RunStatus {
    Running,
    Ok,
    /// The binary could not run the experiment (an older CLI, a key it does not know, a crash).
    RunFailed,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunRecord {
    pub commit: String,
    pub experiment: String,
    /// The experiment file's sha256 when it ran: a stored run of another version of the file is
    /// run again.
    pub experiment_sha256: String,
    pub binary_sha256: String,
    pub status: RunStatus,
    pub exit_code: Option<i32>,
    pub seconds: f64,
    pub started: String,
    pub message: String,
}

pub struct Store {
    pub root: PathBuf,
    pub fingerprint: Fingerprint,
    /// The cargo target folder the builds share (default `STORE/.build/target`).
    pub target: PathBuf,
}

pub fn sha256_file(p: &Path) -> Result<String> {
    use sha2::Digest;
    let bytes = std::fs::read(p).with_context(|| format!("{}: cannot read", p.display()))?;
    Ok(sha2::Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect())
}

/// A record of the store (someone else's, as a run folder is): read without following a link,
/// at most [`MAX_TABLE_BYTES`](crate::results::input::MAX_TABLE_BYTES); `None` when absent.
fn read_json<T: for<'de> Deserialize<'de>>(p: &Path) -> Result<Option<T>> {
    use crate::results::input::{MAX_TABLE_BYTES, read_in_folder};
    let (Some(dir), Some(name)) = (p.parent(), p.file_name().and_then(|n| n.to_str())) else {
        anyhow::bail!("{}: not a record path", p.display());
    };
    if std::fs::symlink_metadata(p).is_err_and(|e| e.kind() == std::io::ErrorKind::NotFound) {
        return Ok(None);
    }
    let bytes = read_in_folder(dir, name, "record", MAX_TABLE_BYTES)?;
    Ok(Some(serde_json::from_slice(&bytes).with_context(|| format!("{}: malformed record", p.display()))?))
}

/// Whether `s` is a full git object id (40 hex digits, or 64 in a SHA-256 repository): what a
/// store's folder names and records must hold before they reach a path or a git command.
pub fn is_commit_id(s: &str) -> bool {
    matches!(s.len(), 40 | 64) && s.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

/// Refuses a commit id read from a store, a plan or a record that is not a full hex id.
pub fn check_commit_id(s: &str, source: &Path) -> Result<()> {
    if is_commit_id(s) {
        Ok(())
    } else {
        anyhow::bail!(
            "{}: {:?} is not a commit id (40 or 64 lowercase hex digits)",
            source.display(),
            crate::results::escape::excerpt(s, 80)
        )
    }
}

fn write_json<T: Serialize>(p: &Path, v: &T) -> Result<()> {
    if let Some(d) = p.parent() {
        std::fs::create_dir_all(d).with_context(|| format!("{}: cannot create", d.display()))?;
    }
    write_atomic(p, serde_json::to_string_pretty(v)?.as_bytes())
}

impl Store {
    /// Opens (creating) the store for this machine: `fingerprint` is this machine's, with
    /// `build` describing how `history run` builds.
    /// The root is made absolute first: the store's binaries run with their commit's folder as
    /// the working folder, where a relative `--store ../history-store` would name another place.
    pub fn open(root: &Path, fingerprint: Fingerprint) -> Result<Store> {
        let root = std::path::absolute(root).with_context(|| format!("--store {}: bad path", root.display()))?;
        let s = Store { target: root.join(".build").join("target"), root, fingerprint };
        std::fs::create_dir_all(s.machine_dir())
            .with_context(|| format!("{}: cannot create the store", s.root.display()))?;
        write_atomic(&s.machine_dir().join("fingerprint.toml"), toml::to_string(&s.fingerprint)?.as_bytes())?;
        Ok(s)
    }

    pub fn machine_dir(&self) -> PathBuf {
        self.root.join(self.fingerprint.id())
    }
    /// A commit's folder; `commit` must be a checked id ([`is_commit_id`]), which every caller
    /// holds (from git, or checked where a store or plan was read).
    pub fn commit_dir(&self, commit: &str) -> PathBuf {
        debug_assert!(is_commit_id(commit), "{commit:?}");
        self.machine_dir().join(commit)
    }
    pub fn binary(&self, commit: &str) -> PathBuf {
        self.commit_dir(commit).join("cullbench")
    }
    pub fn run_dir(&self, commit: &str, experiment: &str) -> PathBuf {
        self.commit_dir(commit).join(experiment)
    }
    pub fn target_dir(&self) -> PathBuf {
        self.target.clone()
    }
    pub fn worktree(&self, commit: &str) -> PathBuf {
        self.root.join(".build").join("worktrees").join(commit)
    }

    pub fn build_record(&self, commit: &str) -> Result<Option<BuildRecord>> {
        read_json(&self.commit_dir(commit).join("build.json"))
    }
    pub fn save_build(&self, r: &BuildRecord) -> Result<()> {
        write_json(&self.commit_dir(&r.commit.id).join("build.json"), r)
    }
    pub fn run_record(&self, commit: &str, experiment: &str) -> Result<Option<RunRecord>> {
        read_json(&self.commit_dir(commit).join(format!("{experiment}.json")))
    }
    pub fn save_run(&self, r: &RunRecord) -> Result<()> {
        write_json(&self.commit_dir(&r.commit).join(format!("{}.json", r.experiment)), r)
    }
}

/// Every machine folder of a store (`<id>/fingerprint.toml`), with its fingerprint.
pub fn machines(root: &Path) -> Result<Vec<(PathBuf, Fingerprint)>> {
    let mut out = Vec::new();
    let rd = std::fs::read_dir(root).with_context(|| format!("{}: cannot read the store", root.display()))?;
    for e in rd.flatten().filter(|e| e.file_type().is_ok_and(|t| t.is_dir())) {
        let f = e.path().join("fingerprint.toml");
        if std::fs::symlink_metadata(&f).is_err() {
            continue;
        }
        let bytes = crate::results::input::read_in_folder(&e.path(), "fingerprint.toml", "fingerprint", 1 << 20)?;
        let text = String::from_utf8_lossy(&bytes);
        let fp: Fingerprint = toml::from_str(&text).with_context(|| format!("{}: malformed", f.display()))?;
        out.push((e.path(), fp));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Every commit folder of a machine folder, with its build record.
pub fn stored_builds(machine_dir: &Path) -> Result<Vec<BuildRecord>> {
    let mut out = Vec::new();
    let rd = std::fs::read_dir(machine_dir).with_context(|| format!("{}: cannot read", machine_dir.display()))?;
    // Real folders only (`file_type` does not follow links): a linked commit folder is not read.
    for e in rd.flatten().filter(|e| e.file_type().is_ok_and(|t| t.is_dir())) {
        let path = e.path().join("build.json");
        if let Some(r) = read_json::<BuildRecord>(&path)? {
            check_commit_id(&r.commit.id, &path)?;
            if e.file_name().to_str() != Some(r.commit.id.as_str()) {
                anyhow::bail!("{}: the record is of commit {}, not of its folder", path.display(), r.commit.id);
            }
            out.push(r);
        }
    }
    Ok(out)
}

/// A stored run record of `dir` (a commit folder).
pub fn stored_run(commit_dir: &Path, experiment: &str) -> Result<Option<RunRecord>> {
    read_json(&commit_dir.join(format!("{experiment}.json")))
}
