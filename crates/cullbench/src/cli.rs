//! Argument parsing (clap) and dispatch to the commands.

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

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

pub fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Render(a) => crate::render_cmd::run(&a),
        Command::Stats(a) => crate::mesh_cmds::stats(&a),
        Command::Meshgen(a) => crate::mesh_cmds::meshgen(&a),
    }
}
