//! Run folders on disk: CSV I/O, what counts as a run folder, and the cells a folder holds.

use super::atomic::write_atomic;
use super::escape::{csv_in, csv_out};
use super::input::{MAX_TABLE_BYTES, read_in_folder, read_input};
use super::manifest::Manifest;
use super::rows::{RawRow, SummaryRow};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The experiments `reproduce` runs, in the paper's table order (also the order of the
/// sub-folders of a reproduce folder).
pub const PAPER_EXPERIMENTS: [&str; 2] = ["table1.toml", "table2.toml"];

/// Reads a CSV of rows (a regular file of at most [`MAX_TABLE_BYTES`]), every field as
/// [`write_csv`] wrote it (`results::escape::csv_in`).
pub fn read_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    parse_csv(path, &read_input(path, "table", MAX_TABLE_BYTES)?)
}

/// A CSV file of a run folder (`summary.csv`), read without following links (`read_in_folder`).
pub fn read_folder_csv<T: for<'de> Deserialize<'de>>(dir: &Path, name: &str) -> Result<Vec<T>> {
    parse_csv(&dir.join(name), &read_in_folder(dir, name, "table", MAX_TABLE_BYTES)?)
}

/// The header and records of CSV `bytes`, each field unescaped ([`csv_in`]).
pub fn csv_records(path: &Path, bytes: &[u8]) -> Result<(csv::StringRecord, Vec<csv::StringRecord>)> {
    let mut r = csv::Reader::from_reader(bytes);
    let headers = r.headers().with_context(|| format!("{}: malformed CSV", path.display()))?.clone();
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.with_context(|| format!("{}: malformed CSV", path.display()))?;
        out.push(rec.iter().map(csv_in).collect());
    }
    Ok((headers, out))
}

fn parse_csv<T: for<'de> Deserialize<'de>>(path: &Path, bytes: &[u8]) -> Result<Vec<T>> {
    let (headers, records) = csv_records(path, bytes)?;
    records
        .iter()
        .enumerate()
        .map(|(i, rec)| {
            rec.deserialize(Some(&headers)).with_context(|| format!("{}: row {}: malformed CSV", path.display(), i + 2))
        })
        .collect()
}

/// A run folder's `summary.csv`, every row checked ([`SummaryRow::check`]).
pub fn read_summary(dir: &Path) -> Result<Vec<SummaryRow>> {
    let path = dir.join("summary.csv");
    let rows: Vec<SummaryRow> = read_folder_csv(dir, "summary.csv")?;
    if rows.len() > super::limits::MAX_RUN_CELLS {
        bail!(
            "{}: {} cells, over the limit of {} a run may hold",
            path.display(),
            rows.len(),
            super::limits::MAX_RUN_CELLS
        );
    }
    let mut seen: std::collections::HashMap<(&str, &str), usize> = std::collections::HashMap::new();
    for (i, r) in rows.iter().enumerate() {
        r.check().map_err(|e| anyhow::anyhow!("{}: row {}: {e}", path.display(), i + 2))?;
        if let Some(first) = seen.insert((r.mesh.as_str(), r.mode.as_str()), i + 2) {
            bail!(
                "{}: row {}: cell {} / {} appears twice (also row {first}); a run holds each cell once",
                path.display(),
                i + 2,
                super::escape::excerpt(&r.mesh, 80),
                super::escape::excerpt(&r.mode, 80)
            );
        }
    }
    Ok(rows)
}

/// A run folder's `raw.csv` (absent: none), every row checked.
pub fn read_raw(dir: &Path) -> Result<Vec<RawRow>> {
    let path = dir.join("raw.csv");
    if std::fs::symlink_metadata(&path).is_err() {
        return Ok(Vec::new());
    }
    let rows: Vec<RawRow> = read_folder_csv(dir, "raw.csv")?;
    for (i, r) in rows.iter().enumerate() {
        r.check().map_err(|e| anyhow::anyhow!("{}: row {}: {e}", path.display(), i + 2))?;
    }
    Ok(rows)
}

/// Refuses a run folder whose rows name an image that is a symbolic link, a hard link (a file
/// with another name) or not a regular file: a shared folder's `images/x.png` linked to a
/// private file would be inlined into REPORT.html or copied by merge. A missing image is left to
/// the reader (it shows as missing); what an image holds is checked where it is read
/// (`input::read_image_bytes`).
pub fn check_cell_files(dir: &Path, rows: &[SummaryRow]) -> Result<()> {
    for r in rows {
        for img in [&r.image, &r.diff_image, &r.tests_image].into_iter().filter(|i| !i.is_empty()) {
            super::input::check_no_links(dir, Path::new(img))?;
            let p = dir.join(img);
            match std::fs::symlink_metadata(&p) {
                Ok(m) if m.file_type().is_symlink() => {
                    bail!("{}: is a symbolic link; files in a run folder are read without following links", p.display())
                }
                Ok(m) if !m.is_file() => bail!("{}: is not a regular file", p.display()),
                Ok(m) => super::input::refuse_other_names(&p, &m)?,
                _ => {}
            }
        }
    }
    Ok(())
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
    check_cell_files(dir, &rows)?;
    Ok(rows)
}

/// Writes rows as CSV, every field that a spreadsheet would run as a formula quoted
/// (`results::escape::csv_out`; [`read_csv`] reads them back exactly).
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    write_atomic(path, &escape_csv(&bytes)?)
}

/// CSV bytes with every field passed through [`csv_out`] (the header row too).
pub fn escape_csv(bytes: &[u8]) -> Result<Vec<u8>> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(bytes);
    let mut w = csv::Writer::from_writer(Vec::new());
    for rec in r.records() {
        let rec = rec?;
        w.write_record(rec.iter().map(|f| csv_out(f).into_owned()))?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// A CSV table built from rows of fields (header first), every field escaped as [`write_csv`]
/// does: for tables that are not row structs (the paper-layout tables, history.csv).
pub fn csv_table(rows: &[Vec<String>]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.write_record(r.iter().map(|f| csv_out(f).into_owned()))?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// Whether `p` is a regular file itself (not a link to one).
fn is_plain_file(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_file())
}

/// A run folder: a `manifest.toml` and a `summary.csv` (regular files, not links).
pub fn is_run_folder(p: &Path) -> bool {
    is_plain_file(&p.join("manifest.toml")) && is_plain_file(&p.join("summary.csv"))
}

/// The run folders in `dir`: `dir` itself when it is one, else its sub-folders that are (a
/// reproduce folder), the paper's experiments first.
pub fn run_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    if is_run_folder(dir) {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut subs: Vec<PathBuf> = Vec::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("{}: cannot read", dir.display()))?.flatten() {
        let p = e.path();
        if e.file_type().is_ok_and(|t| t.is_symlink()) {
            if is_run_folder(&p) {
                bail!("{}: is a symbolic link; run folders are read without following links", p.display());
            }
            continue;
        }
        if is_run_folder(&p) {
            subs.push(p);
        }
    }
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
