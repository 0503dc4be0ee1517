//! `cullbench compare BASELINE NEW`: two run folders cell by cell (see `analysis::compare`).
//!
//! Exit code: 0 nothing changed in the work and nothing is slower; 1 a counter or an image
//! changed, a cell or an experiment's shared change is slower beyond the minimum effect, a
//! baseline cell is missing from the new run, or (with `--require-judged`) a cell's time was not judged; 2 error.

use crate::analysis::compare::{Options, compare_dirs_report};
use crate::report::compare::{csv, json, markdown};
use anyhow::{Result, bail};
use std::path::Path;
use std::process::ExitCode;

/// What `compare` is asked.
pub struct Ask<'a> {
    pub options: Options,
    pub format: &'a str,
    pub require_judged: bool,
}

/// With `--format json` an error is JSON too (`commands::dispatch`).
pub fn run(base: &Path, new: &Path, ask: &Ask) -> Result<ExitCode> {
    let m = ask.options.min_effect;
    if !(0.0..10.0).contains(&m) {
        bail!("--min-effect {m}: must be in [0, 10) (0.025: 2.5 %)");
    }
    if !["md", "csv", "json"].contains(&ask.format) {
        bail!("--format {:?}: md, csv or json", crate::results::escape::excerpt(ask.format, 20));
    }
    // Both sides are read under shared locks: a folder that a run is writing is refused.
    let mut _readers = Vec::new();
    for d in [base, new] {
        for f in crate::results::folders::run_folders(d)? {
            _readers.push(crate::results::lock::lock_shared(&f)?);
        }
    }
    let r = compare_dirs_report(base, new, &ask.options)?;
    match ask.format {
        "md" => print!("{}", markdown(&r, base, new)),
        "json" => println!("{}", crate::results::escape::json(&json(&r, base, new))),
        _ => {
            // To stdout, a terminal as much as a file: formulas quoted and control characters
            // shown (`\u{1b}`), as every other output does.
            let bytes = crate::results::folders::escape_csv(&csv(&r)?)?;
            use std::io::Write as _;
            std::io::stdout()
                .write_all(crate::results::escape::terminal(&String::from_utf8_lossy(&bytes)).as_bytes())?;
            // A CSV holds rows only: its notes (different experiments, cells one side lacks)
            // go to stderr, as Markdown and JSON carry them in their text.
            for n in &r.notes {
                eprintln!("cullbench: note: {}", crate::results::escape::one_line(n));
            }
        }
    }
    for c in &r.shared {
        eprintln!("cullbench: shared change: {}", crate::results::escape::one_line(&c.describe()));
    }
    eprintln!("cullbench: {}", r.tally());
    if let Some(h) = r.rounds_hint() {
        eprintln!("cullbench: {}", crate::results::escape::one_line(&h));
    }
    let unjudged = ask.require_judged && r.rows.iter().any(|c| !c.judged());
    Ok(if r.bad || unjudged { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
