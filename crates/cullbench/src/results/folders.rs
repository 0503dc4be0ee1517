//! Run folders on disk: CSV I/O, what counts as a run folder, and the cells a folder holds.

use super::atomic::write_atomic;
use super::input::{MAX_TABLE_BYTES, read_input};
use super::manifest::Manifest;
use super::rows::{RawRow, SummaryRow};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The experiments `reproduce` runs, in the paper's table order (also the order of the
/// sub-folders of a reproduce folder).
pub const PAPER_EXPERIMENTS: [&str; 2] = ["table1.toml", "table2.toml"];

/// Reads a CSV of rows (a regular file of at most [`MAX_TABLE_BYTES`]).
pub fn read_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    let bytes = read_input(path, "table", MAX_TABLE_BYTES)?;
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    r.deserialize().collect::<Result<Vec<T>, _>>().with_context(|| format!("{}: malformed CSV", path.display()))
}

/// A run folder's `summary.csv`, every row checked ([`SummaryRow::check`]).
pub fn read_summary(dir: &Path) -> Result<Vec<SummaryRow>> {
    let path = dir.join("summary.csv");
    let rows: Vec<SummaryRow> = read_csv(&path)?;
    for (i, r) in rows.iter().enumerate() {
        r.check().map_err(|e| anyhow::anyhow!("{}: row {}: {e}", path.display(), i + 2))?;
    }
    Ok(rows)
}

/// A run folder's `raw.csv` (absent: none), every row checked.
pub fn read_raw(dir: &Path) -> Result<Vec<RawRow>> {
    let path = dir.join("raw.csv");
    if !path.exists() {
        return Ok(Vec::new());
    }
    let rows: Vec<RawRow> = read_csv(&path)?;
    for (i, r) in rows.iter().enumerate() {
        r.check().map_err(|e| anyhow::anyhow!("{}: row {}: {e}", path.display(), i + 2))?;
    }
    Ok(rows)
}

/// [`read_summary`] of a run folder that must hold cells of a finished run: refused with a
/// message when its summary has no cells, or its manifest no finish time (an interrupted run).
pub fn read_finished(dir: &Path) -> Result<Vec<SummaryRow>> {
    let m = Manifest::read(dir)?;
    let rows = read_summary(dir)?;
    if rows.is_empty() {
        bail!(
            "{}: summary.csv holds no cells (the run stopped before its first mesh finished); run it again, or \
             finish it with `cullbench run --resume`",
            dir.display()
        );
    }
    if m.finished.is_empty() {
        bail!(
            "{}: the run did not finish (its manifest has no finish time); finish it with `cullbench run --resume`",
            dir.display()
        );
    }
    Ok(rows)
}

pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    write_atomic(path, &bytes)
}

/// A run folder: a `manifest.toml` and a `summary.csv`.
pub fn is_run_folder(p: &Path) -> bool {
    p.join("manifest.toml").is_file() && p.join("summary.csv").is_file()
}

/// The run folders in `dir`: `dir` itself when it is one, else its sub-folders that are (a
/// reproduce folder), the paper's experiments first.
pub fn run_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    if is_run_folder(dir) {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot read", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_run_folder(p))
        .collect();
    if subs.is_empty() {
        bail!("{}: no manifest.toml and summary.csv here or in a sub-folder: not a run folder", dir.display());
    }
    subs.sort_by_key(|p| {
        let n = p.file_name().and_then(|s| s.to_str()).unwrap_or("").to_string();
        (PAPER_EXPERIMENTS.iter().position(|e| e.trim_end_matches(".toml") == n).unwrap_or(usize::MAX), n)
    });
    Ok(subs)
}

/// Every cell of a run or reproduce folder of finished runs ([`read_finished`]), with the run
/// folder its image paths are relative to.
pub fn load_cells(dir: &Path) -> Result<Vec<(SummaryRow, PathBuf)>> {
    let mut out = Vec::new();
    for s in run_folders(dir)? {
        out.extend(read_finished(&s)?.into_iter().map(|r| (r, s.clone())));
    }
    Ok(out)
}
