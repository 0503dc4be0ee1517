//! `manifest.toml`: provenance written with every run (what ran, where, built how, from which
//! commit and file). Read and written only here, with one error policy: a manifest that cannot be
//! read or parsed is an error naming the file. The facts are gathered by `run::provenance`.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, Serialize, Deserialize, Default)]
pub struct Manifest {
    pub cullbench_version: String,
    pub commit: String,
    pub dirty: bool,
    pub rustc: String,
    pub profile: String,
    pub target_features: Vec<String>,
    /// The instruction set the `simd` kernel ran on (`"avx512 (16 lanes)"`): the experiment's
    /// `simd_isa`, or the widest this CPU has (detected at run time). In runs without simd cells,
    /// what it would have used.
    pub simd: String,
    pub cpu_model: String,
    pub cores: usize,
    pub threads: usize,
    pub experiment: String,
    pub experiment_file: String,
    pub experiment_sha256: String,
    pub command_line: String,
    pub started: String,
    pub finished: String,
    pub width: u32,
    pub height: u32,
    pub repetitions: u32,
    pub warmup: u32,
    pub quick: bool,
    /// `K/N` when this run is one shard of a sweep.
    pub shard: String,
    /// The full ray/triangle test (`mt` or `watertight`); absent in runs made before it existed,
    /// which all used `mt`.
    #[serde(default)]
    pub triangle_test: String,
}

/// The manifest's file name inside a run folder.
pub const FILE: &str = "manifest.toml";

impl Manifest {
    /// Reads `dir/manifest.toml`.
    pub fn read(dir: &Path) -> Result<Manifest> {
        let p = dir.join(FILE);
        let text = super::input::read_text(&p, "manifest", super::input::MAX_TABLE_BYTES)?;
        toml::from_str(&text).with_context(|| format!("{}: malformed manifest", p.display()))
    }

    /// Writes `dir/manifest.toml` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        super::atomic::write_atomic(&dir.join(FILE), toml::to_string(self)?.as_bytes())
    }
}
