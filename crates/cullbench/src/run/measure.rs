//! Measuring one mesh (a "group": all its cells run on one machine, so its ratios come from one
//! machine): pre-processing and one counting render per cell, warm-up renders of every cell, then
//! `repetitions` rounds that render every cell once (none, distance, none, distance, ...), the
//! order rotated by one each round so no cell always runs first. Every sample is kept. Nothing is
//! written here.

use super::plan::Plan;
use super::progress::Progress;
use crate::config::experiment::Experiment;
use crate::results::RawRow;
use anyhow::{Result, bail};
use std::time::Instant;
use tracer::{Frame, Kernel, Mesh, PreparedMesh, Renderer, Scene};

/// What one mesh's group is measured with.
pub struct Group<'a> {
    pub exp: &'a Experiment,
    pub plan: &'a Plan,
    pub renderer: &'a Renderer,
    pub mesh: &'a Mesh,
    pub scene: &'a Scene,
    pub slug: &'a str,
    pub triangles: usize,
    pub progress: &'a Progress,
}

/// One group's measurements, per cell in plan order.
pub struct Measured {
    /// The prepared mesh and its pre-processing time in seconds.
    pub preps: Preps,
    /// The counting render (counters, image, ID buffer, per-pixel tests).
    pub counted: Vec<Frame>,
    /// Timed render samples, seconds, in round order.
    pub samples: Vec<Vec<f64>>,
    pub raw: Vec<RawRow>,
}

/// Each cell's prepared mesh with its pre-processing time in seconds.
type Preps = Vec<(PreparedMesh, f64)>;

/// Pre-processing (timed on its own) and the counting render of every cell.
fn prepare_and_count(g: &Group) -> Result<(Preps, Vec<Frame>)> {
    let (exp, plan) = (g.exp, g.plan);
    g.progress.msg(format!(
        "{} ({} triangles): pre-processing and counting pass, {} cells",
        g.slug,
        g.triangles,
        plan.cells.len()
    ));
    let mut preps = Vec::new();
    let mut counted = Vec::new();
    for (k, (mode, kernel)) in plan.cells.iter().enumerate() {
        g.progress.detail(format!("{} {}: counting pass", g.slug, plan.labels[k]));
        let t0 = Instant::now();
        let mut prep =
            PreparedMesh::with_options(g.mesh, *mode, *kernel, exp.triangle_test).map_err(anyhow::Error::msg)?;
        if let (Kernel::Simd, Some(isa)) = (*kernel, exp.simd_isa) {
            prep.set_simd_isa(isa).map_err(anyhow::Error::msg)?;
        }
        let pre_s = t0.elapsed().as_secs_f64();
        counted.push(g.renderer.render(g.scene, g.mesh, &prep, true));
        preps.push((prep, pre_s));
        g.progress.inc();
    }
    Ok((preps, counted))
}

/// Warm-up, then the interleaved, rotated timed rounds; each timed render is checked against the
/// cell's counting render.
pub fn measure(g: &Group) -> Result<Measured> {
    let (exp, plan, slug) = (g.exp, g.plan, g.slug);
    let (preps, counted) = prepare_and_count(g)?;
    for w in 0..exp.warmup {
        g.progress.msg(format!("{slug}: warm-up {}/{}", w + 1, exp.warmup));
        for (k, (prep, _)) in preps.iter().enumerate() {
            g.progress.detail(format!("{slug} {}: warm-up {}/{}", plan.labels[k], w + 1, exp.warmup));
            g.renderer.render(g.scene, g.mesh, prep, false);
            g.progress.inc();
        }
    }
    let m = plan.cells.len();
    let mut samples = vec![Vec::new(); m];
    let mut raw = Vec::new();
    for rep in 0..exp.repetitions {
        g.progress.msg(format!("{slug}: repetition {}/{}", rep + 1, exp.repetitions));
        for pos in 0..m {
            let k = (pos + rep as usize) % m;
            g.progress.detail(format!("{slug} {}: repetition {}/{}", plan.labels[k], rep + 1, exp.repetitions));
            let t0 = Instant::now();
            let f = g.renderer.render(g.scene, g.mesh, &preps[k].0, false);
            let dt = t0.elapsed().as_secs_f64();
            if f.rgb != counted[k].rgb {
                bail!("internal error: {slug} {}: the timed render differs from the counting render", plan.labels[k]);
            }
            samples[k].push(dt);
            raw.push(RawRow {
                experiment: exp.name.clone(),
                mesh: slug.to_string(),
                mode: plan.labels[k].clone(),
                angle_deg: plan.cells[k].0.angle_deg(),
                width: exp.width,
                height: exp.height,
                threads: g.renderer.threads(),
                repetition: rep,
                position: pos as u32,
                time_s: dt,
            });
            g.progress.inc();
        }
    }
    Ok(Measured { preps, counted, samples, raw })
}
