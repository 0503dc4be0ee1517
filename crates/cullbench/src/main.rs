//! `cullbench`: the command line. Exit codes follow ripgrep: 0 ran and everything matched, 1 ran
//! but found a difference, 2 error (bad input, bad option, I/O).

use cullbench::cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = match cli::parse() {
        Ok(a) => a,
        Err(code) => return code,
    };
    match cullbench::commands::dispatch(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("cullbench: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
