//! The run folder of one run: its manifest at the start, and what `--resume` keeps.

use super::RunOptions;
use super::provenance;
use crate::config::experiment::Experiment;
use crate::results::folders::{read_raw, read_summary};
use crate::results::{Manifest, RawRow, SummaryRow};
use anyhow::{Context, Result, bail};

/// The manifest a run starts with (`finished` is set at the end).
pub fn start_manifest(exp: &Experiment, opts: &RunOptions, threads: usize) -> Manifest {
    let mut manifest = provenance::machine();
    manifest.threads = threads;
    manifest.experiment = exp.name.clone();
    manifest.experiment_file = exp.file.display().to_string();
    manifest.experiment_sha256 = exp.file_sha256.clone();
    manifest.width = exp.width;
    manifest.height = exp.height;
    manifest.repetitions = exp.repetitions;
    manifest.warmup = exp.warmup;
    manifest.triangle_test = exp.triangle_test.name().into();
    if exp.kernels.iter().any(|k| k.is_simd()) {
        manifest.simd = exp.simd_isa.map_or_else(|| "none".into(), |i| i.describe());
    }
    manifest.quick = opts.quick;
    manifest.shard = opts.shard.map(|(k, n)| format!("{k}/{n}")).unwrap_or_default();
    manifest
}

/// Whether a run may write into its `--out`: a missing or empty folder, or with `--overwrite`
/// anything, or with `--resume` a folder that holds a run (whose manifest [`resume`] then checks).
/// Anything else would overwrite another run's (or a user's) files without a word.
pub fn check_out(opts: &RunOptions) -> Result<()> {
    let out = &opts.out;
    let Ok(mut entries) = std::fs::read_dir(out) else { return Ok(()) };
    let has_run = out.join(crate::results::manifest::FILE).is_file();
    if entries.next().is_none() || opts.overwrite || (opts.resume && has_run) {
        return Ok(());
    }
    if has_run {
        bail!(
            "{}: holds the files of another run; use --resume to finish it, --overwrite to replace it, or another \
             --out",
            out.display()
        );
    }
    bail!(
        "{}: is not empty and holds no run (no manifest.toml); use another --out, or --overwrite to write into it",
        out.display()
    );
}

/// The rows a run keeps: with `--resume` and a run in the folder, the folder's (after checking
/// that it holds a run of the same file, settings, shard and instruction set; `manifest` takes
/// over its start time); else none.
pub fn resume(exp: &Experiment, opts: &RunOptions, manifest: &mut Manifest) -> Result<(Vec<SummaryRow>, Vec<RawRow>)> {
    let out = &opts.out;
    let has_manifest = out.join(crate::results::manifest::FILE).is_file();
    if !opts.resume || !(has_manifest || out.join("summary.csv").exists()) {
        return Ok((Vec::new(), Vec::new()));
    }
    let old = Manifest::read(out).context("cannot resume: no readable manifest")?;
    if old.experiment_sha256 != exp.file_sha256 || old.quick != opts.quick || old.shard != manifest.shard {
        bail!(
            "{}: cannot resume: the folder holds a run of another experiment file, --quick setting or shard; use \
             another --out",
            out.display()
        );
    }
    if exp.kernels.iter().any(|k| k.is_simd()) && !old.simd.is_empty() && old.simd != manifest.simd {
        bail!(
            "{}: cannot resume: its simd cells ran on {}, this run would use {}; use another --out",
            out.display(),
            old.simd,
            manifest.simd
        );
    }
    manifest.started = old.started;
    let rows = if out.join("summary.csv").exists() { read_summary(out)? } else { Vec::new() };
    Ok((rows, read_raw(out)?))
}
