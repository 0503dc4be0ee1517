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
//!
//! A store may come from someone else (it is data, as a run folder is), so:
//! - every path of it that history reads, writes, runs or removes is checked first: no component
//!   below the store's root may be a symbolic link ([`Store::path`]);
//! - a binary runs only if this machine built it: its record carries a seal, an HMAC-SHA-256 of
//!   the commit and the binary's sha256 under a key that never leaves this machine (in
//!   `$XDG_STATE_HOME/cullbench/`, else `~/.local/state/cullbench/`). A record without a valid
//!   seal (a store copied from elsewhere, a record edited by hand) is rebuilt, never run;
//! - one `history run` or `bisect` at a time holds the store's lock (`results::lock`).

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
    /// Not built: its measured code is its first parent's (`history::code`), whose measurement
    /// it reuses (`BuildRecord::same_code_as`).
    SameCode,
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
    /// This machine's seal on the record ([`seal`]); empty in records of other machines and of
    /// stores made before seals, which are built again before anything runs their binary.
    #[serde(default)]
    pub seal: String,
    /// For [`BuildStatus::SameCode`]: the measured commit whose build and runs stand for this one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub same_code_as: Option<String>,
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
    /// Which round of `history run` (0: the first, in `<commit>/<experiment>/`; round k > 0 in
    /// `<commit>/rounds/<k>/<experiment>/`).
    #[serde(default)]
    pub round: usize,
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
pub fn read_record<T: for<'de> Deserialize<'de>>(p: &Path) -> Result<Option<T>> {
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

pub use crate::results::build::is_commit_id;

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
        crate::results::atomic::create_dir(d)?;
    }
    write_atomic(p, serde_json::to_string_pretty(v)?.as_bytes())
}

/// This machine's key for sealing build records: 32 random bytes in a file of the user's state
/// folder, made on first use. `None` where there is no such folder (then nothing is trusted:
/// every commit is built again).
fn machine_key() -> Option<Vec<u8>> {
    use std::io::Read;
    let base = std::env::var_os("XDG_STATE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local").join("state")))?;
    let dir = base.join("cullbench");
    let path = dir.join("store-key");
    if let Ok(k) = std::fs::read(&path)
        && k.len() == 32
    {
        return Some(k);
    }
    std::fs::create_dir_all(&dir).ok()?;
    let mut k = vec![0u8; 32];
    std::fs::File::open("/dev/urandom").ok()?.read_exact(&mut k).ok()?;
    let tmp = dir.join(format!(".store-key.tmp{}", std::process::id()));
    {
        use std::os::unix::fs::OpenOptionsExt;
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).mode(0o600).open(&tmp).ok()?;
        std::io::Write::write_all(&mut f, &k).ok()?;
    }
    // Another process may have made the key meanwhile: the first rename wins, both then read it.
    if std::fs::hard_link(&tmp, &path).is_err() {
        let _ = std::fs::remove_file(&tmp);
        return std::fs::read(&path).ok().filter(|k| k.len() == 32);
    }
    let _ = std::fs::remove_file(&tmp);
    Some(k)
}

/// HMAC-SHA-256 of `msg` under `key` (RFC 2104).
fn hmac_sha256(key: &[u8], msg: &[u8]) -> [u8; 32] {
    use sha2::Digest;
    let mut k = [0u8; 64];
    k[..key.len().min(64)].copy_from_slice(&key[..key.len().min(64)]);
    let pad = |b: u8| k.iter().map(|x| x ^ b).collect::<Vec<u8>>();
    let inner = sha2::Sha256::new().chain_update(pad(0x36)).chain_update(msg).finalize();
    sha2::Sha256::new().chain_update(pad(0x5c)).chain_update(inner).finalize().into()
}

/// What a seal vouches for: the commit, the status, the proof and the binary's hash.
fn sealed_text(r: &BuildRecord) -> String {
    format!("cullbench build record v1\n{}\n{:?}\n{:?}\n{}", r.commit.id, r.status, r.proof, r.binary_sha256)
}

/// The seal of `r` under this machine's key (empty without a key).
pub fn seal(r: &BuildRecord) -> String {
    machine_key().map_or_else(String::new, |k| {
        hmac_sha256(&k, sealed_text(r).as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
    })
}

/// Whether this machine sealed `r` (a constant-time comparison is not needed: the seal is not
/// a password, and a guess costs a build).
pub fn is_sealed(r: &BuildRecord) -> bool {
    !r.seal.is_empty() && r.seal == seal(r)
}

impl Store {
    /// Opens (creating) the store for this machine: `fingerprint` is this machine's, with
    /// `build` describing how `history run` builds.
    /// The root is made absolute first: the store's binaries run with their commit's folder as
    /// the working folder, where a relative `--store ../history-store` would name another place.
    pub fn open(root: &Path, fingerprint: Fingerprint) -> Result<Store> {
        let root = std::path::absolute(root).with_context(|| format!("--store {}: bad path", root.display()))?;
        let s = Store { target: root.join(".build").join("target"), root, fingerprint };
        s.path(&s.machine_rel())?;
        s.path(&Path::new(".build").join("target"))?;
        std::fs::create_dir_all(s.machine_dir())
            .with_context(|| format!("{}: cannot create the store", s.root.display()))?;
        write_atomic(&s.machine_dir().join("fingerprint.toml"), toml::to_string(&s.fingerprint)?.as_bytes())?;
        Ok(s)
    }

    pub fn machine_dir(&self) -> PathBuf {
        self.root.join(self.fingerprint.id())
    }

    /// `rel` below the store's root, refused when any component of it is a symbolic link (a
    /// linked commit or run folder would make history write, run or remove elsewhere).
    pub fn path(&self, rel: &Path) -> Result<PathBuf> {
        crate::results::input::check_no_links(&self.root, rel)
            .with_context(|| format!("the store {}", self.root.display()))?;
        Ok(self.root.join(rel))
    }

    fn machine_rel(&self) -> PathBuf {
        PathBuf::from(self.fingerprint.id())
    }

    /// A commit's folder; `commit` must be a checked id ([`is_commit_id`]).
    pub fn commit_dir(&self, commit: &str) -> Result<PathBuf> {
        check_commit_id(commit, &self.root)?;
        self.path(&self.machine_rel().join(commit))
    }
    pub fn binary(&self, commit: &str) -> Result<PathBuf> {
        Ok(self.commit_dir(commit)?.join("cullbench")).and_then(|p| self.checked(&p))
    }
    /// The folder of a commit's round: the commit's folder for round 0, `rounds/<k>/` in it after.
    pub fn round_dir(&self, commit: &str, round: usize) -> Result<PathBuf> {
        let c = self.commit_dir(commit)?;
        if round == 0 { Ok(c) } else { self.checked(&c.join("rounds").join(round.to_string())) }
    }
    pub fn run_dir(&self, commit: &str, experiment: &str, round: usize) -> Result<PathBuf> {
        crate::results::labels::check_experiment_name(experiment).map_err(anyhow::Error::msg)?;
        self.checked(&self.round_dir(commit, round)?.join(experiment))
    }
    /// `p` (a path below the root) checked as [`Store::path`] does.
    pub fn checked(&self, p: &Path) -> Result<PathBuf> {
        let rel = p.strip_prefix(&self.root).with_context(|| format!("{}: not inside the store", p.display()))?;
        self.path(rel)
    }
    pub fn target_dir(&self) -> Result<PathBuf> {
        if self.target.starts_with(&self.root) { self.checked(&self.target) } else { Ok(self.target.clone()) }
    }
    /// A commit's worktree while this process builds it (the pid keeps two builds apart).
    pub fn worktree(&self, commit: &str) -> Result<PathBuf> {
        check_commit_id(commit, &self.root)?;
        self.path(&Path::new(".build").join("worktrees").join(format!("{commit}-{}", std::process::id())))
    }
    /// The folder of engine tasks (plan, script, logs).
    pub fn tasks_dir(&self) -> Result<PathBuf> {
        self.path(&Path::new(".build").join("tasks"))
    }

    pub fn build_record(&self, commit: &str) -> Result<Option<BuildRecord>> {
        read_record(&self.commit_dir(commit)?.join("build.json"))
    }
    /// Seals (this machine's key) and saves a build record.
    pub fn save_build(&self, r: &BuildRecord) -> Result<()> {
        let mut r = r.clone();
        r.seal = seal(&r);
        write_json(&self.commit_dir(&r.commit.id)?.join("build.json"), &r)
    }
    pub fn run_record(&self, commit: &str, experiment: &str, round: usize) -> Result<Option<RunRecord>> {
        crate::results::labels::check_experiment_name(experiment).map_err(anyhow::Error::msg)?;
        read_record(&self.round_dir(commit, round)?.join(format!("{experiment}.json")))
    }
    pub fn save_run(&self, r: &RunRecord) -> Result<()> {
        crate::results::labels::check_experiment_name(&r.experiment).map_err(anyhow::Error::msg)?;
        write_json(&self.round_dir(&r.commit, r.round)?.join(format!("{}.json", r.experiment)), r)
    }

    /// The binary of a commit this machine built, ready to run: its record sealed here, built,
    /// and the file's hash the record's. Anything else is an error (a foreign store's binary is
    /// never run).
    pub fn trusted_binary(&self, commit: &str) -> Result<(PathBuf, BuildRecord)> {
        let r = self.build_record(commit)?.with_context(|| format!("commit {commit}: not built in the store"))?;
        if !is_sealed(&r) {
            anyhow::bail!(
                "commit {commit}: its build record was not made on this machine (no valid seal): it is built again \
                 before its binary runs"
            );
        }
        if r.status != BuildStatus::Built {
            anyhow::bail!("commit {commit}: did not build");
        }
        let bin = self.binary(commit)?;
        if sha256_file(&bin)? != r.binary_sha256 {
            anyhow::bail!("{}: the binary changed since it was built; remove the commit's folder", bin.display());
        }
        Ok((bin, r))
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
        if let Some(r) = read_record::<BuildRecord>(&path)? {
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
    read_record(&commit_dir.join(format!("{experiment}.json")))
}
