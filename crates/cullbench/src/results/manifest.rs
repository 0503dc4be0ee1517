//! `manifest.toml`: provenance written with every run (what ran, where, built how, from which
//! commit and file). Read and written only here, with one error policy: a manifest that cannot be
//! read or parsed is an error naming the file. The facts are gathered by `run::provenance`.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, Serialize, Deserialize, Default)]
pub struct Manifest {
    pub cullbench_version: String,
    /// The commit the binary was built from (embedded at compile time, see `results::build`).
    /// Runs made before that recorded the checkout's HEAD here instead.
    pub commit: String,
    /// The binary's sources differed from `commit` (or its two crates came from different commits).
    pub dirty: bool,
    /// `git rev-parse HEAD` of the folder the command ran in: only that, which need not be the
    /// binary's commit (empty outside a checkout and in runs made before it was recorded).
    #[serde(default)]
    pub checkout_head: String,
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
    /// The experiment's description, as it ran (runs made before it have none: `report` then
    /// reads it from `experiment_file` if that file is still the one that ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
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
    /// What the timings depend on besides the code; `compare` judges times only between runs of
    /// one fingerprint. Empty in runs made before it existed.
    #[serde(default)]
    pub fingerprint: Fingerprint,
    /// The repetitions the experiment asked for (`precision`) and what the run reached; see
    /// `run::measure`.
    #[serde(default)]
    pub precision_target: Option<f64>,
    /// Runs made before issue 30: the bootstrap interval of the control cell's ratio, pooled
    /// over meshes (read, shown for those runs, no longer written: see `aa_control`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_floor: Option<NoiseFloor>,
    /// The A/A control (the first reference timed twice every round): what the run could tell
    /// apart, and how busy the machine was (`analysis::cells::aa_control`).
    #[serde(default)]
    pub aa_control: Option<AaControl>,
}

/// The A/A control of a run: over its meshes, the control's ratio to its reference (the median
/// of per-round ratios: 1 on a machine whose two renders of one cell agree), its intervals'
/// widest bounds, the largest change a comparison of this run with an equal one detects (power
/// 0.8), and the rounds run while other processes loaded the machine.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, Default, PartialEq)]
pub struct AaControl {
    pub ratio_low: f64,
    pub ratio_high: f64,
    /// The lowest and highest bound of the meshes' intervals.
    pub ci_low: f64,
    pub ci_high: f64,
    /// Relative (0.031: 3.1 %).
    pub detectable: f64,
    pub rounds: u32,
    pub busy_rounds: u32,
}

impl AaControl {
    /// `ratio 0.99-1.01 (interval 0.97-1.03); detects 3.1 %; 0 of 5 rounds busy`.
    pub fn describe(&self) -> String {
        format!(
            "ratio {:.3}-{:.3} (interval {:.3}-{:.3}); a comparison with an equal run detects {:.1} %; {} of {} rounds \
             ran beside another process's load",
            self.ratio_low,
            self.ratio_high,
            self.ci_low,
            self.ci_high,
            100.0 * self.detectable,
            self.busy_rounds,
            self.rounds
        )
    }
}

/// The 95 % interval of the A/A control ratio (see [`Manifest::noise_floor`]).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, Default, PartialEq)]
pub struct NoiseFloor {
    pub low: f64,
    pub high: f64,
    /// Every mesh's control interval includes 1.
    pub stable: bool,
}

impl NoiseFloor {
    /// The interval's half-width relative to 1, in percent (`+-2.1 %`).
    pub fn half_width_pct(&self) -> f64 {
        100.0 * (self.high - self.low) / 2.0
    }

    /// `+-2.1 % (0.98-1.02, stable)`, or `machine unstable`.
    pub fn describe(&self) -> String {
        format!(
            "+-{:.1} % ({:.3}-{:.3}{})",
            self.half_width_pct(),
            self.low,
            self.high,
            if self.stable { ", stable" } else { ": machine unstable, the A/A control's interval excludes 1" }
        )
    }
}

/// The machine and build a timing comes from. Two runs' times are compared only when their
/// fingerprints are equal (counters and images always are).
#[derive(Clone, Debug, Serialize, Deserialize, Default, PartialEq, Eq)]
pub struct Fingerprint {
    pub cpu_model: String,
    /// SHA-256 (first 16 hex digits) of the CPU's flag list.
    pub cpu_flags_sha: String,
    pub microcode: String,
    pub cores: usize,
    /// The OS kernel release.
    pub kernel: String,
    pub rustc: String,
    /// CPU frequency governor, where readable.
    pub governor: String,
    /// Build profile, target features and cargo features.
    pub build: String,
}

impl Fingerprint {
    /// A short id of the whole fingerprint (empty for runs that have none).
    pub fn id(&self) -> String {
        if *self == Fingerprint::default() {
            return String::new();
        }
        use sha2::Digest;
        let text = toml::to_string(self).unwrap_or_default();
        sha2::Sha256::digest(text.as_bytes()).iter().take(6).map(|b| format!("{b:02x}")).collect()
    }
}

/// The manifest's file name inside a run folder.
pub const FILE: &str = "manifest.toml";

impl Manifest {
    /// Reads `dir/manifest.toml`.
    pub fn read(dir: &Path) -> Result<Manifest> {
        let p = dir.join(FILE);
        let bytes = super::input::read_in_folder(dir, FILE, "manifest", super::input::MAX_TABLE_BYTES)?;
        let text =
            String::from_utf8(bytes).map_err(|_| anyhow::anyhow!("{}: manifest is not UTF-8 text", p.display()))?;
        let m: Manifest = toml::from_str(&text).with_context(|| format!("{}: malformed manifest", p.display()))?;
        // The name becomes file names (`<experiment>.md`): it must not lead outside the folder.
        super::labels::check_experiment_name(&m.experiment)
            .map_err(|e| anyhow::anyhow!("{}: key `experiment`: {e}", p.display()))?;
        Ok(m)
    }

    /// Writes `dir/manifest.toml` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        super::atomic::write_atomic(&dir.join(FILE), toml::to_string(self)?.as_bytes())
    }
}
