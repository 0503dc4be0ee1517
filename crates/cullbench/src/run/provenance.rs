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
        // args_os: a path that is not UTF-8 must not panic (std::env::args does).
        command_line: std::env::args_os().map(|a| a.to_string_lossy().into_owned()).collect::<Vec<_>>().join(" "),
        started: now_rfc3339(),
        ..Manifest::default()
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
