//! `cullbench`: the command line. Exit codes follow ripgrep: 0 ran and everything matched, 1 ran
//! but found a difference, 2 error (bad input, bad option, I/O).

use cullbench::cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    // Children (shards, cargo, commits' runs) end with this process; this process ends when the
    // cullbench that started it through an engine is gone (run/child.rs).
    cullbench::run::child::install_signal_handlers();
    cullbench::run::child::watch_supervisor();
    let args = match cli::parse() {
        Ok(a) => a,
        Err(code) => return code,
    };
    match cullbench::commands::dispatch(args) {
        Ok(code) => code,
        Err(e) => {
            // The message quotes files, names and commit subjects: shown (never obeyed), and cut
            // where a file holds a 100 KB value.
            eprintln!("cullbench: error: {}", cullbench::results::escape::message(&format!("{e:#}")));
            ExitCode::from(2)
        }
    }
}
