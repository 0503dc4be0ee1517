//! The run folder of one run: its manifest at the start, and what `--resume` keeps.

use super::RunOptions;
use super::provenance;
use crate::config::experiment::Experiment;
use crate::results::folders::{read_raw, read_summary};
use crate::results::{Manifest, RawRow, SummaryRow};
use anyhow::{Context, Result, bail};

/// The manifest a run starts with (`finished` is set at the end).
pub fn start_manifest(exp: &Experiment, opts: &RunOptions, threads: usize) -> Manifest {
    let mut manifest = provenance::machine();
    manifest.threads = threads;
    manifest.experiment = exp.name.clone();
    // No path of this machine in a manifest (issue 32): relative to the working folder.
    manifest.experiment_file = super::provenance::portable_path(&exp.file);
    manifest.experiment_sha256 = exp.file_sha256.clone();
    manifest.description = Some(exp.description.clone());
    manifest.width = exp.width;
    manifest.height = exp.height;
    manifest.repetitions = exp.repetitions;
    manifest.warmup = exp.warmup;
    manifest.triangle_test = exp.triangle_test.name().into();
    if exp.kernels.iter().any(|k| k.is_simd()) {
        manifest.simd = exp.simd_isa.map_or_else(|| "none".into(), |i| i.describe());
    }
    manifest.quick = opts.quick;
    manifest.shard = opts.shard.map(|(k, n)| format!("{k}/{n}")).unwrap_or_default();
    manifest
}

/// Whether `out` holds nothing of anyone's: no entries, or only what a run that failed before
/// its manifest leaves (an empty `images/`), the folder's lock file and write probes.
fn holds_nothing(out: &std::path::Path) -> bool {
    let Ok(entries) = std::fs::read_dir(out) else { return true };
    entries.flatten().all(|e| {
        let name = e.file_name();
        let name = name.to_string_lossy();
        let empty_dir = e.file_type().is_ok_and(|t| t.is_dir())
            && std::fs::read_dir(e.path()).is_ok_and(|mut d| d.next().is_none());
        name == crate::results::lock::LOCK_FILE
            || name.starts_with(".cullbench-write-test")
            || (name == "images" && empty_dir)
    })
}

/// Whether a run may write into its `--out`: a missing or empty folder, or with `--overwrite`
/// anything, or with `--resume` a folder that holds a run (whose manifest [`resume`] then checks).
/// Anything else would overwrite another run's (or a user's) files without a word. A folder
/// that a failed first run left with only an empty `images/` counts as empty, for a rerun and
/// for `--resume` alike.
pub fn check_out(opts: &RunOptions) -> Result<()> {
    let out = &opts.out;
    crate::results::atomic::check_output_folders(out)?;
    let has_run = std::fs::symlink_metadata(out.join(crate::results::manifest::FILE)).is_ok_and(|m| m.is_file());
    if holds_nothing(out) || opts.overwrite || (opts.resume && has_run) {
        return Ok(());
    }
    if has_run {
        bail!(
            "{}: holds the files of another run; use --resume to finish it, --overwrite to replace it, or another \
             --out",
            out.display()
        );
    }
    bail!(
        "{}: is not empty and holds no run (no manifest.toml); use another --out, or --overwrite to write into it",
        out.display()
    );
}

/// Whether `NAME.md` or `NAME_table.csv` in `out` is the paper-layout table a run of experiment
/// `name` wrote (`report::tables`: a Markdown file headed `# NAME` holding a `| mode |` table, a
/// CSV whose header starts `mode,`). The name comes from the folder's own manifest, someone
/// else's text: a planted `experiment = "notes"` must not remove the user's `notes.md`.
fn is_run_table(out: &std::path::Path, file: &str, name: &str) -> bool {
    use crate::results::input::{MAX_TABLE_BYTES, read_in_folder};
    let Ok(bytes) = read_in_folder(out, file, "table", MAX_TABLE_BYTES) else { return false };
    let text = String::from_utf8_lossy(&bytes);
    if file.ends_with(".csv") {
        text.starts_with("mode,") && text.lines().next().is_some_and(|h| h.contains("_ratio_vs_ref"))
    } else {
        text.starts_with(&format!("# {}\n", crate::results::escape::md(name)))
            && text.lines().any(|l| l.starts_with("| mode |"))
    }
}

/// With `--overwrite`, the files of the run the folder held (if any) go before anything is
/// written: its CSVs, manifest, reports and tables, `images/` and `plots/`, so no cell or render
/// of the other run is left to mix with this one's. Files that no run writes are kept (a
/// table is removed only when it is one: [`is_run_table`]).
pub fn clear_for_overwrite(out: &std::path::Path) -> Result<()> {
    let old = Manifest::read(out).ok().map(|m| m.experiment);
    let mut files: Vec<String> =
        ["summary.csv", "raw.csv", "manifest.toml", "REPORT.md", "REPORT.html", "claims.md"].map(String::from).to_vec();
    if let Some(name) = old {
        for f in [format!("{name}.md"), format!("{name}_table.csv")] {
            if is_run_table(out, &f, &name) {
                files.push(f);
            }
        }
    }
    for f in files {
        let p = out.join(f);
        if std::fs::symlink_metadata(&p).is_ok() {
            crate::results::atomic::check_guarded(&p, true)?;
            std::fs::remove_file(&p).with_context(|| format!("{}: cannot remove", p.display()))?;
        }
    }
    for d in ["images", "plots"] {
        let p = out.join(d);
        if std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir()) {
            crate::results::atomic::remove_dir(&p)?;
        }
    }
    Ok(())
}

/// The rows a run keeps: with `--resume` and a run in the folder, the folder's (after checking
/// that it holds a run of the same file, settings, shard and instruction set; `manifest` takes
/// over its start time); else none.
pub fn resume(exp: &Experiment, opts: &RunOptions, manifest: &mut Manifest) -> Result<(Vec<SummaryRow>, Vec<RawRow>)> {
    let out = &opts.out;
    let has_manifest = out.join(crate::results::manifest::FILE).is_file();
    if !opts.resume || !(has_manifest || out.join("summary.csv").exists()) {
        return Ok((Vec::new(), Vec::new()));
    }
    let old = Manifest::read(out).context("cannot resume: no readable manifest")?;
    if old.experiment_sha256 != exp.file_sha256 || old.quick != opts.quick || old.shard != manifest.shard {
        bail!(
            "{}: cannot resume: the folder holds a run of another experiment file, --quick setting or shard; use \
             another --out",
            out.display()
        );
    }
    if exp.kernels.iter().any(|k| k.is_simd()) && !old.simd.is_empty() && old.simd != manifest.simd {
        bail!(
            "{}: cannot resume: its simd cells ran on {}, this run would use {}; use another --out",
            out.display(),
            old.simd,
            manifest.simd
        );
    }
    manifest.started = old.started;
    let rows = if out.join("summary.csv").exists() { read_summary(out)? } else { Vec::new() };
    Ok((rows, read_raw(out)?))
}
