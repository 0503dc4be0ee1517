//! The machine and build facts a run records in its manifest (everything but the experiment's
//! own fields).

use crate::results::manifest::Fingerprint;
use crate::results::{BuildInfo, Manifest};
use std::process::Command;
use std::time::SystemTime;

pub fn now_rfc3339() -> String {
    humantime::format_rfc3339_seconds(SystemTime::now()).to_string()
}

fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).output().ok()?;
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// The machine and build facts of this process.
pub fn machine() -> Manifest {
    let cpu_model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let mut target_features = Vec::new();
    macro_rules! feat {
        ($($f:literal),*) => { $( if cfg!(target_feature = $f) { target_features.push($f.to_string()); } )* };
    }
    feat!("sse2", "sse4.1", "sse4.2", "avx", "avx2", "fma", "avx512f");
    let fingerprint = fingerprint(&cpu_model, &target_features);
    let build = BuildInfo::this();
    Manifest {
        fingerprint,
        cullbench_version: env!("CARGO_PKG_VERSION").into(),
        commit: build.commit.clone(),
        dirty: build.any_dirty(),
        checkout_head: git(&["rev-parse", "HEAD"]).unwrap_or_default(),
        rustc: env!("CULLBENCH_RUSTC_VERSION").into(),
        profile: env!("CULLBENCH_PROFILE").into(),
        target_features,
        cpu_model,
        simd: tracer::simd::simd_isa(),
        cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        command_line: command_line(std::env::args_os()),
        started: now_rfc3339(),
        ..Manifest::default()
    }
}

/// The command as a reader reruns it, with no path of this machine in it: the binary named
/// `cullbench` (its build commit is the manifest's `commit`), an argument that is an absolute
/// path inside the working folder made relative to it, and an absolute path elsewhere shown
/// by its file name only (`<...>/name`). `args_os`: a path that is not UTF-8 must not panic
/// (`std::env::args` does).
pub fn command_line(args: impl IntoIterator<Item = std::ffi::OsString>) -> String {
    let one = |a: &std::ffi::OsString| portable_path(std::path::Path::new(a));
    let mut it = args.into_iter();
    let mut out = vec![it.next().map(|_| "cullbench".to_string()).unwrap_or_default()];
    // `--out=/abs/path`: the value after `=` too.
    out.extend(it.map(|a| match a.to_string_lossy().split_once('=') {
        Some((k, v)) if k.starts_with("--") && v.starts_with('/') => format!("{k}={}", one(&v.into())),
        _ => one(&a),
    }));
    out.join(" ")
}

/// A path as a manifest records it: relative paths as given, an absolute path that shares more
/// than the root with the working folder relative to it (`../../experiments/x.toml`), any other
/// absolute path by its file name only (`<...>/name`): no path of this machine is recorded.
pub fn portable_path(p: &std::path::Path) -> String {
    use std::path::Component;
    if !p.is_absolute() {
        return p.to_string_lossy().into_owned();
    }
    if let Ok(cwd) = std::env::current_dir() {
        let (a, b): (Vec<Component>, Vec<Component>) = (p.components().collect(), cwd.components().collect());
        let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
        // More than the root in common (`/` and one folder at least).
        if common >= 2 && !a[common..].iter().any(|c| matches!(c, Component::ParentDir)) {
            let mut rel = std::path::PathBuf::new();
            for _ in common..b.len() {
                rel.push("..");
            }
            rel.extend(&a[common..]);
            let r = rel.to_string_lossy();
            return if r.is_empty() { ".".into() } else { r.into_owned() };
        }
    }
    match p.file_name() {
        Some(n) => format!("<...>/{}", n.to_string_lossy()),
        None => "<...>".into(),
    }
}

/// The first value of a `/proc/cpuinfo` field.
fn cpuinfo(field: &str) -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.split(':').next().is_some_and(|k| k.trim() == field))
                .map(|l| l.split_once(':').map_or("", |x| x.1).trim().to_string())
        })
        .unwrap_or_default()
}

fn read_trimmed(path: &str) -> String {
    std::fs::read_to_string(path).map(|s| s.trim().to_string()).unwrap_or_default()
}

/// This machine's and build's [`Fingerprint`].
fn fingerprint(cpu_model: &str, target_features: &[String]) -> Fingerprint {
    use sha2::Digest;
    let flags = cpuinfo("flags");
    let mut cargo_features = Vec::new();
    if cfg!(feature = "embree") {
        cargo_features.push("embree");
    }
    Fingerprint {
        cpu_model: cpu_model.to_string(),
        cpu_flags_sha: sha2::Sha256::digest(flags.as_bytes()).iter().take(8).map(|b| format!("{b:02x}")).collect(),
        microcode: cpuinfo("microcode"),
        cores: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        kernel: read_trimmed("/proc/sys/kernel/osrelease"),
        rustc: env!("CULLBENCH_RUSTC_VERSION").into(),
        governor: read_trimmed("/sys/devices/system/cpu/cpu0/cpufreq/scaling_governor"),
        build: format!(
            "{} build; target features {}; cargo features {}",
            env!("CULLBENCH_PROFILE"),
            target_features.join(","),
            if cargo_features.is_empty() { "none".to_string() } else { cargo_features.join(",") }
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::command_line;

    #[test]
    fn the_command_names_no_path_of_this_machine() {
        let cwd = std::env::current_dir().unwrap();
        let args = [
            "/tmp/runs/cullbench-abc".into(),
            "run".into(),
            cwd.join("experiments/table2.toml").into_os_string(),
            "--out".into(),
            "/home/someone/secret/out".into(),
            format!("--baseline={}", cwd.join("results/b").display()).into(),
            "relative/x".into(),
        ];
        let c = command_line(args);
        assert_eq!(c, "cullbench run experiments/table2.toml --out <...>/out --baseline=results/b relative/x");
    }
}
