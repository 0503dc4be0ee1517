//! `cullbench report --renders`: a run folder's renders, difference and test heatmaps made
//! again. A committed copy of a run keeps its CSVs, manifests, reports and figures, not its
//! images (results/ has a size budget, issue 32); renders are deterministic, so the images made
//! again are the run's own. Each cell is counted first and its counters checked against
//! summary.csv: a build whose work differs from the run's is refused, not drawn.
//!
//! The experiment file is the one the manifest names (relative to the working folder, as the
//! run recorded it), and only when its SHA-256 is the one that ran.

use super::plan::Plan;
use super::{scene_descs, scene_origin};
use crate::analysis::image_diff;
use crate::config::experiment::Experiment;
use crate::config::scene_file;
use crate::mesh::source;
use crate::results::{Manifest, SummaryRow};
use anyhow::{Context, Result, bail};
use std::path::Path;
use tracer::{PreparedMesh, Renderer};

/// Makes the images of every cell of run folder `dir` (its manifest `m`, its rows `rows`) that
/// summary.csv names and the folder lacks; returns how many cells were drawn.
pub fn remake(dir: &Path, m: &Manifest, rows: &[SummaryRow]) -> Result<usize> {
    let file = Path::new(&m.experiment_file);
    let exp = Experiment::load(file, m.quick)
        .with_context(|| format!("{}: cannot remake the renders from {}", dir.display(), file.display()))?;
    if exp.file_sha256 != m.experiment_sha256 {
        bail!(
            "{}: cannot remake the renders: {} is not the experiment file that ran (its SHA-256 differs); check out \
             commit {} and run from the repository root",
            dir.display(),
            file.display(),
            crate::results::escape::excerpt(&m.commit, 40)
        );
    }
    let missing = |r: &SummaryRow| {
        [&r.image, &r.diff_image, &r.tests_image].iter().any(|p| !p.is_empty() && !dir.join(p.as_str()).is_file())
    };
    if !rows.iter().any(missing) {
        return Ok(0);
    }
    crate::results::atomic::create_dir(&dir.join("images"))?;
    let renderer = Renderer::new(exp.threads).context("cannot start the thread pool")?;
    let plan = Plan::new(&exp);
    let descs = scene_descs(&exp)?;
    let mut drawn = 0;
    for (gi, &(mi, ci)) in exp.groups().iter().enumerate() {
        let slug = &plan.slugs[gi];
        let group: Vec<&SummaryRow> = rows.iter().filter(|r| &r.mesh == slug).collect();
        if !group.iter().any(|r| missing(r)) {
            continue;
        }
        let condition = &exp.conditions[ci];
        let (mesh, _) = source::load_with_properties(&exp.meshes[mi].1)?;
        let (lo, hi) = mesh.bounds();
        let mut scene = scene_file::build(descs[ci].as_ref(), &scene_origin(condition), lo, hi, exp.width, exp.height)?;
        if let Some(d) = condition.max_depth {
            scene.max_depth = d;
        }
        eprintln!("cullbench: {}: drawing {} cells", crate::results::escape::terminal(slug), plan.cells.len());
        let mut frames = Vec::new();
        for (mode, kernel) in &plan.cells {
            let prep = renderer.install(|| -> Result<PreparedMesh> {
                let mut prep = PreparedMesh::with_options(&mesh, *mode, *kernel, condition.triangle_test)
                    .map_err(anyhow::Error::msg)?;
                if let (true, Some(isa)) = (kernel.is_simd(), exp.simd_isa) {
                    prep.set_simd_isa(isa).map_err(anyhow::Error::msg)?;
                }
                Ok(prep)
            })?;
            frames.push(renderer.render(&scene, &mesh, &prep, true));
        }
        let max_tests = frames[0].triangle_tests_per_pixel.as_ref().and_then(|t| t.iter().copied().max()).unwrap_or(1);
        for (k, label) in plan.labels.iter().enumerate() {
            let Some(row) = group.iter().find(|r| &r.mode == label) else { continue };
            let f = &frames[k];
            let mut again = (*row).clone();
            again.set_counters(&f.counters.unwrap_or_default());
            let changed = crate::analysis::compare::changed_counters(row, &again);
            if !changed.is_empty() {
                bail!(
                    "{}: {slug} {label}: this build's render does the work differently from the run's ({}); build \
                     commit {} to remake its images",
                    dir.display(),
                    changed.join(", "),
                    crate::results::escape::excerpt(&m.commit, 40)
                );
            }
            let reference = &frames[plan.ref_of[k]];
            let d = image_diff::diff(reference, f)?;
            if d.pixels_differing != row.pixels_differing {
                bail!(
                    "{}: {slug} {label}: {} pixels differ from the reference here, {} in the run",
                    dir.display(),
                    d.pixels_differing,
                    row.pixels_differing
                );
            }
            let name = format!("{slug}__{label}");
            let made = super::summarise::write_images(dir, &name, reference, f, &d, max_tests)?;
            if made != (row.image.clone(), row.diff_image.clone(), row.tests_image.clone()) {
                bail!(
                    "{}: {slug} {label}: the images named in summary.csv are not the ones a run writes",
                    dir.display()
                );
            }
            drawn += 1;
        }
    }
    Ok(drawn)
}
