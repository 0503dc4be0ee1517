//! Markdown tables and grids of a run's cells: the paper's table layout (modes by meshes, mesh
//! properties in the header, our time and ratio beside the paper's), render and heatmap grids, and
//! where the BVH overtakes brute force.

use super::{Group, distinct};
use crate::results::SummaryRow;
use crate::results::escape::{md, md_code, md_url};
use crate::results::labels::fmt_angle;
use std::fmt::Write as _;

fn mode_title(r: &SummaryRow) -> String {
    let base = mode_title_scalar(r);
    if r.is_simd() || r.is_fma() { format!("{base} [{} kernel]", r.kernel) } else { base }
}

fn mode_title_scalar(r: &SummaryRow) -> String {
    match (r.mode_kind.as_str(), r.angle_deg, r.angle_form.as_deref()) {
        ("none", ..) => "without comparison (none)".into(),
        ("distance", ..) => "distance comparison".into(),
        ("sphere", ..) => "sphere test (ours)".into(),
        ("bvh", ..) => "SAH BVH".into(),
        (_, Some(a), Some("cosine")) => format!("angle {} deg (sqrt-free form)", fmt_angle(a)),
        (_, Some(a), _) => format!("angle {} deg", fmt_angle(a)),
        _ => r.mode.clone(),
    }
}

/// Decimals that give a ratio two significant digits, at least two (0.38, 0.054, 0.0054): a BVH
/// cell at 0.005x of `none` read "0.00x, 0.00-0.00" with two.
pub fn ratio_decimals(x: f64) -> usize {
    if !(x.is_finite() && x > 0.0) {
        return 2;
    }
    (1 - x.log10().floor() as i64).clamp(2, 6) as usize
}

/// The group's repetitions: cells may have had rounds added (a precision target), so the range
/// over its cells.
fn repetitions_range(g: &Group) -> String {
    let (few, many) = g.rows.iter().fold((u32::MAX, 0), |(a, b), r| (a.min(r.repetitions), b.max(r.repetitions)));
    if few == many { few.to_string() } else { format!("{few} to {many}") }
}

pub fn fmt_s(t: f64) -> String {
    if t >= 100.0 {
        format!("{t:.1}")
    } else if t >= 1.0 {
        format!("{t:.2}")
    } else {
        format!("{t:.3}")
    }
}

/// `<name>.md` and `<name>_table.csv`: modes by meshes, mesh properties in the header, each cell
/// with our median time and ratio (95 % CI) and the paper's time and ratio, corruption marked.
/// Names (meshes, modes, the description) are the run folder's: escaped for Markdown, and the
/// CSV is written field by field (`results::folders::csv_table`).
pub fn table_md(g: &Group) -> (String, String) {
    let meshes = distinct(g.rows.iter().map(|r| r.mesh.clone()));
    let modes = distinct(g.rows.iter().map(|r| r.mode.clone()));
    let first = |m: &str| g.rows.iter().find(|r| r.mesh == m);
    let mut out = String::new();
    let _ = writeln!(out, "# {}\n", md(g.name));
    if !g.description.is_empty() {
        let _ = writeln!(out, "{}\n", md(g.description.trim()));
    }
    if let Some(r) = g.rows.first() {
        let reps = repetitions_range(g);
        let _ = writeln!(
            out,
            "{}x{} pixels, {} threads, median of {} repetitions after {} warm-up. Each cell: **our median time** \
             (our ratio to {}: the median of the per-round ratios, with its order-statistic interval{}) and, where \
             the paper has the cell, *the paper's time (its ratio)*. CORRUPTED marks a cell whose image differs from \
             the reference.\n",
            r.width,
            r.height,
            r.threads,
            reps,
            r.warmup,
            md_code(&r.reference),
            r.ci_confidence.map(|c| format!(" at {:.1} %", 100.0 * c)).unwrap_or_default()
        );
    }
    out.push_str("| mode |");
    for m in &meshes {
        let r = first(m).expect("mesh has rows");
        let paper = r.paper_mesh.as_deref().map(|p| format!(" (paper: {})", md(p))).unwrap_or_default();
        let _ = write!(
            out,
            " {}{} <br> {} triangles, longest side {:.4}, {:.5} neighbors |",
            md(m),
            paper,
            r.triangles,
            r.longest_side_avg,
            r.neighbors_avg
        );
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(meshes.len()));
    out.push('\n');
    let mut header = vec!["mode".to_string()];
    for m in &meshes {
        for col in ["time_median_s", "ratio_vs_ref", "paper_time_s", "paper_ratio", "corrupted"] {
            header.push(format!("{m}_{col}"));
        }
    }
    let mut csv = vec![header];
    for mode in &modes {
        let Some(any) = g.rows.iter().find(|r| &r.mode == mode) else { continue };
        let _ = write!(out, "| {} |", md(&mode_title(any)));
        let mut line = vec![mode.clone()];
        for m in &meshes {
            match g.rows.iter().find(|r| &r.mesh == m && &r.mode == mode) {
                Some(r) => {
                    let mut cell = format!("**{} s**", fmt_s(r.time_median_s));
                    if r.mode != r.reference {
                        let (x, lo, hi) = (r.ratio_vs_ref, r.ratio_ci_low, r.ratio_ci_high);
                        let d = ratio_decimals(x);
                        let _ = write!(cell, " ({x:.d$}x, {lo:.d$}-{hi:.d$})");
                    }
                    if let Some(p) = r.paper_time_s {
                        let _ = write!(cell, " <br> *paper {} s", fmt_s(p));
                        if let (Some(pr), true) = (r.paper_ratio, r.mode_kind != "none") {
                            let _ = write!(cell, " ({pr:.2}x)");
                        }
                        cell.push('*');
                    }
                    if r.corrupted {
                        let _ = write!(
                            cell,
                            " <br> CORRUPTED: {} px ({:.2} %)",
                            r.pixels_differing,
                            100.0 * r.pixels_differing_fraction
                        );
                    }
                    let _ = write!(out, " {cell} |");
                    let o = |x: Option<f64>| x.map(|v| format!("{v}")).unwrap_or_default();
                    line.extend([
                        r.time_median_s.to_string(),
                        r.ratio_vs_ref.to_string(),
                        o(r.paper_time_s),
                        o(r.paper_ratio),
                        r.corrupted.to_string(),
                    ]);
                }
                None => {
                    out.push_str(" - |");
                    line.extend(std::iter::repeat_n(String::new(), 5));
                }
            }
        }
        out.push('\n');
        csv.push(line);
    }
    let csv = crate::results::folders::csv_table(&csv).map(|b| String::from_utf8_lossy(&b).into_owned());
    (out, csv.unwrap_or_default())
}

/// A Markdown grid of modes by meshes; `cell` writes one cell's contents (None: no such cell).
fn grid(g: &Group, cell: impl Fn(&SummaryRow) -> Option<String>) -> String {
    let meshes = distinct(g.rows.iter().map(|r| r.mesh.clone()));
    let modes = distinct(g.rows.iter().map(|r| r.mode.clone()));
    let mut s = String::from("| mode |");
    for m in &meshes {
        let _ = write!(s, " {} |", md(m));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(meshes.len()));
    s.push('\n');
    for mode in &modes {
        let _ = write!(s, "| {} |", md(mode));
        for m in &meshes {
            match g.rows.iter().find(|r| &r.mesh == m && &r.mode == mode).and_then(&cell) {
                Some(c) => {
                    let _ = write!(s, " {c} |");
                }
                None => s.push_str(" - |"),
            }
        }
        s.push('\n');
    }
    s
}

/// Image grid: each cell the render and, when corrupted, its enlarged difference image
/// (`zoomed`, from [`super::zoom`]; the plain difference image when there is none).
pub fn image_grid(
    dir: &std::path::Path,
    g: &Group,
    zoomed: &std::collections::HashMap<String, super::zoom::Zoomed>,
) -> String {
    grid(g, |r| {
        let mut c = if kept(dir, g, &r.image) {
            format!("![{} {}]({})", md(&r.mesh), md(&r.mode), md_url(&format!("{}{}", g.prefix, r.image)))
        } else {
            NOT_KEPT.to_string()
        };
        match zoomed.get(&r.image) {
            Some(z) => {
                let _ = write!(c, " ![difference, {}]({})", md(&z.what), md_url(&z.path));
            }
            None if kept(dir, g, &r.diff_image) => {
                let _ = write!(c, " ![difference]({})", md_url(&format!("{}{}", g.prefix, r.diff_image)));
            }
            None => {}
        }
        Some(c)
    })
}

/// Per-pixel test heatmaps, with the share of the reference's tests that remain.
pub fn tests_grid(dir: &std::path::Path, g: &Group) -> String {
    grid(g, |r| {
        (!r.tests_image.is_empty()).then(|| {
            let pct = 100.0 * r.tests_ratio_vs_ref;
            if kept(dir, g, &r.tests_image) {
                format!("![tests]({}) {pct:.1} %", md_url(&format!("{}{}", g.prefix, r.tests_image)))
            } else {
                format!("{NOT_KEPT} {pct:.1} %")
            }
        })
    })
}

/// What a grid shows for an image the folder does not keep (a committed copy).
pub const NOT_KEPT: &str = "(not kept)";

/// Whether image `rel` of group `g` is in the folder (a committed copy keeps no images).
pub fn kept(dir: &std::path::Path, g: &Group, rel: &str) -> bool {
    !rel.is_empty() && dir.join(format!("{}{rel}", g.prefix)).is_file()
}

/// Where the BVH overtakes each brute-force mode: the smallest mesh at which it is faster.
pub fn crossover_md(rows: &[SummaryRow]) -> String {
    let sizes = {
        let mut v = distinct(rows.iter().map(|r| r.triangles));
        v.sort();
        v
    };
    let time = |mode: &str, t: u64| rows.iter().find(|r| r.mode == mode && r.triangles == t).map(|r| r.time_median_s);
    let mut s = String::new();
    for mode in distinct(rows.iter().filter(|r| r.mode_kind != "bvh").map(|r| r.mode.clone())) {
        let (brute, label) = (&mode, md(&mode));
        let first = sizes.iter().find(|&&t| matches!((time("bvh", t), time(brute, t)), (Some(b), Some(x)) if b < x));
        match first {
            Some(t) => {
                let (b, x) = (time("bvh", *t).unwrap_or(0.0), time(brute, *t).unwrap_or(0.0));
                if Some(t) == sizes.first() {
                    let _ = writeln!(
                        s,
                        "- bvh is faster than {label} at every size of this run, already at {t} triangles ({b:.4} s \
                         against {x:.4} s): the crossover lies below the smallest mesh."
                    );
                } else {
                    let _ = writeln!(s, "- bvh overtakes {label} at {t} triangles ({b:.4} s against {x:.4} s).");
                }
            }
            None => {
                let _ = writeln!(s, "- bvh is not faster than {label} on any mesh of this run.");
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_ratio_keeps_two_significant_digits() {
        let f = |x: f64| format!("{x:.d$}", d = super::ratio_decimals(x));
        assert_eq!(f(0.38), "0.38");
        assert_eq!(f(1.83), "1.83");
        assert_eq!(f(0.054), "0.054");
        assert_eq!(f(0.0054), "0.0054");
        assert_eq!(f(0.0), "0.00");
        assert_eq!(f(f64::NAN), "NaN");
    }
}
