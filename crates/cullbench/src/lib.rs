//! The runner behind the `cullbench` command: experiments, sweeps, timing, diffs, tables, plots
//! and reports. It is a library so that the fuzz targets (fuzz/) and the binary share one parser;
//! the binary (`main.rs`) is only `cli::parse` and `cli::dispatch`. The runner never intersects
//! rays: that is the `tracer` crate's job.

pub mod cli;
pub mod compare;
pub mod diff;
pub mod experiment;
pub mod manifest;
pub mod mesh_cmds;
pub mod meshgen;
pub mod outputs;
pub mod paper;
pub mod plots;
pub mod render_cmd;
pub mod run_cmd;
pub mod runner;
pub mod scene_file;
pub mod source;
pub mod stats;
pub mod stats_math;
