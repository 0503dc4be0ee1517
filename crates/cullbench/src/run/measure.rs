//! Measuring one mesh (a "group": all its cells run on one machine, so its ratios come from one
//! machine): pre-processing and one counting render per cell, warm-up renders of every cell, then
//! rounds that render every cell once (none, distance, none, distance, ...), the order rotated by
//! one each round so no cell always runs first. Every sample is kept. Nothing is written here.
//!
//! Each round also renders the first reference a second time as the *control* cell
//! (`none-control`): an A/A pair whose ratio must include 1; its interval is the run's noise floor.
//! The number of rounds is the experiment's `repetitions`, or, with `precision`, as many as it
//! takes every cell's (and the control's) 95 % ratio interval to get within +-precision of its
//! ratio, up to `max_repetitions` and the mesh's share of `time_budget_s` (Kalibera and Jones:
//! size the repetitions from the measured variance).

use super::plan::Plan;
use super::progress::Progress;
use crate::analysis::timing::{median, ratio_ci};
use crate::config::experiment::Experiment;
use crate::results::RawRow;
use anyhow::{Result, bail};
use std::time::Instant;
use tracer::{Frame, Mesh, PreparedMesh, Renderer, Scene};

/// What one mesh's group is measured with.
pub struct Group<'a> {
    pub exp: &'a Experiment,
    pub plan: &'a Plan,
    pub renderer: &'a Renderer,
    pub mesh: &'a Mesh,
    pub scene: &'a Scene,
    pub slug: &'a str,
    /// The condition the group runs under (its full test; its name is the slug's `@` part).
    pub condition: &'a crate::config::experiment::Condition,
    pub triangles: usize,
    pub progress: &'a Progress,
    /// How many meshes this run measures (each gets an even share of the time budget).
    pub meshes_to_run: usize,
}

/// One group's measurements, per cell in plan order.
pub struct Measured {
    /// The prepared mesh and its pre-processing time in seconds.
    pub preps: Preps,
    /// The counting render (counters, image, ID buffer, per-pixel tests).
    pub counted: Vec<Frame>,
    /// Timed render samples, seconds, in round order.
    pub samples: Vec<Vec<f64>>,
    /// The control cell's samples (the first reference timed again, in the same rounds).
    pub control: Vec<f64>,
    pub raw: Vec<RawRow>,
}

/// The label of the control cell of a reference (`none-control`).
pub fn control_label(reference: &str) -> String {
    format!("{reference}-control")
}

/// The relative half-width of the 95 % interval of `median(cell) / median(reference)`.
pub fn relative_half_width(reference: &[f64], cell: &[f64]) -> f64 {
    half_width_of(ratio_ci(reference, cell), median(cell) / median(reference))
}

/// The relative half-width of an interval `(lo, hi)` around `ratio`.
pub fn half_width_of((lo, hi): (f64, f64), ratio: f64) -> f64 {
    (hi - lo) / 2.0 / ratio
}

/// Whether every cell (and the control) is within the precision target.
fn precise_enough(g: &Group, samples: &[Vec<f64>], control: &[f64], target: f64) -> bool {
    let p = g.plan;
    let cells_ok = (0..p.cells.len())
        .filter(|&k| p.ref_of[k] != k)
        .all(|k| relative_half_width(&samples[p.ref_of[k]], &samples[k]) <= target);
    cells_ok && relative_half_width(&samples[0], control) <= target
}

/// A cell's pre-processing times in seconds: the first preparation (cold: fresh pages, the
/// thread pool waking) and the median of `repetitions` more, each built, timed and then dropped
/// (warm, as Embree's anchor times its builds: the median of repeated builds, the release not
/// timed).
#[derive(Clone, Copy, Debug)]
pub struct PrepTimes {
    pub cold_s: f64,
    pub median_s: f64,
}

/// Each cell's prepared mesh with its pre-processing times.
type Preps = Vec<(PreparedMesh, PrepTimes)>;

/// Pre-processing (timed on its own, once cold and `repetitions` times warm) and the counting
/// render of every cell.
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
        // In the renderer's pool: the parallel BVH build then runs on the experiment's threads,
        // as Embree's anchor builds on its `threads=T`; from the global pool its threads competed
        // with the renderer's, still spinning after the counting render.
        let prepare = || -> Result<PreparedMesh> {
            g.renderer.install(|| {
                let mut prep = PreparedMesh::with_options(g.mesh, *mode, *kernel, g.condition.triangle_test)
                    .map_err(anyhow::Error::msg)?;
                if let (true, Some(isa)) = (kernel.is_simd(), exp.simd_isa) {
                    prep.set_simd_isa(isa).map_err(anyhow::Error::msg)?;
                }
                Ok(prep)
            })
        };
        let t0 = Instant::now();
        let prep = prepare()?;
        let cold_s = t0.elapsed().as_secs_f64();
        counted.push(g.renderer.render(g.scene, g.mesh, &prep, true));
        let mut warm = Vec::with_capacity(exp.repetitions as usize);
        for _ in 0..exp.repetitions {
            let t0 = Instant::now();
            let again = std::hint::black_box(prepare()?);
            warm.push(t0.elapsed().as_secs_f64());
            // Freed outside the timing, as the anchor stops its clock at the commit.
            drop(again);
        }
        let median_s = if warm.is_empty() { cold_s } else { median(&warm) };
        preps.push((prep, PrepTimes { cold_s, median_s }));
        g.progress.inc();
    }
    Ok((preps, counted))
}

/// Warm-up, then the interleaved, rotated timed rounds; each timed render is checked against the
/// cell's counting render.
pub fn measure(g: &Group) -> Result<Measured> {
    let (exp, plan, slug) = (g.exp, g.plan, g.slug);
    let (preps, counted) = prepare_and_count(g)?;
    // One frame for every timed render of the group (`Renderer::render_into`): its buffers are
    // allocated and touched once, in the warm-up, not inside a timing.
    let mut frame = counted[0].clone();
    for w in 0..exp.warmup {
        g.progress.msg(format!("{slug}: warm-up {}/{}", w + 1, exp.warmup));
        for (k, (prep, _)) in preps.iter().enumerate() {
            g.progress.detail(format!("{slug} {}: warm-up {}/{}", plan.labels[k], w + 1, exp.warmup));
            g.renderer.render_into(g.scene, g.mesh, prep, &mut frame);
            g.progress.inc();
        }
    }
    // Slots of a round: every cell, then the control (cell 0 timed again).
    let m = plan.cells.len();
    let slots = m + 1;
    let control_name = control_label(&plan.labels[0]);
    let mut samples = vec![Vec::new(); m];
    let mut control = Vec::new();
    let mut raw = Vec::new();
    let t_start = Instant::now();
    let budget_s = exp.precision.and_then(|p| p.time_budget_s).map(|b| b / g.meshes_to_run.max(1) as f64);
    let max_reps = exp.precision.map_or(exp.repetitions, |p| p.max_repetitions.max(exp.repetitions));
    let mut rep = 0u32;
    while rep < max_reps {
        if rep >= exp.repetitions {
            let Some(p) = exp.precision else { break };
            if precise_enough(g, &samples, &control, p.target)
                || budget_s.is_some_and(|b| t_start.elapsed().as_secs_f64() > b)
            {
                break;
            }
        }
        g.progress.msg(format!("{slug}: repetition {}/{}", rep + 1, exp.repetitions.max(rep + 1)));
        for pos in 0..slots {
            let slot = (pos + rep as usize) % slots;
            let k = if slot == m { 0 } else { slot };
            let label = if slot == m { &control_name } else { &plan.labels[k] };
            g.progress.detail(format!("{slug} {label}: repetition {}", rep + 1));
            let t0 = Instant::now();
            g.renderer.render_into(g.scene, g.mesh, &preps[k].0, &mut frame);
            let dt = t0.elapsed().as_secs_f64();
            if frame.rgb != counted[k].rgb {
                bail!("internal error: {slug} {label}: the timed render differs from the counting render");
            }
            if slot == m {
                control.push(dt)
            } else {
                samples[k].push(dt)
            }
            raw.push(RawRow {
                experiment: exp.name.clone(),
                mesh: slug.to_string(),
                mode: label.clone(),
                angle_deg: if slot == m { None } else { plan.cells[k].0.angle_deg() },
                width: exp.width,
                height: exp.height,
                threads: g.renderer.threads(),
                repetition: rep,
                position: pos as u32,
                time_s: dt,
            });
            g.progress.inc();
        }
        rep += 1;
    }
    Ok(Measured { preps, counted, samples, control, raw })
}
