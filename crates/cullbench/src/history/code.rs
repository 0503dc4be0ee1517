//! Which commits can differ in what history measures: a commit's *measured code* is the set of
//! files its binary is built from (both crates' sources, build scripts, assets and manifests, the
//! workspace manifest and lock file, a toolchain file or cargo config if one exists). A commit
//! whose measured code is that of its first parent builds the same program (apart from the
//! embedded commit id), so `history run` neither builds nor runs it: it reuses its parent's
//! measurement (recorded as `same-code`) and can carry no change point, and `history bisect`
//! never names it. Tests, docs, experiment files, scripts and CI are not measured code: history
//! runs the current checkout's experiment files with every commit's binary.

use super::{Commit, git};
use anyhow::Result;
use std::collections::BTreeMap;
use std::path::Path;

/// The paths (files or folders, from the repository root) a binary is built from.
pub const MEASURED: &[&str] = &[
    "Cargo.toml",
    "Cargo.lock",
    "rust-toolchain",
    "rust-toolchain.toml",
    ".cargo",
    "crates/tracer/Cargo.toml",
    "crates/tracer/build.rs",
    "crates/tracer/build_git.rs",
    "crates/tracer/src",
    "crates/cullbench/Cargo.toml",
    "crates/cullbench/build.rs",
    "crates/cullbench/assets",
    "crates/cullbench/src",
];

/// The measured code of `commit` (a checked hex id): git's object ids of [`MEASURED`] there, one
/// line each (`git ls-tree`; a path the commit lacks is absent).
pub fn key(repo: &Path, commit: &str) -> Result<String> {
    let mut args = vec!["ls-tree", "--full-tree", "--end-of-options", commit, "--"];
    args.extend(MEASURED);
    git(repo, &args)
}

/// The first parent of `commit`, or `None` for a root commit.
fn first_parent(repo: &Path, commit: &str) -> Option<String> {
    let p = git(repo, &["rev-parse", "--verify", "-q", "--end-of-options", &format!("{commit}^1")]).ok()?;
    super::store::is_commit_id(&p).then_some(p)
}

/// For each of `commits` (in order): the commit whose measurement it reuses, when its measured
/// code equals its first parent's and that parent is one of `commits` (followed to the first of
/// a run of same-code commits); `None` for a commit that is measured.
pub fn same_code(repo: &Path, commits: &[Commit]) -> Result<Vec<Option<String>>> {
    let mut keys: BTreeMap<&str, String> = BTreeMap::new();
    for c in commits {
        keys.insert(&c.id, key(repo, &c.id)?);
    }
    let mut measured_as: BTreeMap<String, String> = BTreeMap::new();
    let mut out = Vec::with_capacity(commits.len());
    for c in commits {
        let reuse = first_parent(repo, &c.id)
            .filter(|p| keys.get(p.as_str()).is_some_and(|k| *k == keys[c.id.as_str()]))
            .and_then(|p| measured_as.get(&p).cloned());
        measured_as.insert(c.id.clone(), reuse.clone().unwrap_or_else(|| c.id.clone()));
        out.push(reuse);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    fn run(dir: &Path, args: &[&str]) -> String {
        let o = Command::new("git").arg("-C").arg(dir).args(args).output().unwrap();
        assert!(o.status.success(), "git {args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).trim().to_string()
    }

    fn commit(dir: &Path, file: &str, text: &str) -> Commit {
        let p = dir.join(file);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(&p, text).unwrap();
        run(dir, &["add", "-A"]);
        run(dir, &["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", file]);
        let id = run(dir, &["rev-parse", "HEAD"]);
        Commit { id, subject: file.into(), date: String::new() }
    }

    #[test]
    fn a_commit_that_changes_no_measured_file_reuses_its_parents_measurement() {
        let d = std::env::temp_dir().join(format!("cullbench-code-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        run(&d, &["init", "-q"]);
        let cs = [
            commit(&d, "crates/tracer/src/lib.rs", "fn a() {}"),
            commit(&d, "README.md", "docs only"),
            commit(&d, "crates/tracer/tests/t.rs", "a test only"),
            commit(&d, "crates/cullbench/src/main.rs", "fn main() {}"),
            commit(&d, "experiments/x.toml", "an experiment only"),
            commit(&d, "Cargo.lock", "a dependency moved"),
            commit(&d, "crates/cullbench/assets/page.css", "a style the binary embeds"),
        ];
        let same = same_code(&d, &cs).unwrap();
        let id = |i: usize| Some(cs[i].id.clone());
        assert_eq!(same, vec![None, id(0), id(0), None, id(3), None, None]);
        // Without its parent among the commits, a commit is measured.
        assert_eq!(same_code(&d, &cs[1..3]).unwrap(), vec![None, id(1)]);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
