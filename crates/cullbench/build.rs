//! Records the compiler version, profile and build commit (`../tracer/build_git.rs`) for run manifests.
include!("../tracer/build_git.rs");

fn main() {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = std::process::Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=CULLBENCH_RUSTC_VERSION={}", version.trim());
    println!("cargo:rustc-env=CULLBENCH_PROFILE={}", std::env::var("PROFILE").unwrap_or_default());
    emit_git_info("CULLBENCH");
}
