//! What a run folder holds besides its CSVs, written from `summary.csv` rows and manifests only
//! (so `cullbench report` rewrites it without running anything): tables laid out like the
//! paper's ([`tables`]), the verdicts on the paper's claims ([`claims`]) and the cost model's
//! section ([`cost_model`]), plots ([`plots`]) and the one-page REPORT.md (here). Also the
//! Markdown of `compare` ([`compare`]). Reports never measure.

pub mod claims;
pub mod compare;
pub mod cost_model;
pub mod html;
pub mod plots;
pub mod tables;

use crate::results::{Manifest, SummaryRow, write_atomic};
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// One experiment's rows, with the folder prefix its image paths are relative to.
pub struct Group<'a> {
    pub name: &'a str,
    pub description: &'a str,
    pub rows: &'a [SummaryRow],
    /// Prefix for image links (e.g. `table1/` in a reproduce folder, empty in a run folder).
    pub prefix: String,
}

/// The distinct values in first-seen order.
pub fn distinct<T: PartialEq + Clone>(it: impl Iterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = Vec::new();
    for x in it {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

/// The noise floor, precision and fingerprint rows of a manifest's table.
fn measurement_md(m: &Manifest) -> String {
    let floor =
        m.noise_floor.map_or_else(|| "not measured (no control cell, or fewer than 3 rounds)".into(), |n| n.describe());
    let precision = match m.precision_target {
        Some(p) => format!("every ratio's 95 % interval within +-{:.1} % asked (see `precision_reached`)", 100.0 * p),
        None => {
            format!("{} fixed repetitions{}", m.repetitions, if m.quick { " (--quick: verdicts unsure)" } else { "" })
        }
    };
    let id = m.fingerprint.id();
    format!(
        "| noise floor (A/A control) | {floor} |\n| repetitions | {precision} |\n| machine fingerprint | {} |\n",
        if id.is_empty() {
            "-".to_string()
        } else {
            format!("`{id}` ({}, kernel {})", m.fingerprint.cpu_model, m.fingerprint.kernel)
        }
    )
}

fn manifest_md(m: &Manifest) -> String {
    let table = format!(
        "| | |\n|---|---|\n| commit (the binary's build) | `{}`{}{} |\n| cullbench | {} ({} build, target \
         features {}) |\n| rustc | {} \
         |\n| CPU | {} ({} cores, {} threads used) |\n| experiment | `{}` (sha256 `{}`) |\n| command | `{}` |\n| \
         started / finished | {} / {} |\n",
        m.commit,
        if m.dirty { " (dirty)" } else { "" },
        if !m.checkout_head.is_empty() && m.checkout_head != m.commit {
            format!("; ran in a checkout at `{}`", m.checkout_head)
        } else {
            String::new()
        },
        m.cullbench_version,
        m.profile,
        m.target_features.join(", "),
        m.rustc,
        m.cpu_model,
        m.cores,
        m.threads,
        m.experiment_file,
        &m.experiment_sha256.get(..16).unwrap_or(""),
        m.command_line,
        m.started,
        m.finished
    );
    table + &measurement_md(m)
}

/// One experiment's section of REPORT.md; writes its table files and plots.
fn group_section(dir: &Path, plots_dir: &Path, g: &Group, report: &mut String) -> Result<()> {
    let (md, csv) = tables::table_md(g);
    write_atomic(&dir.join(format!("{}.md", g.name)), md.as_bytes())?;
    write_atomic(&dir.join(format!("{}_table.csv", g.name)), csv.as_bytes())?;
    let stem = format!("{}_time_bars", g.name);
    plots::time_bars(plots_dir, &stem, &format!("{}: median render time per mesh and mode", g.name), g.rows)?;
    let _ = writeln!(report, "## {}\n\n{}\n", g.name, md.lines().skip(2).collect::<Vec<_>>().join("\n"));
    let _ = writeln!(report, "![{} times](plots/{stem}.png)\n", g.name);
    if distinct(g.rows.iter().filter_map(|r| r.angle_deg.map(f32::to_bits))).len() >= 6 {
        let stem = format!("{}_angle_sweep", g.name);
        plots::angle_sweep(plots_dir, &stem, g.rows)?;
        let _ = writeln!(report, "![{} angle sweep](plots/{stem}.png)\n", g.name);
    }
    if distinct(g.rows.iter().map(|r| r.triangles)).len() >= 4 {
        let stem = format!("{}_scaling", g.name);
        plots::scaling(plots_dir, &stem, g.rows)?;
        let _ = writeln!(report, "![{} scaling](plots/{stem}.png)\n\n{}", g.name, tables::crossover_md(g.rows));
    }
    let _ = writeln!(
        report,
        "### Renders ({})\n\nEach mode's image; a corrupted cell also shows its difference from the reference \
         (black = identical).\n\n{}\n",
        g.name,
        tables::image_grid(g)
    );
    let _ = writeln!(
        report,
        "### Where each mode saves work ({})\n\nFull triangle tests per pixel, on one scale per mesh (the \
         reference's busiest pixel is white); the number is the share of the reference's tests that remain.\n\n{}\n",
        g.name,
        tables::tests_grid(g)
    );
    Ok(())
}

/// The claims' summary and the measurement warnings, the end of REPORT.md.
fn claims_and_warnings(all: &[SummaryRow], cond: &claims::Conditions, report: &mut String) {
    report.push_str("## The paper's claims\n\n");
    for c in claims::claims(all, cond) {
        let _ = writeln!(report, "{}. {}: **{}**. {}", c.number, c.statement, c.verdict.text(), c.evidence);
    }
    report.push_str("\nDetails and reasons in [claims.md](claims.md).\n\n## Measurement warnings\n\n");
    let warnings: Vec<String> = all
        .iter()
        .filter(|r| !r.warnings.is_empty())
        .map(|r| format!("- {} {}: {}", r.mesh, r.mode, r.warnings))
        .collect();
    if warnings.is_empty() {
        report.push_str("None.\n");
    } else {
        report.push_str(&warnings.join("\n"));
        report.push('\n');
    }
}

/// Writes tables, claims, plots and REPORT.md for one or more experiments into `dir`.
pub fn write_outputs(dir: &Path, title: &str, groups: &[Group], manifests: &[Manifest]) -> Result<()> {
    let plots_dir = dir.join("plots");
    std::fs::create_dir_all(&plots_dir)?;
    let all: Vec<SummaryRow> = groups.iter().flat_map(|g| g.rows.iter().cloned()).collect();
    let mut report = format!("# {title}\n\n");
    let _ = writeln!(
        report,
        "Reproduction of the paper's brute-force ray tracing experiments by cullbench. Files in this folder: \
         `summary.csv` (one row per cell) and `raw.csv` (every timing sample) per experiment, the tables below as \
         Markdown and CSV, [claims.md](claims.md), plots in `plots/` (SVG and PNG) and renders in `images/`.\n"
    );
    for (i, m) in manifests.iter().enumerate() {
        if i == 0 {
            report.push_str("## Machine and build\n\n");
        }
        let _ = writeln!(report, "{}", manifest_md(m));
    }
    for g in groups {
        group_section(dir, &plots_dir, g, &mut report)?;
    }
    plots::ratio_vs_paper(&plots_dir, "ratio_vs_paper", &all)?;
    plots::tests_vs_time(&plots_dir, "tests_vs_time", &all)?;
    if plots_dir.join("ratio_vs_paper.png").exists() {
        report.push_str("## Our ratios against the paper's\n\n![ratio vs paper](plots/ratio_vs_paper.png)\n\n");
    }
    report.push_str("## Triangle tests against time\n\n![tests vs time](plots/tests_vs_time.png)\n\n");
    let cond = claims::Conditions {
        quick: manifests.iter().any(|m| m.quick),
        unstable: manifests.iter().any(|m| m.noise_floor.is_some_and(|n| !n.stable)),
        noise: manifests.iter().filter_map(|m| m.noise_floor).map(|n| n.half_width_pct() / 100.0).reduce(f64::max),
    };
    write_atomic(&dir.join("claims.md"), claims::claims_md(&all, &cond).as_bytes())?;
    claims_and_warnings(&all, &cond, &mut report);
    write_atomic(&dir.join("REPORT.md"), report.as_bytes())?;
    Ok(())
}

/// Outputs of a single run folder.
pub fn write_experiment_outputs(
    dir: &Path,
    name: &str,
    description: &str,
    rows: &[SummaryRow],
    manifest: &Manifest,
) -> Result<()> {
    let g = Group { name, description, rows, prefix: String::new() };
    write_outputs(dir, &format!("cullbench: {name}"), &[g], std::slice::from_ref(manifest))
}
