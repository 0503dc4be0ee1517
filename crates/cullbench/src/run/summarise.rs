//! One group's summary rows: per cell, timing statistics, counters, the image diff against its
//! reference, measurement warnings, the paper's figures, and the cell's PNGs (render, difference
//! heatmap when it differs, per-pixel test heatmap) written into the run folder.

use super::measure::{Group, Measured};
use crate::analysis::cells::{alpha_one, apply, cell_stats};
use crate::analysis::image_diff::{self, ImageDiff};
use crate::analysis::timing::{mad, median};
use crate::config::paper::PaperFigures;
use crate::mesh::properties::MeshProperties;
use crate::results::SummaryRow;
use crate::results::atomic::save_png;
use anyhow::Result;
use std::path::Path;
use tracer::{CullMode, Frame};

/// The cell's PNGs (paths relative to the run folder): render, diff heatmap (empty when
/// identical), test heatmap (empty without per-pixel counts).
pub(super) fn write_images(
    out: &Path,
    name: &str,
    reference: &Frame,
    f: &Frame,
    d: &ImageDiff,
    max_tests: u32,
) -> Result<(String, String, String)> {
    let image = format!("images/{name}.png");
    save_png(&out.join(&image), &image_diff::to_image(f))?;
    let diff_image = if d.pixels_differing > 0 {
        let p = format!("images/{name}__diff.png");
        save_png(&out.join(&p), &image_diff::diff_heatmap(reference, f))?;
        p
    } else {
        String::new()
    };
    let tests_image = match image_diff::tests_heatmap(f, max_tests) {
        Some(img) => {
            let p = format!("images/{name}__tests.png");
            save_png(&out.join(&p), &img)?;
            p
        }
        None => String::new(),
    };
    Ok((image, diff_image, tests_image))
}

/// What a cell's samples say about how much to trust them (`busy`: rounds run while another
/// process loaded the machine).
pub fn timing_warnings(s: &[f64], busy: usize) -> Vec<String> {
    let med = median(s);
    let mut warnings = Vec::new();
    if busy > 0 {
        warnings.push(format!(
            "{busy} of {} rounds ran while other processes used over {} of a core: the machine was busy",
            s.len(),
            crate::results::limits::BUSY_CORES
        ));
    }
    if s.len() >= 3 && s[0] > 1.5 * median(&s[1..]) {
        warnings.push("first sample much slower than the rest: caches or clock ramp-up? add warm-up runs".into());
    }
    if med > 0.0 && mad(s) / med > 0.05 {
        warnings.push(format!("spread {:.0} % (MAD/median) is over 5 %: was the machine busy?", 100.0 * mad(s) / med));
    }
    if cfg!(debug_assertions) {
        warnings.push("debug build".into());
    }
    warnings
}

/// The summary rows of one measured group, in plan order.
pub fn summarise(
    g: &Group,
    m: &Measured,
    props: &MeshProperties,
    spec: &str,
    paper: Option<&PaperFigures>,
    out: &Path,
) -> Result<Vec<SummaryRow>> {
    let (exp, plan, slug) = (g.exp, g.plan, g.slug);
    let max_tests = m.counted[0].triangle_tests_per_pixel.as_ref().and_then(|t| t.iter().copied().max()).unwrap_or(1);
    let mut rows = Vec::new();
    for (k, (mode, kernel)) in plan.cells.iter().enumerate() {
        let rk = plan.ref_of[k];
        let (reference, f) = (&m.counted[rk], &m.counted[k]);
        let ref_counters = reference.counters.unwrap_or_default();
        let c = f.counters.unwrap_or_default();
        let d = image_diff::diff(reference, f)?;
        let label = &plan.labels[k];
        let name = format!("{slug}__{label}");
        let (image, diff_image, tests_image) = write_images(out, &name, reference, f, &d, max_tests)?;
        let stats = cell_stats(&m.raw, slug, label, &plan.labels[rk])
            .ok_or_else(|| anyhow::anyhow!("internal error: {slug} {label}: no samples"))?;
        let warnings = timing_warnings(&m.samples[k], stats.busy_rounds);
        for w in &warnings {
            g.progress.warn(&format!("{slug} {label}: {w}"));
        }
        let (paper_time_s, paper_ratio) = paper.map_or((None, None), |p| p.lookup(props.triangles as u64, mode));
        let mut row = SummaryRow {
            experiment: exp.name.clone(),
            mesh: slug.to_string(),
            mesh_spec: spec.to_string(),
            condition: g.condition.name.clone(),
            triangle_test: g.condition.triangle_test.name().to_string(),
            triangles: props.triangles as u64,
            vertices: props.vertices as u64,
            longest_side_avg: props.longest_side_avg,
            neighbors_avg: props.neighbors_avg,
            mode: label.clone(),
            mode_kind: mode.name().to_string(),
            angle_deg: mode.angle_deg(),
            angle_form: match mode {
                CullMode::Angle { form, .. } => Some(form.name().to_string()),
                _ => None,
            },
            kernel: kernel.name().to_string(),
            reference: plan.labels[rk].clone(),
            conservative: mode.is_conservative(),
            width: exp.width,
            height: exp.height,
            threads: g.renderer.threads(),
            warmup: exp.warmup,
            preprocess_s: m.preps[k].1.median_s,
            preprocess_cold_s: Some(m.preps[k].1.cold_s),
            tests_ratio_vs_ref: c.triangle_tests as f64 / ref_counters.triangle_tests.max(1) as f64,
            pixels_differing: d.pixels_differing,
            pixels_differing_fraction: d.pixels_differing_fraction,
            max_abs_diff: d.max_abs_diff,
            mean_abs_diff: d.mean_abs_diff,
            psnr_db: d.psnr_db,
            ssim: d.ssim,
            hit_id_mismatches: d.hit_id_mismatches,
            corrupted: d.pixels_differing > 0,
            paper_mesh: paper.and_then(|p| p.mesh_name(props.triangles as u64)).map(str::to_string),
            paper_time_s,
            paper_ratio,
            image,
            diff_image,
            tests_image,
            warnings: warnings.join("; "),
            image_sha256: image_diff::digest(&image_diff::to_image(f)),
            ..SummaryRow::default()
        };
        row.set_counters(&c);
        apply(&mut row, &stats, alpha_one(plan.cells.len() * g.exp.groups().len()));
        rows.push(row);
    }
    Ok(rows)
}
