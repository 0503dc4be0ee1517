//! What a run folder holds besides its CSVs, written from `summary.csv` rows and manifests only
//! (so `cullbench report` rewrites it without running anything): tables laid out like the
//! paper's ([`tables`]), the verdicts on the paper's claims ([`claims`]) and the cost model's
//! section ([`cost_model`]), plots ([`plots`]) and the one-page REPORT.md (here). Also the
//! Markdown of `compare` ([`compare`]). Reports never measure.

pub mod ab;
pub mod claims;
pub mod compare;
pub mod cost_model;
pub mod figure;
pub mod grammar;
pub mod html;
pub mod plots;
pub mod sensitivity;
pub mod tables;
pub mod zoom;

use crate::results::escape::{md, md_code};
use crate::results::{Manifest, SummaryRow, write_atomic};
use anyhow::{Context as _, Result};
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

/// The A/A control, precision and fingerprint rows of a manifest's table.
fn measurement_md(m: &Manifest) -> String {
    let floor = match (&m.aa_control, &m.noise_floor) {
        (Some(c), _) => c.describe(),
        (None, Some(n)) => format!("{} (a run made before issue 30: a bootstrap interval of medians)", n.describe()),
        (None, None) => "not measured (no control cell)".into(),
    };
    let precision = match m.precision_target {
        Some(p) => format!(
            "rounds added until every ratio's detectable change is at most {:.1} % (see `detectable_ratio`)",
            100.0 * p
        ),
        None => {
            format!("{} fixed repetitions{}", m.repetitions, if m.quick { " (--quick: verdicts unsure)" } else { "" })
        }
    };
    let id = m.fingerprint.id();
    format!(
        "| A/A control | {floor} |\n| repetitions | {precision} |\n| machine fingerprint | {} |\n",
        if id.is_empty() {
            "-".to_string()
        } else {
            format!("{} ({}, kernel {})", md_code(&id), md(&m.fingerprint.cpu_model), md(&m.fingerprint.kernel))
        }
    )
}

/// Every string of a manifest is the run folder's (someone else's): each goes through `md` or
/// `md_code` on its way into the table.
pub fn manifest_md(m: &Manifest) -> String {
    let table = format!(
        "| what | value |\n|---|---|\n| commit (the binary's build) | {}{}{} |\n| cullbench | {} ({} build, target \
         features {}; SIMD kernel {}) |\n| rustc | {} \
         |\n| CPU | {} ({} cores, {} threads used) |\n| experiment | {} (sha256 {}) |\n| command | {} |\n| \
         started / finished | {} / {} |\n",
        md_code(&m.commit),
        if m.dirty { " (dirty)" } else { "" },
        if !m.checkout_head.is_empty() && m.checkout_head != m.commit {
            format!("; ran in a checkout at {}", md_code(&m.checkout_head))
        } else {
            String::new()
        },
        md(&m.cullbench_version),
        md(&m.profile),
        md(&m.target_features.join(", ")),
        if m.simd.is_empty() { "not used".to_string() } else { md(&m.simd) },
        md(&m.rustc),
        md(&m.cpu_model),
        m.cores,
        m.threads,
        md_code(&m.experiment_file),
        md_code(m.experiment_sha256.get(..16).unwrap_or("")),
        md_code(&m.command_line),
        md(&m.started),
        md(&m.finished)
    );
    table + &measurement_md(m)
}

/// Numbers the figures and writes their captions: what a figure shows, then the run folder,
/// commit and command that made it.
pub struct Captions {
    run: String,
    commits: String,
    command: String,
    /// Resolution and repetitions, per experiment.
    setup: String,
    n: usize,
    /// Whether the colour scales have been drawn (once per report).
    scales: bool,
}

impl Captions {
    fn new(dir: &Path, manifests: &[Manifest]) -> Captions {
        let cwd = std::env::current_dir().unwrap_or_default();
        let run = md_code(&dir.strip_prefix(&cwd).unwrap_or(dir).display().to_string());
        let commits = distinct(manifests.iter().map(|m| {
            let c = md_code(m.commit.get(..10).unwrap_or(&m.commit));
            if m.dirty { format!("{c} (dirty)") } else { c }
        }))
        .join(", ");
        let command = distinct(manifests.iter().map(|m| md_code(&m.command_line))).join("; ");
        let setup = distinct(manifests.iter().map(|m| {
            // With a precision target the repetitions are the fewest; rounds were added to it.
            let more = if m.precision_target.is_some() { " or more, to a precision target" } else { "" };
            format!(
                "{}x{} pixels, {} repetitions{more}{}",
                m.width,
                m.height,
                m.repetitions,
                if m.quick { ", --quick" } else { "" }
            )
        }))
        .join("; ");
        Captions { run, commits, command, setup, n: 0, scales: false }
    }
    /// The Markdown of one figure: the PNG and its caption (the SVG beside it in `plots/` is
    /// not linked: a committed copy keeps the PNG only, `cullbench report` writes both).
    fn figure(&mut self, stem: &str, what: &str) -> String {
        self.n += 1;
        format!(
            "![{what}](plots/{stem}.png)\n\n*Figure {}. {what} Run {} ({}), commit {}, {}.*\n",
            self.n, self.run, self.setup, self.commits, self.command
        )
    }
}

/// One experiment's section of REPORT.md; writes its table files and plots.
fn group_section(dir: &Path, plots_dir: &Path, g: &Group, caps: &mut Captions, report: &mut String) -> Result<()> {
    let (table, csv) = tables::table_md(g);
    write_atomic(&dir.join(format!("{}.md", g.name)), table.as_bytes())?;
    write_atomic(&dir.join(format!("{}_table.csv", g.name)), csv.as_bytes())?;
    let _ = writeln!(report, "## {}\n\n{}\n", md(g.name), table.lines().skip(2).collect::<Vec<_>>().join("\n"));
    let reference = md_code(g.rows.first().map(|r| r.reference.as_str()).unwrap_or("none"));
    let stem = format!("{}_ratios", g.name);
    if plots::ratios(plots_dir, &stem, g.rows)? {
        let what = format!(
            "{}: each mode's time over {reference}'s on the same mesh and kernel, the median of the per-round \
             ratios with its interval (circle: scalar kernel, triangle: SIMD, square: hierarchy; hollow diamond: the \
             paper's ratio).",
            md(g.name)
        );
        let _ = writeln!(report, "{}", caps.figure(&stem, &what));
    }
    let stem = format!("{}_times", g.name);
    if plots::times(plots_dir, &stem, g.rows)? {
        let what = format!(
            "{}: median render time per mesh and mode (whiskers: fastest to slowest repetition); below, the \
             paper's times for its own modes.",
            md(g.name)
        );
        let _ = writeln!(report, "{}", caps.figure(&stem, &what));
    }
    if distinct(g.rows.iter().filter_map(|r| r.angle_deg.map(f32::to_bits))).len() >= 6 {
        let stem = format!("{}_angle_sweep", g.name);
        if plots::angle_sweep(plots_dir, &stem, g.rows)? {
            let what = "The angle test against its threshold: time over `none`'s (top) and pixels that differ \
                        from `none`'s image (bottom), per mesh.";
            let _ = writeln!(report, "{}", caps.figure(&stem, what));
        }
    }
    // A size series: four or more generated meshes (`generated:sphere:N`), not a table's meshes.
    let series = g.rows.iter().all(|r| r.mesh_spec.starts_with("generated:"));
    if series && distinct(g.rows.iter().map(|r| r.triangles)).len() >= 4 {
        let stem = format!("{}_scaling", g.name);
        if plots::scaling(plots_dir, &stem, g.rows)? {
            let what = "Median render time against triangle count, log-log (whiskers: fastest to slowest repetition).";
            let _ = writeln!(report, "{}\n{}", caps.figure(&stem, what), tables::crossover_md(g.rows));
        }
    }
    let zoomed = zoom::enlarge_diffs(dir, plots_dir, g)?;
    let lacking = g.rows.iter().any(|r| !tables::kept(dir, g, &r.image));
    let _ = writeln!(
        report,
        "### Renders ({})\n\nEach mode's image; a corrupted cell also shows where its image differs from the \
         reference's, enlarged with nearest-neighbour sampling so that a single lost pixel shows (black = \
         identical; the factor and the crop are in the image's alt text, shown on hover in REPORT.html).{}\n\n{}\n",
        md(g.name),
        if lacking {
            " This copy of the folder keeps no renders (`(not kept)`): `cullbench report --renders` draws them \
             again, the same pixels, after checking each cell's counters."
        } else {
            ""
        },
        tables::image_grid(dir, g, &zoomed)
    );
    let _ = writeln!(
        report,
        "### Where each mode saves work ({})\n\nFull triangle tests per pixel, on one scale per mesh (the \
         reference's busiest pixel is white); the number is the share of the reference's tests that remain.\n\n{}\n",
        md(g.name),
        tables::tests_grid(dir, g)
    );
    if g.rows.iter().any(|r| !r.tests_image.is_empty())
        && !caps.scales
        && plots::colour_scales(plots_dir, "colour_scales")?
    {
        caps.scales = true;
        let what = "The colour scales of the heatmaps above: tests per pixel, and the difference images.";
        let _ = writeln!(report, "{}", caps.figure("colour_scales", what));
    }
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
        .map(|r| format!("- {} {}: {}", md(&r.mesh), md(&r.mode), md(&r.warnings)))
        .collect();
    if warnings.is_empty() {
        report.push_str("None.\n");
    } else {
        report.push_str(&warnings.join("\n"));
        report.push('\n');
    }
}

/// Writes tables, claims, plots, REPORT.md and REPORT.html for one or more experiments into
/// `dir`. `plots/` belongs to the report: it is emptied first, so no figure of an older layout
/// survives a rewrite.
pub fn write_outputs(dir: &Path, title: &str, groups: &[Group], manifests: &[Manifest]) -> Result<()> {
    let plots_dir = dir.join("plots");
    // The enlarged differences of a copy without its images (a committed one) cannot be made
    // again from it: they are kept across the rewrite.
    let zoom = plots_dir.join("zoom");
    let lacks_diffs =
        groups.iter().any(|g| g.rows.iter().any(|r| !r.diff_image.is_empty() && !tables::kept(dir, g, &r.diff_image)));
    let kept_zoom = dir.join(format!(".zoom.kept{}", std::process::id()));
    let keep_zoom = lacks_diffs && zoom.is_dir() && !zoom.is_symlink();
    if keep_zoom {
        std::fs::rename(&zoom, &kept_zoom).with_context(|| format!("cannot keep {}", zoom.display()))?;
    }
    if plots_dir.is_dir() {
        crate::results::atomic::remove_dir(&plots_dir)?;
    }
    crate::results::atomic::create_dir(&plots_dir)?;
    if keep_zoom {
        std::fs::rename(&kept_zoom, &zoom).with_context(|| format!("cannot restore {}", zoom.display()))?;
    }
    let all: Vec<SummaryRow> = groups.iter().flat_map(|g| g.rows.iter().cloned()).collect();
    let mut caps = Captions::new(dir, manifests);
    let mut report = format!("# {}\n\n", md(title));
    let _ = writeln!(
        report,
        "Reproduction of the paper's brute-force ray tracing experiments by cullbench. Files in this folder: \
         `summary.csv` (one row per cell) and `raw.csv` (every timing sample) per experiment, the tables below as \
         Markdown and CSV, [claims.md](claims.md), figures in `plots/` (SVG and PNG at 300 dpi, 3.5 or 7 in wide), \
         renders in `images/` (each experiment's own folder in a reproduction), and this page as REPORT.html. \
         A committed copy keeps the CSVs, manifests, Markdown, PNG figures and enlarged differences only: \
         `cullbench report FOLDER` writes REPORT.html and the SVG figures again, `cullbench report --renders \
         FOLDER` (from the repository root) the renders and heatmaps.\n"
    );
    for (i, m) in manifests.iter().enumerate() {
        if i == 0 {
            report.push_str("## Machine and build\n\n");
        }
        let _ = writeln!(report, "{}", manifest_md(m));
    }
    for g in groups {
        group_section(dir, &plots_dir, g, &mut caps, &mut report)?;
    }
    if plots::ratio_vs_paper(&plots_dir, "ratio_vs_paper", &all)? {
        let what = "Our ratio to `none` (with its 95 % interval) against the paper's, one point per cell the paper \
                    has; on the diagonal, the paper's ratio is reproduced.";
        let _ = writeln!(report, "## Our ratios against the paper's\n\n{}", caps.figure("ratio_vs_paper", what));
    }
    if plots::tests_vs_time(&plots_dir, "tests_vs_time", &all)? {
        let what = "Full triangle tests per render against median render time, one point per cell of every \
                    experiment and mesh in this folder (whiskers: fastest to slowest repetition).";
        let _ = writeln!(report, "## Triangle tests against time\n\n{}", caps.figure("tests_vs_time", what));
    }
    let study = sensitivity::Study::of(&all);
    if let Some(st) = &study {
        let (rows, _, vals) = sensitivity::map_cells(st);
        let groups: Vec<&str> = sensitivity::Variant::ALL.iter().map(|v| v.name()).collect();
        let fig = if plots::sensitivity_map(&plots_dir, "sensitivity_map", &rows, &groups, &sensitivity::ANGLES, &vals)?
        {
            caps.figure(
                "sensitivity_map",
                "Where the angle test wins, breaks even and loses: its time over `none`'s (mean over the meshes) per \
                 condition, form, kernel and angle, with the paper's own ratios in the first row.",
            )
        } else {
            String::new()
        };
        report.push_str(&sensitivity::section_md(st, &fig));
        report.push('\n');
    }
    let noise = |m: &Manifest| match (&m.aa_control, &m.noise_floor) {
        (Some(c), _) => Some((c.ci_high - c.ci_low) / 2.0),
        (None, Some(n)) => Some(n.half_width_pct() / 100.0),
        _ => None,
    };
    let cond = claims::Conditions {
        quick: manifests.iter().any(|m| m.quick),
        busy: manifests.iter().any(|m| m.aa_control.is_some_and(|c| c.busy_rounds > 0)),
        noise: manifests.iter().filter_map(noise).reduce(f64::max),
    };
    let mut claims_text = claims::claims_md(&all, &cond);
    if let Some(st) = &study {
        claims_text.push_str("\n## Under which conditions (the sensitivity study)\n\n");
        claims_text.push_str(&sensitivity::verdict_md(st).replacen("### ", "#### ", 1));
    }
    write_atomic(&dir.join("claims.md"), claims_text.as_bytes())?;
    claims_and_warnings(&all, &cond, &mut report);
    write_atomic(&dir.join("REPORT.md"), report.as_bytes())?;
    write_atomic(&dir.join("REPORT.html"), html::markdown_page(dir, title, &report).as_bytes())?;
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
