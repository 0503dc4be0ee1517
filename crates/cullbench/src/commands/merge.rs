//! `cullbench merge`: the run folders of shards into one.
//!
//! Nothing a run folder says may make merge write outside `--out`, and a failed merge leaves no
//! half-filled `--out`: `--out` must not exist yet (or be an empty folder) and must not be, or lie
//! inside, one of the inputs (a merge into its own input would truncate the images it copies);
//! image paths come from checked rows (`images/<name>.png`); everything is written into a
//! temporary sibling folder that is renamed to `--out` when complete.

use crate::report::{self, Group};
use crate::results::folders::{read_finished, read_raw};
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
                    std::fs::copy(d.join(img), tmp.join(img))
                        .with_context(|| format!("{}: cannot copy", d.join(img).display()))?;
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
    std::fs::create_dir_all(tmp.join("images")).with_context(|| format!("{}: cannot create", tmp.display()))?;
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
    m.noise_floor = crate::analysis::timing::noise_floor(&raw);
    m.write(tmp)?;
    let name = m.experiment.clone();
    let g = Group { name: &name, description: "", rows: &rows, prefix: String::new() };
    report::write_outputs(tmp, &format!("cullbench: {name} (merged from {} folders)", dirs.len()), &[g], &manifests)?;
    Ok((rows.len(), rows.iter().any(SummaryRow::conservative_failure)))
}

pub fn run(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    if dirs.is_empty() {
        bail!("merge: give at least one run folder");
    }
    let out_abs = check_out(dirs, out)?;
    let name = out_abs.file_name().and_then(|n| n.to_str()).unwrap_or("merge");
    let tmp = out_abs.with_file_name(format!(".{name}.partial{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let merged = merge_into(dirs, &tmp).and_then(|r| {
        if out.exists() {
            std::fs::remove_dir(out).with_context(|| format!("{}: cannot replace", out.display()))?;
        }
        std::fs::rename(&tmp, out).with_context(|| format!("{}: cannot write", out.display()))?;
        Ok(r)
    });
    let (cells, bad) = match merged {
        Ok(x) => x,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    eprintln!("cullbench: merged {cells} cells into {}", out.display());
    Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
