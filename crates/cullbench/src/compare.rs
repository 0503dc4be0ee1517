//! `cullbench compare BASELINE NEW`: two run folders cell by cell. Counters must be equal (they
//! are deterministic, so any change is reported exactly); images are diffed pixel by pixel; the
//! speedup of each mode over its reference is compared as a ratio (so runs on other days or
//! machines compare), a change counting as a regression only when it is beyond the tolerance and
//! the two runs' 95 % intervals do not overlap.
//!
//! Exit code: 0 nothing regressed; 1 a counter or an image changed, a ratio regressed, or a
//! baseline cell is missing from the new run; 2 error. Cells only in the new run are listed.

use crate::runner::{SummaryRow, read_csv};
use anyhow::{Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// A folder's cells with the folder their image paths are relative to.
fn load(dir: &Path) -> Result<Vec<(SummaryRow, PathBuf)>> {
    let mut out = Vec::new();
    for s in crate::run_cmd::run_folders(dir)? {
        out.extend(read_csv::<SummaryRow>(&s.join("summary.csv"))?.into_iter().map(|r| (r, s.clone())));
    }
    Ok(out)
}

fn counters(r: &SummaryRow) -> [(&'static str, u64); 10] {
    [
        ("rays_primary", r.rays_primary),
        ("rays_shadow", r.rays_shadow),
        ("rays_reflection", r.rays_reflection),
        ("rays_refraction", r.rays_refraction),
        ("cull_tests", r.cull_tests),
        ("triangle_tests", r.triangle_tests),
        ("triangle_hits", r.triangle_hits),
        ("object_tests", r.object_tests),
        ("nodes_visited", r.nodes_visited),
        ("pixels_differing", r.pixels_differing),
    ]
}

/// Pixels that differ between two PNGs (`None` if either cannot be read or sizes differ).
fn image_diff(a: &Path, b: &Path) -> Option<u64> {
    let (x, y) = (image::open(a).ok()?.to_rgb8(), image::open(b).ok()?.to_rgb8());
    (x.dimensions() == y.dimensions()).then(|| x.pixels().zip(y.pixels()).filter(|(p, q)| p != q).count() as u64)
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CompareRow {
    pub experiment: String,
    pub mesh: String,
    pub mode: String,
    pub verdict: String,
    pub counters_changed: String,
    pub image_pixels_differing: Option<u64>,
    pub ratio_baseline: Option<f64>,
    pub ratio_new: Option<f64>,
    pub ratio_change_pct: Option<f64>,
}

/// Compares two folders; returns the rows and whether anything regressed.
pub fn compare_dirs(base: &Path, new: &Path, time_tolerance: f64) -> Result<(Vec<CompareRow>, bool)> {
    let (a, b) = (load(base)?, load(new)?);
    // Cells match by experiment, mesh and mode; when each side holds one experiment and their
    // names differ (two files with the same cells, say `x.toml` and `x-variant.toml`), by mesh and
    // mode alone.
    let names = |v: &[(SummaryRow, PathBuf)]| {
        let mut n: Vec<String> = v.iter().map(|(r, _)| r.experiment.clone()).collect();
        n.sort();
        n.dedup();
        n
    };
    let (na, nb) = (names(&a), names(&b));
    let by_name = !(na.len() == 1 && nb.len() == 1 && na != nb);
    let key =
        |r: &SummaryRow| (if by_name { r.experiment.clone() } else { String::new() }, r.mesh.clone(), r.mode.clone());
    let mut rows = Vec::new();
    let mut bad = false;
    for (ra, da) in &a {
        let Some((rb, db)) = b.iter().find(|(rb, _)| key(rb) == key(ra)) else {
            bad = true;
            rows.push(CompareRow {
                experiment: ra.experiment.clone(),
                mesh: ra.mesh.clone(),
                mode: ra.mode.clone(),
                verdict: "MISSING in new".into(),
                counters_changed: String::new(),
                image_pixels_differing: None,
                ratio_baseline: Some(ra.ratio_vs_ref),
                ratio_new: None,
                ratio_change_pct: None,
            });
            continue;
        };
        if (ra.width, ra.height, ra.triangles) != (rb.width, rb.height, rb.triangles) {
            bad = true;
            rows.push(CompareRow {
                experiment: ra.experiment.clone(),
                mesh: ra.mesh.clone(),
                mode: ra.mode.clone(),
                verdict: format!(
                    "NOT COMPARABLE: {}x{}, {} triangles against {}x{}, {} triangles",
                    ra.width, ra.height, ra.triangles, rb.width, rb.height, rb.triangles
                ),
                counters_changed: String::new(),
                image_pixels_differing: None,
                ratio_baseline: Some(ra.ratio_vs_ref),
                ratio_new: Some(rb.ratio_vs_ref),
                ratio_change_pct: None,
            });
            continue;
        }
        let changed: Vec<String> = counters(ra)
            .iter()
            .zip(counters(rb).iter())
            .filter(|(x, y)| x.1 != y.1)
            .map(|(x, y)| format!("{} {} -> {}", x.0, x.1, y.1))
            .collect();
        let img = image_diff(&da.join(&ra.image), &db.join(&rb.image));
        let is_ref = ra.mode == ra.reference;
        let change = (!is_ref).then(|| 100.0 * (rb.ratio_vs_ref / ra.ratio_vs_ref - 1.0));
        // A ratio regressed: slower relative to its reference beyond the tolerance, and the two
        // intervals do not overlap (beyond noise).
        let regressed =
            !is_ref && rb.ratio_vs_ref > ra.ratio_vs_ref * (1.0 + time_tolerance) && rb.ratio_ci_low > ra.ratio_ci_high;
        let improved =
            !is_ref && rb.ratio_vs_ref < ra.ratio_vs_ref * (1.0 - time_tolerance) && rb.ratio_ci_high < ra.ratio_ci_low;
        let mut verdict = Vec::new();
        if !changed.is_empty() {
            verdict.push("COUNTERS CHANGED");
        }
        match img {
            Some(0) => {}
            Some(_) => verdict.push("IMAGE CHANGED"),
            None => verdict.push("IMAGE UNREADABLE"),
        }
        if regressed {
            verdict.push("RATIO REGRESSED");
        }
        bad |= !verdict.is_empty();
        if verdict.is_empty() {
            verdict.push(if improved { "ok (faster)" } else { "ok" });
        }
        rows.push(CompareRow {
            experiment: ra.experiment.clone(),
            mesh: ra.mesh.clone(),
            mode: ra.mode.clone(),
            verdict: verdict.join(", "),
            counters_changed: changed.join("; "),
            image_pixels_differing: img,
            ratio_baseline: Some(ra.ratio_vs_ref),
            ratio_new: Some(rb.ratio_vs_ref),
            ratio_change_pct: change,
        });
    }
    for (rb, _) in &b {
        if !a.iter().any(|(ra, _)| key(ra) == key(rb)) {
            rows.push(CompareRow {
                experiment: rb.experiment.clone(),
                mesh: rb.mesh.clone(),
                mode: rb.mode.clone(),
                verdict: "new cell (not in baseline)".into(),
                counters_changed: String::new(),
                image_pixels_differing: None,
                ratio_baseline: None,
                ratio_new: Some(rb.ratio_vs_ref),
                ratio_change_pct: None,
            });
        }
    }
    Ok((rows, bad))
}

pub fn markdown(rows: &[CompareRow], base: &Path, new: &Path, tol: f64) -> String {
    let f = |x: Option<f64>| x.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    let timing = if tol.is_finite() {
        format!(
            "a ratio (cell time over its reference's) regresses when it grows by more than {:.0} % and the 95 % intervals do not overlap",
            100.0 * tol
        )
    } else {
        "ratios are shown but not judged (--no-timing)".into()
    };
    let mut s = format!(
        "# cullbench compare\n\nbaseline `{}` against new `{}`. Counters must be equal; images are diffed pixel by pixel; {timing}.\n\n| experiment | mesh | mode | verdict | ratio baseline | ratio new | change | pixels differing | counters changed |\n|---|---|---|---|---:|---:|---:|---:|---|\n",
        base.display(),
        new.display(),
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.experiment,
            r.mesh,
            r.mode,
            r.verdict,
            f(r.ratio_baseline),
            f(r.ratio_new),
            r.ratio_change_pct.map(|c| format!("{c:+.1} %")).unwrap_or_else(|| "-".into()),
            r.image_pixels_differing.map(|p| p.to_string()).unwrap_or_else(|| "-".into()),
            r.counters_changed
        );
    }
    let bad = rows.iter().filter(|r| !r.verdict.starts_with("ok") && !r.verdict.starts_with("new cell")).count();
    let _ = writeln!(s, "\n{} cells compared, {} with a difference.", rows.len(), bad);
    s
}

/// `tol = f64::INFINITY` judges counters and images only (`--no-timing`).
pub fn run(base: &Path, new: &Path, tol: f64, format: &str) -> Result<ExitCode> {
    if !(tol >= 0.0) {
        bail!("--time-tolerance {tol}: must be 0 or more");
    }
    let (rows, bad) = compare_dirs(base, new, tol)?;
    match format {
        "md" => print!("{}", markdown(&rows, base, new, tol)),
        "csv" => {
            let mut w = csv::Writer::from_writer(std::io::stdout());
            for r in &rows {
                w.serialize(r)?;
            }
            w.flush()?;
        }
        other => bail!("--format {other}: md or csv"),
    }
    Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
