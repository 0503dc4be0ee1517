//! Measuring one mesh (a "group": all its cells run on one machine, so its ratios come from one
//! machine): pre-processing and one counting render per cell, warm-up renders of every cell, then
//! rounds that render every cell once (none, distance, none, distance, ...), the order rotated by
//! one each round so no cell always runs first. Every sample is kept. Nothing is written here.
//! With `passes = P`, a round times that order P times over and keeps each slot's fastest pass
//! as its sample: noise that only slows a render (another process, a host taking the core) is
//! dropped unless it hits all P passes, at P times the round's cost.
//!
//! Each round also renders the first reference a second time as the *control* cell
//! (`none-control`): an A/A pair whose ratio must include 1; its interval is the run's noise floor.
//! The number of rounds is the experiment's `repetitions`, or, with `precision`, as many as it
//! takes every judged quantity (each cell's ratio, the control's, each cell's time against the
//! yardstick) to be detectable at +-precision against an equal run, up to `max_repetitions` and
//! the mesh's share of `time_budget_s` (Kalibera and Jones: size the repetitions from the
//! measured variance).

use super::plan::Plan;
use super::progress::Progress;
use super::yardstick::{LoadMeter, Yardstick};
use crate::analysis::timing::median;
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
    /// The yardstick's samples, one per round (`run::yardstick`).
    pub yardstick: Vec<f64>,
    pub raw: Vec<RawRow>,
}

pub use crate::results::labels::YARDSTICK;

/// The label of the control cell of a reference (`none-control`).
pub fn control_label(reference: &str) -> String {
    format!("{reference}-control")
}

/// Whether every quantity a comparison judges would be told apart from an equal run by a change
/// of `target` or more (`analysis::cells::detectable_change`, at `alpha`, the level of one test
/// of a comparison of the whole run): each cell's ratio to its reference (`ref_of[k] == k` for a
/// reference), the control's, and every cell's time against the yardstick (reference cells are
/// judged by it). The `precision` of an experiment. Without yardstick samples (a run cut short
/// before any round) only the ratios count.
fn precise_enough(
    ref_of: &[usize],
    samples: &[Vec<f64>],
    control: &[f64],
    yardstick: &[f64],
    alpha: f64,
    target: f64,
) -> bool {
    use crate::analysis::cells::{TAU_FLOOR_TIME, detectable_change};
    use crate::analysis::estimate::{TAU_FLOOR, locate};
    let ok = |reference: &[f64], cell: &[f64], tau: f64| {
        let logs: Vec<f64> = cell.iter().zip(reference).map(|(c, r)| (c / r).ln()).collect();
        locate(&logs).is_some_and(|l| l.n >= 3 && detectable_change(&l, tau, alpha) <= target)
    };
    let ratios =
        (0..samples.len()).filter(|&k| ref_of[k] != k).all(|k| ok(&samples[ref_of[k]], &samples[k], TAU_FLOOR))
            && ok(&samples[0], control, TAU_FLOOR);
    ratios && (yardstick.is_empty() || samples.iter().all(|s| ok(yardstick, s, TAU_FLOOR_TIME)))
}

/// The level `precision` is judged at: one test of a comparison of the whole run.
fn precision_alpha(exp: &Experiment, plan: &Plan) -> f64 {
    crate::analysis::cells::alpha_one(plan.cells.len() * exp.groups().len())
}

/// A warning when `precision` asks for less than any number of rounds can give: a time's
/// detectable change cannot go below its between-run floor's (`TAU_FLOOR_TIME` in each run) at
/// the run's level, so such a run goes on to `max_repetitions` or its time budget.
pub fn unreachable_precision(exp: &Experiment, plan: &Plan) -> Option<String> {
    use crate::analysis::cells::TAU_FLOOR_TIME;
    let target = exp.precision?.target;
    let alpha = precision_alpha(exp, plan);
    let least = crate::analysis::estimate::detectable(std::f64::consts::SQRT_2 * TAU_FLOOR_TIME, alpha).exp_m1();
    (target < least).then(|| {
        format!(
            "{}: key `precision` = {target}: no number of rounds reaches it for times against the yardstick (at \
             least {:.1} % with {} cells); rounds are added until `max_repetitions` or `time_budget_s`",
            exp.file.display(),
            100.0 * least,
            plan.cells.len() * exp.groups().len()
        )
    })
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

/// The most renders one sample may batch (a render of a few microseconds would otherwise ask
/// for millions).
pub const MAX_ITERATIONS: u32 = 100_000;

/// Renders per sample for a render of `t` seconds to last at least `min_s`.
pub fn iterations_for(t: f64, min_s: f64) -> u32 {
    if !(t > 0.0) || min_s <= 0.0 { 1 } else { ((min_s / t).ceil() as u32).clamp(1, MAX_ITERATIONS) }
}

/// What a slot of a round times.
#[derive(Clone, Copy, PartialEq)]
enum Slot {
    Cell(usize),
    /// The first reference timed again: the A/A control.
    Control,
    Yardstick,
}

/// The warm-up renders, then the iterations per sample of each cell (from one more render of
/// each) and of the yardstick (from one more run).
fn warm_up(g: &Group, preps: &Preps, frame: &mut Frame, yard: &mut Yardstick) -> (Vec<u32>, u32) {
    let (exp, plan, slug) = (g.exp, g.plan, g.slug);
    for w in 0..exp.warmup {
        g.progress.msg(format!("{slug}: warm-up {}/{}", w + 1, exp.warmup));
        for (k, (prep, _)) in preps.iter().enumerate() {
            g.progress.detail(format!("{slug} {}: warm-up {}/{}", plan.labels[k], w + 1, exp.warmup));
            g.renderer.render_into(g.scene, g.mesh, prep, frame);
            g.progress.inc();
        }
    }
    let iters: Vec<u32> = preps
        .iter()
        .map(|(prep, _)| {
            let t0 = Instant::now();
            g.renderer.render_into(g.scene, g.mesh, prep, frame);
            iterations_for(t0.elapsed().as_secs_f64(), exp.min_sample_s)
        })
        .collect();
    // The yardstick's samples are four times longer: it is timed once a round for every cell of
    // the group, so its own noise must be the smaller.
    let yard_iters = iterations_for(yard.time(g.renderer), 4.0 * exp.min_sample_s);
    (iters, yard_iters)
}

/// One timed pass of a slot: `n` renders (or yardstick runs), seconds per render, and whether
/// a cell's last render gave its counting render's image (the yardstick's: true).
fn time_slot(
    g: &Group,
    slot: Slot,
    n: u32,
    preps: &Preps,
    counted: &[Frame],
    frame: &mut Frame,
    yard: &mut Yardstick,
) -> (f64, bool) {
    let t0 = Instant::now();
    let same = match slot {
        Slot::Yardstick => {
            for _ in 0..n {
                yard.time(g.renderer);
            }
            true
        }
        Slot::Cell(_) | Slot::Control => {
            let k = if let Slot::Cell(k) = slot { k } else { 0 };
            for _ in 0..n {
                g.renderer.render_into(g.scene, g.mesh, &preps[k].0, frame);
            }
            frame.rgb == counted[k].rgb
        }
    };
    (t0.elapsed().as_secs_f64() / n as f64, same)
}

/// Warm-up, the iteration count of each cell (its samples last at least `min_sample_s`), then
/// the interleaved, rotated timed rounds: every cell, the control and the yardstick once per
/// round (each the fastest of the experiment's `passes`), the order rotated by one each round;
/// the round's load (other processes' CPU) recorded on its rows. Each timed render is checked
/// against the cell's counting render.
pub fn measure(g: &Group) -> Result<Measured> {
    let (exp, plan, slug) = (g.exp, g.plan, g.slug);
    let (preps, counted) = prepare_and_count(g)?;
    // One frame for every timed render of the group (`Renderer::render_into`): its buffers are
    // allocated and touched once, in the warm-up, not inside a timing.
    let mut frame = counted[0].clone();
    let mut yard = Yardstick::new(g.renderer.threads());
    let (iters, yard_iters) = warm_up(g, &preps, &mut frame, &mut yard);
    if super::instructions::wanted() {
        // Under callgrind (`ab --metric instructions`): one more render of each cell, counted.
        for (k, (prep, _)) in preps.iter().enumerate() {
            super::instructions::count(&format!("{slug} {}", plan.labels[k]), || {
                g.renderer.render_into(g.scene, g.mesh, prep, &mut frame);
            });
        }
    }
    let m = plan.cells.len();
    let slots: Vec<Slot> = (0..m).map(Slot::Cell).chain([Slot::Control, Slot::Yardstick]).collect();
    let control_name = control_label(&plan.labels[0]);
    let mut samples = vec![Vec::new(); m];
    let mut control = Vec::new();
    let mut yardstick = Vec::new();
    let mut raw = Vec::new();
    let t_start = Instant::now();
    let budget_s = exp.precision.and_then(|p| p.time_budget_s).map(|b| b / g.meshes_to_run.max(1) as f64);
    let max_reps = exp.precision.map_or(exp.repetitions, |p| p.max_repetitions.max(exp.repetitions));
    let alpha = precision_alpha(exp, plan);
    let mut rep = 0u32;
    while rep < max_reps {
        if rep >= exp.repetitions {
            let Some(p) = exp.precision else { break };
            if precise_enough(&plan.ref_of, &samples, &control, &yardstick, alpha, p.target)
                || budget_s.is_some_and(|b| t_start.elapsed().as_secs_f64() > b)
            {
                break;
            }
        }
        g.progress.msg(format!("{slug}: repetition {}/{}", rep + 1, exp.repetitions.max(rep + 1)));
        let meter = LoadMeter::start();
        let first_row = raw.len();
        // Each pass times every slot in the round's order; a slot keeps its fastest pass.
        let mut best = vec![f64::INFINITY; slots.len()];
        let slot_at = |pos: usize| {
            let slot = slots[(pos + rep as usize) % slots.len()];
            let (label, n) = match slot {
                Slot::Cell(k) => (plan.labels[k].as_str(), iters[k]),
                Slot::Control => (control_name.as_str(), iters[0]),
                Slot::Yardstick => (YARDSTICK, yard_iters),
            };
            (slot, label, n)
        };
        for pass in 0..exp.passes {
            for (pos, b) in best.iter_mut().enumerate() {
                let (slot, label, n) = slot_at(pos);
                let of = if exp.passes > 1 { format!(", pass {}/{}", pass + 1, exp.passes) } else { String::new() };
                g.progress.detail(format!("{slug} {label}: repetition {}{of}", rep + 1));
                let (dt, same) = time_slot(g, slot, n, &preps, &counted, &mut frame, &mut yard);
                if !same {
                    bail!("internal error: {slug} {label}: the timed render differs from the counting render");
                }
                *b = b.min(dt);
            }
        }
        for (pos, &dt) in best.iter().enumerate() {
            let (slot, label, n) = slot_at(pos);
            match slot {
                Slot::Cell(k) => samples[k].push(dt),
                Slot::Control => control.push(dt),
                Slot::Yardstick => yardstick.push(dt),
            }
            raw.push(RawRow {
                experiment: exp.name.clone(),
                mesh: slug.to_string(),
                mode: label.to_string(),
                angle_deg: if let Slot::Cell(k) = slot { plan.cells[k].0.angle_deg() } else { None },
                width: exp.width,
                height: exp.height,
                threads: g.renderer.threads(),
                repetition: rep,
                position: pos as u32,
                time_s: dt,
                iterations: n,
                load_cores: None,
                passes: exp.passes,
            });
            if slot != Slot::Yardstick {
                g.progress.inc();
            }
        }
        let load = meter.cores();
        for r in &mut raw[first_row..] {
            r.load_cores = load.is_finite().then_some(load);
        }
        rep += 1;
    }
    Ok(Measured { preps, counted, samples, control, yardstick, raw })
}

#[cfg(test)]
mod tests {
    use super::{precise_enough, unreachable_precision};
    use crate::analysis::cells::alpha_one;
    use crate::config::experiment::Experiment;
    use crate::run::plan::Plan;
    use std::path::Path;
    use tracer::rng::SplitMix64;

    /// `n` rounds of a reference (cell 0) and a cell at half its time, both following one
    /// per-round machine speed (the noise ratios cancel), with `cell_noise` of their own; and a
    /// yardstick with `yard_noise` of its own on top of the machine's speed.
    fn rounds(n: usize, cell_noise: f64, yard_noise: f64) -> (Vec<Vec<f64>>, Vec<f64>, Vec<f64>) {
        let mut rng = SplitMix64::new(7);
        let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let (mut samples, mut control, mut yard) = (vec![Vec::new(), Vec::new()], Vec::new(), Vec::new());
        for _ in 0..n {
            let speed = 1.0 + 0.1 * u();
            samples[0].push(speed * (1.0 + cell_noise * u()));
            samples[1].push(0.5 * speed * (1.0 + cell_noise * u()));
            control.push(speed * (1.0 + cell_noise * u()));
            yard.push(0.2 * speed * (1.0 + yard_noise * u()));
        }
        (samples, control, yard)
    }

    #[test]
    fn precision_asks_for_more_rounds_while_any_judged_quantity_is_wide() {
        let alpha = alpha_one(35);
        let ref_of = [0, 0];
        // Quiet ratios and a quiet yardstick: 8 rounds see 5 %.
        let (s, c, y) = rounds(8, 0.004, 0.004);
        assert!(precise_enough(&ref_of, &s, &c, &y, alpha, 0.05));
        // Quiet ratios, but the times against the yardstick move by 12 % a round: a reference
        // cell is judged by its time, so 8 rounds are not enough (ratios alone said they were).
        let (s, c, y) = rounds(8, 0.004, 0.24);
        assert!(!precise_enough(&ref_of, &s, &c, &y, alpha, 0.05));
        assert!(precise_enough(&ref_of, &s, &c, &[], alpha, 0.05), "without a yardstick the ratios decide");
        // A wide ratio.
        let (s, c, y) = rounds(8, 0.24, 0.004);
        assert!(!precise_enough(&ref_of, &s, &c, &y, alpha, 0.05));
        // Two rounds never are.
        let (s, c, y) = rounds(2, 0.0, 0.0);
        assert!(!precise_enough(&ref_of, &s, &c, &y, alpha, 0.05));
    }

    #[test]
    fn a_precision_below_the_time_floor_is_warned_about() {
        let exp = |precision: f64| {
            let text = format!(
                "meshes = [\"generated:sphere:200\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\n\
                 reference = \"none\"\nprecision = {precision}\n"
            );
            Experiment::parse(Path::new("experiments/p.toml"), text.as_bytes(), false).unwrap()
        };
        let e = exp(0.05);
        assert_eq!(unreachable_precision(&e, &Plan::new(&e)), None);
        let e = exp(0.02);
        let w = unreachable_precision(&e, &Plan::new(&e)).expect("2 % is below what times can reach");
        assert!(w.contains("no number of rounds reaches it") && w.contains("2 cells"), "{w}");
    }
}
