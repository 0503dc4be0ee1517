//! `cullbench`: the command line. Exit codes follow ripgrep: 0 ran and everything matched, 1 ran
//! but found a difference, 2 error (bad input, bad option, I/O).

mod cli;
mod compare;
mod diff;
mod experiment;
mod manifest;
mod mesh_cmds;
mod meshgen;
mod outputs;
mod paper;
mod plots;
mod render_cmd;
mod run_cmd;
mod runner;
mod scene_file;
mod source;
mod stats;
mod stats_math;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args = match cli::parse() {
        Ok(a) => a,
        Err(code) => return code,
    };
    match cli::dispatch(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("cullbench: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
