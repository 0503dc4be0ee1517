//! The run folder of one run: its manifest at the start, and what `--resume` keeps.

use super::RunOptions;
use super::provenance;
use crate::config::experiment::Experiment;
use crate::results::{Manifest, RawRow, SummaryRow, read_csv};
use anyhow::{Context, Result, bail};
use tracer::Kernel;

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
    if exp.kernels.contains(&Kernel::Simd) {
        manifest.simd = exp.simd_isa.map_or_else(|| "none".into(), |i| i.describe());
    }
    manifest.quick = opts.quick;
    manifest.shard = opts.shard.map(|(k, n)| format!("{k}/{n}")).unwrap_or_default();
    manifest
}

/// The rows a run keeps: with `--resume` and a summary in the folder, the folder's (after
/// checking that it holds a run of the same file, settings, shard and instruction set; `manifest`
/// takes over its start time); else none.
pub fn resume(exp: &Experiment, opts: &RunOptions, manifest: &mut Manifest) -> Result<(Vec<SummaryRow>, Vec<RawRow>)> {
    let out = &opts.out;
    let (summary_path, raw_path) = (out.join("summary.csv"), out.join("raw.csv"));
    if !(opts.resume && summary_path.exists()) {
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
    if exp.kernels.contains(&Kernel::Simd) && !old.simd.is_empty() && old.simd != manifest.simd {
        bail!(
            "{}: cannot resume: its simd cells ran on {}, this run would use {}; use another --out",
            out.display(),
            old.simd,
            manifest.simd
        );
    }
    manifest.started = old.started;
    Ok((read_csv(&summary_path)?, if raw_path.exists() { read_csv(&raw_path)? } else { Vec::new() }))
}
