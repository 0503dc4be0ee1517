// Shared by the build scripts of both crates (`include!`d): one definition of the build commit.

/// The commit this crate is built from and whether its sources differ from it, for the binary
/// to prove which commit it is (issue 14: a target folder shared between worktrees judges
/// freshness by file times and can hand back another commit's build). Emits
/// `<PREFIX>_BUILD_COMMIT` (`unknown` outside a git checkout) and `<PREFIX>_BUILD_DIRTY`.
/// The script reruns when HEAD, the branch it points to, the index or any source changes.
fn emit_git_info(prefix: &str) {
    use std::path::{Path, PathBuf};
    use std::process::Command;
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
    let git = |args: &[&str]| -> Option<String> {
        // `--no-optional-locks`: `git status` would otherwise refresh and rewrite the index,
        // which this script watches, so that every build reran it and rebuilt both crates.
        let o = Command::new("git").arg("--no-optional-locks").arg("-C").arg(&dir).args(args).output().ok()?;
        o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Tracked changes or untracked files in what the binary is built from: the crates and the
    // workspace's manifest and lock file (":/" = from the repository's top).
    let dirty = match git(&["status", "--porcelain", "--", ":/crates", ":/Cargo.toml", ":/Cargo.lock"]) {
        Some(s) => !s.is_empty(),
        None => commit != "unknown",
    };
    println!("cargo:rustc-env={prefix}_BUILD_COMMIT={commit}");
    println!("cargo:rustc-env={prefix}_BUILD_DIRTY={dirty}");
    let mut watch: Vec<PathBuf> =
        vec![dir.join("build.rs"), dir.join(file!()), dir.join("src"), dir.join("Cargo.toml")];
    if let Some(top) = git(&["rev-parse", "--show-toplevel"]) {
        watch.push(Path::new(&top).join("Cargo.lock"));
        watch.push(Path::new(&top).join("Cargo.toml"));
    }
    let mut git_paths = vec!["HEAD".to_string(), "index".into(), "packed-refs".into()];
    if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
        git_paths.push(r);
    }
    for p in git_paths {
        if let Some(path) = git(&["rev-parse", "--path-format=absolute", "--git-path", &p]) {
            watch.push(PathBuf::from(path));
        }
    }
    for p in watch.into_iter().filter(|p| p.exists()) {
        println!("cargo:rerun-if-changed={}", p.display());
    }
}
