//! One commit's binary: built in its own worktree into the store's shared target folder, and
//! proven to be that commit's build before anything runs it.
//!
//! A target folder shared between worktrees judges the local crates' freshness by file times
//! and can hand back another commit's build (two worktrees made at once, built one after the
//! other, gave byte-identical binaries). So each build first removes both local crates'
//! artefacts (`cargo clean -p tracer -p cullbench`), which leaves the dependencies' builds to
//! share, and afterwards checks the binary: newer than the build's start, and, for commits that
//! embed their build commit (`cullbench version --json`), naming this commit, clean, for both
//! crates. A binary that names another commit is a failed build, never run.

use super::store::{BuildRecord, BuildStatus, Proof, Store, sha256_file};
use super::{Commit, git};
use crate::results::BuildInfo;
use anyhow::{Context, Result};
use std::path::Path;
use std::process::Command;
use std::time::{Instant, SystemTime};

/// The end of a command's output, for a record's message.
fn tail(bytes: &[u8], lines: usize) -> String {
    crate::run::engine::last_lines(&String::from_utf8_lossy(bytes), lines)
}

/// cargo in `worktree`, supervised (`run::child`): interrupting or killing cullbench ends the
/// build, rustc processes included.
fn cargo(worktree: &Path, target: &Path, args: &[&str]) -> Result<std::process::Output> {
    let mut c = Command::new("cargo");
    c.current_dir(worktree)
        .args(args)
        .arg("--target-dir")
        .arg(target)
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET_DIR");
    crate::run::child::output(&mut c).context("cannot start cargo")
}

/// How long `version --json` of a fresh build may take before it is a failed build (it answers
/// in milliseconds; a binary that hangs must not hang history).
const VERSION_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(60);

/// What `cullbench version --json` of `binary` says, or `None` for a binary that predates it
/// (or that does not answer within [`VERSION_TIMEOUT`]). Supervised, as every child is.
pub fn build_info(binary: &Path) -> Option<BuildInfo> {
    let mut c = Command::new(binary);
    c.args(["version", "--json"]);
    let o = crate::run::child::output_within(&mut c, VERSION_TIMEOUT).ok()??;
    let info: BuildInfo = o.status.success().then(|| serde_json::from_slice(&o.stdout).ok()).flatten()?;
    info.is_well_formed().then_some(info)
}

/// The commit's binary in the store: an earlier build when its record is this machine's (sealed,
/// `store::is_sealed`) and says built with the binary unchanged (or says the commit does not
/// build), else a new build. A commit that does not build is recorded as such.
pub fn ensure_built(store: &Store, repo: &Path, commit: &Commit) -> Result<BuildRecord> {
    if let Some(r) = stored(store, commit)? {
        return Ok(r);
    }
    let start = Instant::now();
    let mut record = build(store, repo, commit)?;
    record.seconds = start.elapsed().as_secs_f64();
    store.save_build(&record)?;
    Ok(record)
}

/// The commit's record when it is this machine's (sealed) and still true: it says the commit does
/// not build, or the stored binary has the recorded hash.
fn stored(store: &Store, commit: &Commit) -> Result<Option<BuildRecord>> {
    let Some(r) = store.build_record(&commit.id)?.filter(super::store::is_sealed) else { return Ok(None) };
    let intact = r.status == BuildStatus::BuildFailed
        || sha256_file(&store.binary(&commit.id)?).is_ok_and(|h| h == r.binary_sha256);
    Ok(intact.then_some(r))
}

/// Copies `binary` into the store as the commit's, and the record of that build (not yet saved).
fn install(
    store: &Store,
    commit: &Commit,
    binary: &Path,
    proof: Proof,
    info: Option<BuildInfo>,
    message: String,
) -> Result<BuildRecord> {
    let dest = store.binary(&commit.id)?;
    crate::results::atomic::create_dir(&store.commit_dir(&commit.id)?)?;
    // Never through a link planted in the store (at the binary's name or a temporary one).
    crate::results::atomic::copy_file(binary, &dest)?;
    Ok(BuildRecord {
        commit: commit.clone(),
        status: BuildStatus::Built,
        proof: Some(proof),
        build_info: info,
        binary_sha256: sha256_file(&dest)?,
        seconds: 0.0,
        message,
        seal: String::new(),
        same_code_as: None,
    })
}

/// The commit's binary in the store from `binary`, a build made elsewhere (`history run
/// --binary`, e.g. the one the test suite just built), when the store holds no intact build of
/// it: proven as a fresh build is (`version --json` names this commit, clean, for both crates),
/// so an adopted binary carries [`Proof::Embedded`] and its record says where it came from.
/// A binary that does not prove to be this commit's is refused (an error, not a failed build:
/// the commit itself may build).
pub fn adopt(store: &Store, commit: &Commit, binary: &Path) -> Result<BuildRecord> {
    if let Some(r) = stored(store, commit)?.filter(|r| r.status == BuildStatus::Built) {
        return Ok(r);
    }
    let info = build_info(binary);
    match &info {
        Some(b) if b.is_clean_build_of(&commit.id) => {}
        Some(b) => anyhow::bail!(
            "--binary {}: it says it is {}, not a clean build of {}",
            binary.display(),
            b.describe(),
            commit.id
        ),
        None => anyhow::bail!("--binary {}: it does not say which commit it is (`version --json`)", binary.display()),
    }
    let message = "adopted: a binary given with --binary, a clean build of this commit by its own account";
    let record = install(store, commit, binary, Proof::Embedded, info, message.into())?;
    store.save_build(&record)?;
    Ok(record)
}

/// The record of a commit that is not built because its measured code is its first parent's
/// (`history::code`): `measured` is the commit whose build and runs stand for it. Saved.
pub fn same_code(store: &Store, commit: &Commit, measured: &str) -> Result<BuildRecord> {
    let message = format!("not built: its measured code is that of {measured}, whose measurement it reuses");
    let record = BuildRecord {
        status: BuildStatus::SameCode,
        same_code_as: Some(measured.to_string()),
        ..failed(commit, message)
    };
    store.save_build(&record)?;
    Ok(record)
}

fn failed(commit: &Commit, message: String) -> BuildRecord {
    BuildRecord {
        commit: commit.clone(),
        status: BuildStatus::BuildFailed,
        proof: None,
        build_info: None,
        binary_sha256: String::new(),
        seconds: 0.0,
        message,
        seal: String::new(),
        same_code_as: None,
    }
}

fn build(store: &Store, repo: &Path, commit: &Commit) -> Result<BuildRecord> {
    let wt = store.worktree(&commit.id)?;
    let target = store.target_dir()?;
    if wt.exists() {
        let _ = git(repo, &["worktree", "remove", "--force", "--end-of-options", &wt.to_string_lossy()]);
        let _ = crate::results::atomic::remove_dir(&wt);
    }
    let _ = git(repo, &["worktree", "prune"]);
    crate::results::atomic::create_dir(crate::results::input::folder_of(&wt))?;
    git(repo, &["worktree", "add", "--detach", "--force", "--end-of-options", &wt.to_string_lossy(), &commit.id])
        .with_context(|| format!("commit {}: cannot make its worktree", commit.short()))?;
    let result = build_in(store, &wt, &target, commit);
    let _ = git(repo, &["worktree", "remove", "--force", "--end-of-options", &wt.to_string_lossy()]);
    let _ = crate::results::atomic::remove_dir(&wt);
    result
}

fn build_in(store: &Store, wt: &Path, target: &Path, commit: &Commit) -> Result<BuildRecord> {
    let head = git(wt, &["rev-parse", "HEAD"])?;
    if head != commit.id {
        return Ok(failed(commit, format!("the worktree is at {head}, not {}", commit.id)));
    }
    let clean = cargo(wt, target, &["clean", "--release", "-p", "tracer", "-p", "cullbench"])?;
    if !clean.status.success() {
        return Ok(failed(commit, format!("cargo clean -p failed:\n{}", tail(&clean.stderr, 20))));
    }
    let started = SystemTime::now();
    let out = cargo(wt, target, &["build", "--release", "-p", "cullbench", "--bin", "cullbench"])?;
    if !out.status.success() {
        return Ok(failed(commit, format!("cargo build failed:\n{}", tail(&out.stderr, 20))));
    }
    let built = target.join("release").join("cullbench");
    let fresh = std::fs::metadata(&built).and_then(|m| m.modified()).is_ok_and(|t| t >= started);
    if !fresh {
        return Ok(failed(commit, format!("{} is older than the build: not this commit's binary", built.display())));
    }
    let info = build_info(&built);
    let proof = match &info {
        Some(b) if b.is_clean_build_of(&commit.id) => Proof::Embedded,
        Some(b) => {
            let msg = format!("the binary says it is {}, not a clean build of {}", b.describe(), commit.id);
            return Ok(failed(commit, msg));
        }
        None => Proof::CleanRebuild,
    };
    install(store, commit, &built, proof, info, String::new())
}
