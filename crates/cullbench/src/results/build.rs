//! Which commit a binary was built from, embedded at compile time by both crates' build scripts
//! (`crates/tracer/build_git.rs`). `cullbench version --json` prints it; `history run` reads it
//! back from each commit's binary to prove the binary is that commit's build, and every manifest
//! records it as `commit` (the checkout the command ran in is `checkout_head`, a different fact).

use serde::{Deserialize, Serialize};

/// Whether `s` is a full git object id (40 hex digits, or 64 in a SHA-256 repository): what a
/// store's folder names and records, and a binary's account of itself, must hold before they
/// reach a path, a table or a git command.
pub fn is_commit_id(s: &str) -> bool {
    matches!(s.len(), 40 | 64) && s.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct BuildInfo {
    pub version: String,
    /// The commit the `cullbench` crate was built from (`unknown` outside a git checkout).
    pub commit: String,
    /// Its sources (crates/, Cargo.toml, Cargo.lock) differed from `commit` at build time.
    pub dirty: bool,
    /// The same two facts for the `tracer` crate, which is compiled separately and could, in a
    /// stale shared target folder, come from another commit.
    pub tracer_commit: String,
    pub tracer_dirty: bool,
    pub rustc: String,
    pub profile: String,
}

impl BuildInfo {
    /// This binary's build.
    pub fn this() -> BuildInfo {
        BuildInfo {
            version: env!("CARGO_PKG_VERSION").into(),
            commit: env!("CULLBENCH_BUILD_COMMIT").into(),
            dirty: env!("CULLBENCH_BUILD_DIRTY") == "true",
            tracer_commit: tracer::BUILD_COMMIT.into(),
            tracer_dirty: tracer::BUILD_DIRTY,
            rustc: env!("CULLBENCH_RUSTC_VERSION").into(),
            profile: env!("CULLBENCH_PROFILE").into(),
        }
    }

    /// Both crates come from one clean build of `commit`: the check `history run` makes
    /// against the worktree's HEAD before it runs a binary.
    pub fn is_clean_build_of(&self, commit: &str) -> bool {
        self.commit == commit && self.tracer_commit == commit && !self.dirty && !self.tracer_dirty
    }

    /// Dirty when either crate's sources differed or the two crates came from different commits.
    pub fn any_dirty(&self) -> bool {
        self.dirty || self.tracer_dirty || self.commit != self.tracer_commit
    }

    /// `0.1.0 (f23d3c1, dirty)`.
    pub fn describe(&self) -> String {
        use super::escape::{prefix, terminal};
        let short = prefix(&self.commit, 12);
        let mut s = format!("{} ({short}", self.version);
        if self.commit != self.tracer_commit {
            s += &format!(", tracer {}", prefix(&self.tracer_commit, 12));
        }
        if self.any_dirty() {
            s += ", dirty";
        }
        terminal(&(s + ")")).into_owned()
    }

    /// What a binary says of itself is only taken when it could be true: each commit a full id
    /// (`is_commit_id`) or `unknown`, the other fields short, printable text (a foreign binary's
    /// `version --json` is not trusted: its id reached tables, paths and messages).
    pub fn is_well_formed(&self) -> bool {
        let id = |c: &str| c == "unknown" || is_commit_id(c);
        let text = |t: &str| t.len() <= 200 && !t.chars().any(char::is_control);
        id(&self.commit) && id(&self.tracer_commit) && text(&self.version) && text(&self.rustc) && text(&self.profile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clean_build_needs_both_crates_at_the_commit() {
        let mut b = BuildInfo::this();
        b.commit = "abc".into();
        b.tracer_commit = "abc".into();
        b.dirty = false;
        b.tracer_dirty = false;
        assert!(b.is_clean_build_of("abc") && !b.any_dirty());
        assert!(!b.is_clean_build_of("abd"));
        b.tracer_commit = "old".into();
        assert!(!b.is_clean_build_of("abc") && b.any_dirty());
        assert!(b.describe().contains("tracer old"), "{}", b.describe());
        b.tracer_commit = "abc".into();
        b.tracer_dirty = true;
        assert!(!b.is_clean_build_of("abc") && b.describe().ends_with("dirty)"));
    }
}
