//! `cullbench merge`: the run folders of shards into one.
//!
//! Nothing a run folder says may make merge write outside `--out`, and a failed merge leaves no
//! half-filled `--out`: `--out` must not exist yet (or be an empty folder) and must not be, or lie
//! inside, one of the inputs (a merge into its own input would truncate the images it copies);
//! image paths come from checked rows (`images/<name>.png`); everything is written into a
//! temporary sibling folder that is renamed to `--out` when complete.

use crate::report::{self, Group};
use crate::results::folders::{read_finished, read_raw};
use crate::results::input::read_image_bytes;
use crate::results::lock::{is_abandoned, lock_exclusive, lock_shared};
use crate::results::{Manifest, RawRow, SummaryRow, write_csv};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// A path made absolute and free of `.` and `..`, resolving what exists of it.
fn absolute(p: &Path) -> Result<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Ok(c);
    }
    let parent = p.parent().filter(|x| !x.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = p.file_name().with_context(|| format!("{}: not a folder name", p.display()))?;
    Ok(parent.canonicalize().with_context(|| format!("{}: its parent folder does not exist", p.display()))?.join(name))
}

/// Refuses an `--out` that exists with files in it, or that is or lies inside an input (or
/// holds one).
fn check_out(dirs: &[PathBuf], out: &Path) -> Result<PathBuf> {
    let out_abs = absolute(out)?;
    for d in dirs {
        let d_abs = d.canonicalize().with_context(|| format!("{}: not a run folder", d.display()))?;
        if out_abs.starts_with(&d_abs) || d_abs.starts_with(&out_abs) {
            bail!("--out {}: is or overlaps the input {}; merge into a new folder", out.display(), d.display());
        }
    }
    if out.exists() {
        let empty = std::fs::read_dir(out).map(|mut e| e.next().is_none()).unwrap_or(false);
        if !empty {
            bail!("--out {}: exists and is not an empty folder; merge into a new folder", out.display());
        }
    }
    Ok(out_abs)
}

/// The shards' rows, raw rows and manifests, checked against each other; copies each cell's
/// images into `tmp`.
fn gather(dirs: &[PathBuf], tmp: &Path) -> Result<(Vec<SummaryRow>, Vec<RawRow>, Vec<Manifest>)> {
    let mut rows: Vec<SummaryRow> = Vec::new();
    let mut raw: Vec<RawRow> = Vec::new();
    let mut manifests: Vec<Manifest> = Vec::new();
    for d in dirs {
        let m = Manifest::read(d)?;
        if let Some(first) = manifests.first()
            && (first.experiment_sha256 != m.experiment_sha256 || first.quick != m.quick)
        {
            bail!("{}: a run of another experiment file (or --quick setting) than {}", d.display(), dirs[0].display());
        }
        manifests.push(m);
        for r in read_finished(d)? {
            match rows.iter().find(|x| x.mesh == r.mesh && x.mode == r.mode) {
                Some(x) if x == &r => continue,
                Some(_) => {
                    bail!("{}: cell {} {} is also in another folder with other results", d.display(), r.mesh, r.mode)
                }
                None => {}
            }
            for img in [&r.image, &r.diff_image, &r.tests_image] {
                if !img.is_empty() {
                    // Read without following links (a linked image would copy a private file).
                    let bytes = read_image_bytes(d, img)?;
                    crate::results::write_atomic(&tmp.join(img), &bytes)?;
                }
            }
            rows.push(r);
        }
        for r in read_raw(d)? {
            if !raw.contains(&r) {
                raw.push(r);
            }
        }
    }
    Ok((rows, raw, manifests))
}

/// Merges into `tmp`; returns the number of cells and whether a conservative cell differs.
fn merge_into(dirs: &[PathBuf], tmp: &Path) -> Result<(usize, bool)> {
    crate::results::atomic::create_dir(&tmp.join("images"))?;
    let (rows, raw, manifests) = gather(dirs, tmp)?;
    write_csv(&tmp.join("summary.csv"), &rows)?;
    write_csv(&tmp.join("raw.csv"), &raw)?;
    let mut m = manifests[0].clone();
    m.shard = manifests
        .iter()
        .map(|m| if m.shard.is_empty() { "all".to_string() } else { m.shard.clone() })
        .collect::<Vec<_>>()
        .join(", ");
    m.finished = manifests.iter().map(|m| m.finished.clone()).max().unwrap_or_default();
    m.noise_floor = None;
    m.aa_control = crate::analysis::cells::aa_control(&raw, crate::analysis::cells::alpha_one(rows.len()));
    m.write(tmp)?;
    let name = m.experiment.clone();
    let g = Group { name: &name, description: "", rows: &rows, prefix: String::new() };
    report::write_outputs(tmp, &format!("cullbench: {name} (merged from {} folders)", dirs.len()), &[g], &manifests)?;
    Ok((rows.len(), rows.iter().any(SummaryRow::conservative_failure)))
}

/// Removes the partial folders (`.<name>.partial<pid>`) that killed merges left beside `out`:
/// those whose lock no process holds.
fn remove_abandoned_partials(out_abs: &Path, name: &str) {
    let Some(parent) = out_abs.parent() else { return };
    let prefix = format!(".{name}.partial");
    for e in std::fs::read_dir(parent).into_iter().flatten().flatten() {
        let file = e.file_name();
        let is_partial = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .is_some_and(|pid| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()));
        if is_partial && e.file_type().is_ok_and(|t| t.is_dir()) && is_abandoned(&e.path()) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

pub fn run(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    if dirs.is_empty() {
        bail!("merge: give at least one run folder");
    }
    let out_abs = check_out(dirs, out)?;
    let name = out_abs.file_name().and_then(|n| n.to_str()).unwrap_or("merge").to_string();
    remove_abandoned_partials(&out_abs, &name);
    // Inputs are read under a shared lock (refused while a run writes one); the partial folder
    // is held under its own lock, so a later merge knows it from an abandoned one.
    let _readers = dirs.iter().map(|d| lock_shared(d)).collect::<Result<Vec<_>>>()?;
    let tmp = out_abs.with_file_name(format!(".{name}.partial{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let tmp_lock = lock_exclusive(&tmp)?;
    let merged = merge_into(dirs, &tmp).and_then(|r| {
        if out.exists() {
            std::fs::remove_dir(out).with_context(|| format!("{}: cannot replace", out.display()))?;
        }
        std::fs::rename(&tmp, out).with_context(|| format!("{}: cannot write", out.display()))?;
        Ok(r)
    });
    drop(tmp_lock);
    let (cells, bad) = match merged {
        Ok(x) => x,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    eprintln!("cullbench: merged {cells} cells into {}", crate::results::escape::terminal(&out.display().to_string()));
    Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
