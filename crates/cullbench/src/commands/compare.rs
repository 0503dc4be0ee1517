//! `cullbench compare BASELINE NEW`: two run folders cell by cell (see `analysis::compare`).
//!
//! Exit code: 0 nothing regressed; 1 a counter or an image changed, a ratio regressed, or a
//! baseline cell is missing from the new run; 2 error.

use crate::analysis::compare::compare_dirs_report;
use crate::report::compare::{json, markdown};
use anyhow::{Result, bail};
use std::path::Path;
use std::process::ExitCode;

/// `tol = f64::INFINITY` judges counters and images only (`--no-timing`).
pub fn run(base: &Path, new: &Path, tol: f64, format: &str) -> Result<ExitCode> {
    if !(tol >= 0.0) {
        bail!("--time-tolerance {tol}: must be 0 or more");
    }
    if !["md", "csv", "json"].contains(&format) {
        bail!("--format {format}: md, csv or json");
    }
    let r = compare_dirs_report(base, new, tol)?;
    match format {
        "md" => print!("{}", markdown(&r, base, new, tol)),
        "json" => println!("{}", serde_json::to_string_pretty(&json(&r, base, new, tol))?),
        _ => {
            let mut w = csv::Writer::from_writer(std::io::stdout());
            for row in &r.rows {
                w.serialize(row)?;
            }
            w.flush()?;
        }
    }
    Ok(if r.bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
