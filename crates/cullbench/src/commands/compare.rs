//! `cullbench compare BASELINE NEW`: two run folders cell by cell (see `analysis::compare`).
//!
//! Exit code: 0 nothing regressed; 1 a counter or an image changed, a ratio regressed, or a
//! baseline cell is missing from the new run; 2 error.

use crate::analysis::compare::compare_dirs_report;
use crate::report::compare::{json, markdown};
use anyhow::{Result, bail};
use std::path::Path;
use std::process::ExitCode;

/// `tol = f64::INFINITY` judges counters and images only (`--no-timing`). With `--format json`
/// an error is JSON too (`{"error": ...}` on stdout, beside the message on stderr), so a
/// script reading stdout never gets nothing.
pub fn run(base: &Path, new: &Path, tol: f64, format: &str) -> Result<ExitCode> {
    let r = compare(base, new, tol, format);
    if format == "json"
        && let Err(e) = &r
    {
        let msg = crate::results::escape::message(&format!("{e:#}"));
        println!("{}", crate::results::escape::json(&serde_json::json!({ "error": msg, "difference": null })));
    }
    r
}

fn compare(base: &Path, new: &Path, tol: f64, format: &str) -> Result<ExitCode> {
    if !(tol >= 0.0) {
        bail!("--time-tolerance {tol}: must be 0 or more");
    }
    if !["md", "csv", "json"].contains(&format) {
        bail!("--format {format}: md, csv or json");
    }
    // Both sides are read under shared locks: a folder that a run is writing is refused.
    let mut _readers = Vec::new();
    for d in [base, new] {
        for f in crate::results::folders::run_folders(d)? {
            _readers.push(crate::results::lock::lock_shared(&f)?);
        }
    }
    let r = compare_dirs_report(base, new, tol)?;
    match format {
        "md" => print!("{}", markdown(&r, base, new, tol)),
        "json" => println!("{}", crate::results::escape::json(&json(&r, base, new, tol))),
        _ => {
            let mut w = csv::Writer::from_writer(Vec::new());
            for row in &r.rows {
                w.serialize(row)?;
            }
            let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
            // To stdout, a terminal as much as a file: formulas quoted and control characters
            // shown (`\u{1b}`), as every other output does.
            let csv = crate::results::folders::escape_csv(&bytes)?;
            use std::io::Write as _;
            std::io::stdout().write_all(crate::results::escape::terminal(&String::from_utf8_lossy(&csv)).as_bytes())?;
        }
    }
    Ok(if r.bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
