//! `cullbench report`: rewrites the outputs of a run folder (or of a reproduce folder, whose
//! experiments are its sub-folders) from the CSVs and manifests, without timing anything; with
//! `--renders`, the images a committed copy lacks are drawn again first (`run::renders`).

use super::run::REPRODUCE_TITLE;
use crate::config::experiment::Experiment;
use crate::report::{self, Group};
use crate::results::folders::{read_finished, read_raw, run_folders};
use crate::results::lock::lock_exclusive;
use crate::results::{Manifest, SummaryRow};
use anyhow::{Result, bail};
use std::path::Path;
use std::process::ExitCode;

/// A finished run folder's manifest, rows and experiment description (empty if the file
/// moved); an unfinished run is refused, as `compare` refuses it ([`read_finished`]). Every
/// timing estimate of the rows, and the manifest's A/A control, is computed again from raw.csv
/// (`analysis::cells`): a folder made before the paired estimates gets them, its counters,
/// images and raw samples untouched. With `renders`, the images the folder lacks are drawn again
/// first ([`remake`]); the digests a row lacks are filled ([`fill_digests`]). summary.csv is
/// then written once (normalised, its fields escaped for spreadsheets, whether or not a value
/// changed).
fn load(s: &Path, renders: bool) -> Result<(Manifest, Vec<SummaryRow>, String)> {
    let mut m = Manifest::read(s)?;
    let mut rows = read_finished(s)?;
    let raw = read_raw(s)?;
    if !raw.is_empty() {
        crate::analysis::cells::refresh(&mut rows, &raw);
        if let Some(c) = crate::analysis::cells::aa_control(&raw, crate::analysis::cells::alpha_one(rows.len())) {
            m.aa_control = Some(c);
            m.write(s)?;
        }
    }
    if renders {
        remake(s, &m, &mut rows)?;
    } else {
        fill_digests(s, &mut rows);
    }
    crate::results::write_csv(&s.join("summary.csv"), &rows)?;
    // The manifest names the file; its description is used only when the file is still the one
    // that ran (same sha256), so a manifest cannot make report read some other file.
    let description = match &m.description {
        Some(d) => d.clone(),
        None => Experiment::load(Path::new(&m.experiment_file), m.quick)
            .ok()
            .filter(|e| e.file_sha256 == m.experiment_sha256)
            .map(|e| e.description)
            .unwrap_or_default(),
    };
    Ok((m, rows, description))
}

/// Each row's `image_sha256` that is empty (a run made before it), from its render where `dir`
/// has it (an unreadable image is left for `compare` to report). A copy of the folder without
/// its renders then still compares images.
fn fill_digests(dir: &Path, rows: &mut [SummaryRow]) {
    for r in rows.iter_mut().filter(|r| r.image_sha256.is_empty()) {
        if let Some(h) = crate::analysis::image_diff::png_digest(dir, &r.image) {
            r.image_sha256 = h;
        }
    }
}

/// `--renders`: the images `dir` lacks, drawn again (`run::renders`), and their digests recorded
/// only when this binary is the run's build by its own account (same commit for both crates, as
/// dirty or clean as the run's): a build whose shading changed but not its counters would
/// otherwise record its own images' digests as the run's.
fn remake(dir: &Path, m: &Manifest, rows: &mut [SummaryRow]) -> Result<()> {
    // The run's own images first, before any is drawn again.
    fill_digests(dir, rows);
    let n = crate::run::renders::remake(dir, m, rows)?;
    if n > 0 {
        let shown = crate::results::escape::one_line(&dir.display().to_string()).into_owned();
        eprintln!("cullbench: {shown}: drew {n} cells");
        let b = crate::results::build::BuildInfo::this();
        if b.commit == m.commit && b.tracer_commit == m.commit && b.any_dirty() == m.dirty {
            fill_digests(dir, rows);
        } else {
            eprintln!(
                "cullbench: {shown}: the renders were drawn by another build ({}) than the run's ({}): their \
                 digests are not recorded (compare diffs their pixels where they are kept)",
                b.describe(),
                crate::results::escape::one_line(&crate::results::escape::excerpt(&m.commit, 40))
            );
        }
    }
    Ok(())
}

/// Rewrites the report of `dir`, holding its lock (and each run folder's of a reproduce folder:
/// their summaries are rewritten too).
pub fn run(dir: &Path, renders: bool) -> Result<ExitCode> {
    if !dir.is_dir() {
        bail!("{}: not a folder", dir.display());
    }
    crate::results::atomic::check_output_folders(dir)?;
    if dir.join(crate::results::manifest::FILE).is_file() {
        let _lock = lock_exclusive(dir)?;
        let (m, rows, description) = load(dir, renders)?;
        report::write_experiment_outputs(dir, &m.experiment, &description, &rows, &m)?;
        eprintln!(
            "cullbench: rewrote {}",
            crate::results::escape::terminal(&dir.join("REPORT.md").display().to_string())
        );
        return Ok(ExitCode::SUCCESS);
    }
    let mut data = Vec::new();
    let subs = run_folders(dir)?;
    let _lock = lock_exclusive(dir)?;
    let mut _readers = Vec::new();
    for s in subs {
        _readers.push(lock_exclusive(&s)?);
        let (m, rows, description) = load(&s, renders)?;
        let prefix = format!("{}/", s.file_name().and_then(|x| x.to_str()).unwrap_or(""));
        data.push((m, rows, description, prefix));
    }
    let groups: Vec<Group> = data
        .iter()
        .map(|(m, rows, d, p)| Group { name: &m.experiment, description: d, rows, prefix: p.clone() })
        .collect();
    let manifests: Vec<Manifest> = data.iter().map(|d| d.0.clone()).collect();
    report::write_outputs(dir, REPRODUCE_TITLE, &groups, &manifests)?;
    eprintln!("cullbench: rewrote {}", crate::results::escape::terminal(&dir.join("REPORT.md").display().to_string()));
    Ok(ExitCode::SUCCESS)
}
