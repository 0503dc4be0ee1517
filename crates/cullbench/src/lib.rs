//! The runner behind the `cullbench` command: experiments, sweeps, timing, diffs, tables, plots
//! and reports. It is a library so that the fuzz targets (fuzz/) and the binary share one parser;
//! the binary (`main.rs`) is only `cli::parse` and `commands::dispatch`. The runner never
//! intersects rays: that is the `tracer` crate's job.
//!
//! Layers, each using only those below it (checked by `tests/layers.rs`):
//!
//! ```text
//! cli, commands          what the user typed; one file per subcommand
//! run, report            measurement (never writes Markdown); tables, claims, plots, REPORT.md
//! config, analysis       experiment and scene files; timing statistics, image diff, compare
//! mesh                   mesh sources, the stand-in generator, mesh properties
//! results                row types, CSV and manifest I/O, labels, atomic writes
//! tracer                 (the other crate)
//! ```

pub mod analysis;
pub mod cli;
pub mod commands;
pub mod config;
pub mod history;
pub mod mesh;
pub mod report;
pub mod results;
pub mod run;
