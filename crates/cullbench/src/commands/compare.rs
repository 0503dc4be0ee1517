//! `cullbench compare BASELINE NEW`: two run folders cell by cell (see `analysis::compare`).
//!
//! Exit code: 0 nothing regressed; 1 a counter or an image changed, a ratio regressed, or a
//! baseline cell is missing from the new run; 2 error.

use crate::analysis::compare::compare_dirs;
use crate::report::compare::markdown;
use anyhow::{Result, bail};
use std::path::Path;
use std::process::ExitCode;

/// `tol = f64::INFINITY` judges counters and images only (`--no-timing`).
pub fn run(base: &Path, new: &Path, tol: f64, format: &str) -> Result<ExitCode> {
    if !(tol >= 0.0) {
        bail!("--time-tolerance {tol}: must be 0 or more");
    }
    let (rows, bad) = compare_dirs(base, new, tol)?;
    match format {
        "md" => print!("{}", markdown(&rows, base, new, tol)),
        "csv" => {
            let mut w = csv::Writer::from_writer(std::io::stdout());
            for r in &rows {
                w.serialize(r)?;
            }
            w.flush()?;
        }
        other => bail!("--format {other}: md or csv"),
    }
    Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
