//! What the user typed: the clap types of every subcommand, and `From` impls of its value enums
//! into the tracer's types. Imports nothing of this crate; `commands` turns these into work.

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use tracer::TriangleTest;
use tracer::simd::SimdIsa;
use tracer::{AngleForm, Kernel};

/// A share typed as a fraction (0.02: 2 %): a finite number in [0, 1). NaN, infinities and
/// negatives were taken as they were and made every comparison with them false.
fn fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && (0.0..1.0).contains(&x) => Ok(x),
        Ok(_) => Err(format!("{s}: must be a fraction in [0, 1) (0.02: 2 %)")),
        Err(e) => Err(format!("{s}: {e}")),
    }
}

/// A minimum effect, as a fraction of the value: finite, in [0, 10) (`compare --min-effect 9`
/// judges only a tenfold change).
fn effect(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && (0.0..10.0).contains(&x) => Ok(x),
        Ok(_) => Err(format!("{s}: must be in [0, 10) (0.025: 2.5 %)")),
        Err(e) => Err(format!("{s}: {e}")),
    }
}

/// A probability in (0, 1).
fn probability(s: &str) -> Result<f64, String> {
    match fraction(s) {
        Ok(x) if x > 0.0 => Ok(x),
        _ => Err(format!("{s}: must be a probability in (0, 1)")),
    }
}

/// A time budget in seconds: finite, in [0, 10^6] (about 11 days).
fn seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && (0.0..=1e6).contains(&x) => Ok(x),
        Ok(_) => Err(format!("{s}: must be a number of seconds in [0, 1000000]")),
        Err(e) => Err(format!("{s}: {e}")),
    }
}

#[derive(Parser, Debug)]
#[command(
    name = "cullbench",
    version,
    about = "Reproduce and extend the per-triangle culling paper: render, time, compare"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render one mesh in the default (or a given) scene with one culling mode; print time and counters.
    Render(RenderArgs),
    /// Mesh statistics: the paper's properties (triangles, longest_side_avg, neighbors_avg) and more.
    Stats(StatsArgs),
    /// Regenerate the stand-in meshes (byte for byte) with their README and manifest.
    Meshgen(MeshgenArgs),
    /// Run an experiment file: sweep meshes x modes, time, count, diff, write tables and a report.
    Run(RunArgs),
    /// Run the paper's Tables 1 and 2 (experiments/table1.toml, table2.toml) into results/latest/.
    Reproduce(ReproduceArgs),
    /// Merge the run folders of shards into one.
    Merge(MergeArgs),
    /// Rewrite a run folder's tables, claims, plots and REPORT.md from its summary.csv and manifest.
    Report(ReportArgs),
    /// Compare two run folders cell by cell: counters, images, speedup ratios.
    Compare(CompareArgs),
    /// Print the version and the commit this binary was built from (`--json` for scripts).
    Version(VersionArgs),
    /// Regression tracking over commits: run an experiment at each commit, a dashboard, bisect.
    #[command(subcommand)]
    History(HistoryCommand),
    /// Two builds (commits, refs or binaries) in alternating fresh-process rounds on experiments:
    /// the paired change of every cell's time or instruction count, with verdicts.
    Ab(AbArgs),
}

#[derive(Subcommand, Debug)]
pub enum HistoryCommand {
    /// Build each commit in its own worktree and run the current checkout's experiment files with
    /// its binary; keep the run folders in the store (skips stored commits, resumes interrupted ones).
    Run(HistoryRunArgs),
    /// Write the dashboard (SITE/index.html, self-contained) and SITE/history.csv from a store.
    Report(HistoryReportArgs),
    /// Find the first commit where one cell's ratio (or time) changed, re-measuring where unsure.
    Bisect(HistoryBisectArgs),
    /// Run an `ab` (paired, time) of the two measured commits around every change point the
    /// fit finds in the store and is not yet checked; `report` lists only the confirmed ones.
    Confirm(HistoryConfirmArgs),
    /// One task of a `history run` on an engine (used by the generated task script).
    #[command(hide = true)]
    Task(HistoryTaskArgs),
}

#[derive(clap::Args, Debug)]
pub struct EngineArgs {
    /// Where the tasks run: local (here, one after another), parallel (GNU parallel) or slurm
    /// (a Slurm job array, `sbatch --wait`).
    #[arg(long, default_value = "local")]
    pub engine: String,
    /// Tasks at once on parallel or slurm (tasks that share a machine disturb each other's times).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
}

#[derive(clap::Args, Debug)]
pub struct HistoryRunArgs {
    /// Experiment files (of the current checkout), each run with every commit's binary.
    #[arg(required = true)]
    pub experiments: Vec<PathBuf>,
    /// A range (`A..B`) or revisions separated by commas.
    #[arg(long)]
    pub commits: String,
    /// The store folder.
    #[arg(long)]
    pub store: PathBuf,
    /// Run the experiments with --quick.
    #[arg(long)]
    pub quick: bool,
    /// Rounds: each round runs every experiment once with every measured commit's binary, the
    /// commits in a shuffled order of their own per round (so a drift of the machine does not
    /// line up with the history); a commit's value is the mean over its rounds. Rounds already
    /// stored are kept, so a later run with more rounds adds to them.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u16).range(1..=100))]
    pub rounds: u16,
    /// time (the timed rounds), instructions (one counted run of each measured commit: each
    /// cell's render under callgrind, one thread; valgrind must be installed), or both.
    #[arg(long, default_value = "time", value_parser = ["time", "instructions", "both"])]
    pub metric: String,
    /// The cargo target folder the builds share (default STORE/.build/target). Each build
    /// removes the two local crates' artefacts first, so another checkout's target folder only
    /// lends its dependencies.
    #[arg(long)]
    pub target_dir: Option<PathBuf>,
    /// A binary already built of one of the commits (release profile, default features, from a
    /// clean tree), used for the commit it names (`cullbench version --json`) instead of
    /// building that commit; repeatable. One that names none of the commits is refused.
    #[arg(long = "binary", value_name = "BIN")]
    pub binaries: Vec<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
}

#[derive(clap::Args, Debug)]
pub struct HistoryConfirmArgs {
    /// The experiment files whose change points are confirmed (the ones `history run` ran).
    #[arg(required = true)]
    pub experiments: Vec<PathBuf>,
    /// The store folder.
    #[arg(long)]
    pub store: PathBuf,
    /// The equivalence margin of each ab (0.02: 2 %).
    #[arg(long, default_value_t = 0.02, value_parser = probability)]
    pub margin: f64,
    /// Each ab adds rounds until every cell's 95 % interval is within plus or minus this.
    #[arg(long, default_value_t = 0.01, value_parser = probability)]
    pub precision: f64,
    #[arg(long, default_value_t = 6)]
    pub min_rounds: usize,
    #[arg(long, default_value_t = 30)]
    pub max_rounds: usize,
    /// The time each ab's rounds may take, seconds (past --min-rounds).
    #[arg(long, default_value_t = 300.0, value_parser = seconds)]
    pub budget_s: f64,
}

#[derive(clap::Args, Debug)]
pub struct HistoryTaskArgs {
    #[arg(long)]
    pub store: PathBuf,
    #[arg(long)]
    pub plan: PathBuf,
    #[arg(long)]
    pub index: usize,
}

#[derive(clap::Args, Debug)]
pub struct HistoryReportArgs {
    /// The store folder.
    #[arg(long)]
    pub store: PathBuf,
    /// Where the site goes (index.html, history.csv).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct HistoryBisectArgs {
    /// The experiment file (of the current checkout).
    pub experiment: PathBuf,
    /// A commit where the cell is as it used to be.
    #[arg(long)]
    pub good: String,
    /// A later commit where it changed.
    #[arg(long)]
    pub bad: String,
    /// The cell: MESH/MODE, as in summary.csv (`mesh-11002/distance-simd`).
    #[arg(long)]
    pub cell: String,
    /// ratio (the cell's time over its reference's, in the same run), time, or instructions (the
    /// cell's render counted under Valgrind's callgrind, one thread: deterministic, one run a
    /// commit; valgrind must be installed).
    #[arg(long, default_value = "ratio")]
    pub metric: String,
    /// The store folder (builds and runs are kept and reused).
    #[arg(long)]
    pub store: PathBuf,
    /// Stop when the posterior probability of the answer reaches this.
    #[arg(long, default_value_t = 0.95, value_parser = probability)]
    pub confidence: f64,
    /// At most this many paired rounds (good, commit, bad: a fresh process each) per decision;
    /// a timed decision takes at least 3, a count one.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u16).range(3..=1000))]
    pub max_rounds: u16,
}

#[derive(clap::Args, Debug)]
pub struct VersionArgs {
    /// One JSON object: version, commit, dirty, tracer_commit, tracer_dirty, rustc, profile.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    pub baseline: PathBuf,
    pub new: PathBuf,
    /// The smallest relative change of a cell's time that counts as slower or faster (default
    /// 0.03: 3 %; with --metric instructions 0.001); the change must also be significant
    /// (docs/comparing-runs.md).
    #[arg(long, alias = "time-tolerance", value_parser = effect)]
    pub min_effect: Option<f64>,
    /// time (the raw samples, as above) or instructions (the runs' `instructions` columns, from
    /// `run --metric instructions`: a count is deterministic, so a change beyond the minimum
    /// effect, default 0.1 %, is slower or faster, and within it the same).
    #[arg(long, default_value = "time")]
    pub metric: String,
    /// Judge counters and images only; every cell's time then reads "not judged".
    #[arg(long)]
    pub no_timing: bool,
    /// Exit 1 when any cell's time was not judged (another machine, --no-timing, too few rounds).
    #[arg(long)]
    pub require_judged: bool,
    /// md, csv or json.
    #[arg(long, default_value = "md")]
    pub format: String,
}

#[derive(clap::Args, Debug)]
pub struct AbArgs {
    /// The baseline build: a commit or ref of this checkout (built through --store), or a binary.
    #[arg(long)]
    pub base: String,
    /// The build compared with it, as --base.
    #[arg(long)]
    pub head: String,
    /// Experiment files, run by both builds.
    #[arg(required = true)]
    pub experiments: Vec<PathBuf>,
    /// time (each cell's render time, paired by round) or instructions (each cell's render
    /// counted by Valgrind's callgrind: the work done, not the time; valgrind must be installed).
    #[arg(long, default_value = "time")]
    pub metric: String,
    /// The history store that builds and keeps the commits' binaries (needed for a commit).
    #[arg(long)]
    pub store: Option<PathBuf>,
    #[arg(long, default_value = "md")]
    pub format: String,
    /// Where the rounds' run folders and ab.md, ab.csv, ab.json go.
    #[arg(long, default_value = "results/latest/ab")]
    pub out: PathBuf,
    /// The equivalence margin: a change within it is "same" (default 0.02 for time, 0.001 for
    /// instructions).
    #[arg(long, value_parser = probability)]
    pub margin: Option<f64>,
    /// Rounds are added until every cell's 95 % interval is within plus or minus this (0.01: 1 %).
    #[arg(long, default_value_t = 0.01, value_parser = probability)]
    pub precision: f64,
    /// The fewest rounds (default 6 for time, 2 for instructions).
    #[arg(long)]
    pub min_rounds: Option<usize>,
    #[arg(long, default_value_t = 30)]
    pub max_rounds: usize,
    /// The time the rounds may take, seconds (rounds stop when it is spent, past --min-rounds).
    #[arg(long, default_value_t = 900.0, value_parser = seconds)]
    pub budget_s: f64,
    /// Each experiment at the image size of its `[quick]` section (or 64x48): for a count under
    /// Valgrind, which runs a render about 50 times slower than the machine.
    #[arg(long)]
    pub quick: bool,
}

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// A run folder (summary.csv + manifest.toml), or a reproduce folder (one such folder per experiment).
    pub dir: PathBuf,
    /// Remake the renders, difference and test heatmaps the folder lacks (a committed copy keeps
    /// none): every cell rendered again, its counters checked against summary.csv. Run from the
    /// folder the run ran in (the manifest names the experiment file relative to it).
    #[arg(long)]
    pub renders: bool,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The experiment file (TOML).
    pub file: PathBuf,
    /// Output folder (default results/latest/<experiment name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep the finished cells in the output folder and run only the missing ones.
    #[arg(long, conflicts_with = "overwrite")]
    pub resume: bool,
    /// Write into an output folder that holds another run (its files are overwritten).
    #[arg(long)]
    pub overwrite: bool,
    /// Smaller images and fewer repetitions (the file's [quick] section, or 64x48, 2 repetitions, no warm-up).
    #[arg(long)]
    pub quick: bool,
    /// Run every N-th mesh, starting with the K-th (all modes of a mesh stay on one machine).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Split the run into N shards (by mesh), one task each on --engine, then merge them into
    /// --out (the shards' folders go to OUT.shards/ and are removed after the merge).
    #[arg(long, value_name = "N", conflicts_with_all = ["shard", "resume", "overwrite", "baseline"])]
    pub shards: Option<usize>,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// After the run, compare it with this run folder (as `cullbench compare`).
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// With --baseline: judge counters and images only (as `compare --no-timing`).
    #[arg(long, requires = "baseline")]
    pub no_timing: bool,
    /// time, or instructions: after the timed run, each cell's render is counted once by
    /// Valgrind's callgrind (one thread; valgrind must be installed) into summary.csv's
    /// `instructions` column, and --baseline compares those counts.
    #[arg(long, default_value = "time", conflicts_with_all = ["shard"])]
    pub metric: String,
}

#[derive(clap::Args, Debug)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Smaller images and fewer repetitions (under a minute).
    #[arg(long)]
    pub quick: bool,
    /// Keep finished cells from an interrupted reproduce.
    #[arg(long, conflicts_with = "overwrite")]
    pub resume: bool,
    /// Write into output folders that hold another run (their files are overwritten).
    #[arg(long)]
    pub overwrite: bool,
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Run folders of the shards.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged folder goes.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct StatsArgs {
    /// OBJ files or generated specs (`generated:sphere:N`).
    #[arg(required = true)]
    pub files: Vec<String>,
    /// Print one JSON array of objects instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct MeshgenArgs {
    /// Output folder.
    #[arg(long, default_value = "meshes")]
    pub out: PathBuf,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeArg {
    None,
    Angle,
    Distance,
    /// Ours: each triangle's tight bounding sphere against the ray (conservative).
    Sphere,
    /// A binned-SAH BVH over the mesh (conservative).
    Bvh,
    /// Embree 3 (a build with `--features embree`).
    Embree,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelArg {
    Scalar,
    Simd,
    /// The SIMD kernel with fused multiply-adds and a division-free Möller–Trumbore (faster; not
    /// bit-identical with the scalar kernel)
    Fma,
    /// The fma kernel with the distance comparison in a shared-point form for primary and shadow
    /// rays (one dot product per triangle; a different computation from the paper's and the C loop's)
    Eye,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimdIsaArg {
    Auto,
    Avx2,
    Avx512,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriangleTestArg {
    /// Möller–Trumbore (the paper's; default).
    Mt,
    /// Woop, Benthin and Wald 2013.
    Watertight,
    /// The textbook test of the paper's time: the plane, then three edge tests.
    Geometric,
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleFormArg {
    /// The paper's: normalise, dot product, acos, compare degrees.
    Acos,
    /// Sqrt-free: dot product against cos(angle) times the lengths, squared with the sign checked.
    Cosine,
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The mesh: an OBJ file or a generated spec (`generated:sphere:N`).
    #[arg(long)]
    pub mesh: String,
    /// Culling mode.
    #[arg(long, value_enum, default_value = "none")]
    pub mode: ModeArg,
    /// Threshold of the angle comparison, in degrees, in (0, 180].
    #[arg(long, default_value_t = 30.0)]
    pub angle_deg: f32,
    /// How the angle comparison is computed.
    #[arg(long, value_enum, default_value = "acos")]
    pub angle_form: AngleFormArg,
    /// Brute-force kernel: one triangle at a time, or 8 (AVX2) or 16 (AVX-512) per step.
    #[arg(long, value_enum, default_value = "scalar")]
    pub kernel: KernelArg,
    /// Instruction set of the simd kernel (auto: AVX-512 where the CPU has it, else AVX2).
    #[arg(long, value_enum, default_value = "auto")]
    pub simd_isa: SimdIsaArg,
    /// Full ray/triangle test: Möller–Trumbore (the paper's) or watertight (Woop et al. 2013).
    #[arg(long, value_enum, default_value = "mt")]
    pub triangle_test: TriangleTestArg,
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    #[arg(long, default_value_t = 240)]
    pub height: u32,
    /// Worker threads (0 = every core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Scene file (TOML) applied over the default scene.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Where to write the PNG.
    #[arg(long, default_value = "render.png")]
    pub out: PathBuf,
    /// Print exactly one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Skip the separate counting pass (no counters reported).
    #[arg(long)]
    pub no_counters: bool,
}

/// Parses the command line; on error or `--help` prints clap's message and returns the exit code
/// (2 for a bad option, 0 for help/version).
pub fn parse() -> Result<Cli, ExitCode> {
    Cli::try_parse().map_err(|e| {
        let code = if e.use_stderr() { 2 } else { 0 };
        let _ = e.print();
        ExitCode::from(code)
    })
}

impl From<KernelArg> for Kernel {
    fn from(k: KernelArg) -> Kernel {
        match k {
            KernelArg::Scalar => Kernel::Scalar,
            KernelArg::Simd => Kernel::Simd,
            KernelArg::Fma => Kernel::Fma,
            KernelArg::Eye => Kernel::Eye,
        }
    }
}

impl From<TriangleTestArg> for TriangleTest {
    fn from(t: TriangleTestArg) -> TriangleTest {
        match t {
            TriangleTestArg::Mt => TriangleTest::MollerTrumbore,
            TriangleTestArg::Watertight => TriangleTest::Watertight,
            TriangleTestArg::Geometric => TriangleTest::Geometric,
        }
    }
}

impl From<AngleFormArg> for AngleForm {
    fn from(f: AngleFormArg) -> AngleForm {
        match f {
            AngleFormArg::Acos => AngleForm::Acos,
            AngleFormArg::Cosine => AngleForm::Cosine,
        }
    }
}

/// `auto` is no forced instruction set.
impl From<SimdIsaArg> for Option<SimdIsa> {
    fn from(i: SimdIsaArg) -> Option<SimdIsa> {
        match i {
            SimdIsaArg::Auto => None,
            SimdIsaArg::Avx2 => Some(SimdIsa::Avx2),
            SimdIsaArg::Avx512 => Some(SimdIsa::Avx512),
        }
    }
}
