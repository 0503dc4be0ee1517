//! `cullbench report`: rewrites the outputs of a run folder (or of a reproduce folder, whose
//! experiments are its sub-folders) from the CSVs and manifests, without running anything.

use super::run::REPRODUCE_TITLE;
use crate::config::experiment::Experiment;
use crate::report::{self, Group};
use crate::results::folders::{read_summary, run_folders};
use crate::results::{Manifest, SummaryRow};
use anyhow::{Result, bail};
use std::path::Path;
use std::process::ExitCode;

/// A run folder's manifest, rows and experiment description (empty if the file moved).
fn load(s: &Path) -> Result<(Manifest, Vec<SummaryRow>, String)> {
    let m = Manifest::read(s)?;
    let rows = read_summary(s)?;
    if rows.is_empty() {
        bail!(
            "{}: summary.csv holds no cells (the run stopped before its first mesh finished): nothing to report",
            s.display()
        );
    }
    let description =
        Experiment::load(Path::new(&m.experiment_file), m.quick).map(|e| e.description).unwrap_or_default();
    Ok((m, rows, description))
}

pub fn run(dir: &Path) -> Result<ExitCode> {
    if dir.join(crate::results::manifest::FILE).is_file() {
        let (m, rows, description) = load(dir)?;
        report::write_experiment_outputs(dir, &m.experiment, &description, &rows, &m)?;
        eprintln!("cullbench: rewrote {}", dir.join("REPORT.md").display());
        return Ok(ExitCode::SUCCESS);
    }
    let mut data = Vec::new();
    for s in run_folders(dir)? {
        let (m, rows, description) = load(&s)?;
        let prefix = format!("{}/", s.file_name().and_then(|x| x.to_str()).unwrap_or(""));
        data.push((m, rows, description, prefix));
    }
    let groups: Vec<Group> = data
        .iter()
        .map(|(m, rows, d, p)| Group { name: &m.experiment, description: d, rows, prefix: p.clone() })
        .collect();
    let manifests: Vec<Manifest> = data.iter().map(|d| d.0.clone()).collect();
    report::write_outputs(dir, REPRODUCE_TITLE, &groups, &manifests)?;
    eprintln!("cullbench: rewrote {}", dir.join("REPORT.md").display());
    Ok(ExitCode::SUCCESS)
}
