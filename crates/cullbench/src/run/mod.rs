//! The experiment runner: measurement only. For each mesh of an experiment, every cell timed
//! interleaved, counted in a separate pass, diffed against its reference and written row by row;
//! it never writes Markdown (the report layer does, from what this writes).
//!
//! 1. [`plan`]: the cells, their references and labels, the meshes left to run;
//! 2. [`folder`]: the manifest, and with `--resume` the rows already in the folder;
//! 3. per mesh, [`measure`] (pre-processing, counting pass, warm-up, rotated rounds), then
//!    [`summarise`] (rows and PNGs) and [`cost_model`];
//! 4. the group's rows are added to raw.csv and summary.csv, each rewritten whole (temp file and
//!    rename). An interrupted run loses at most the group in progress; `--resume` skips groups
//!    already in summary.csv.

pub mod child;
pub mod cost_model;
pub mod engine;
pub mod folder;
pub mod instructions;

/// Set (to anything) by `cullbench ab` in each sample's environment: the run measures and writes
/// its raw.csv and summary.csv, but not the cost model's calibration (a second of timed renders
/// per mesh) nor the tables, plots and report, which `ab` never reads (`cullbench report` writes
/// them later if wanted). An environment variable, not an option, so that `ab` can run builds
/// older than it: they ignore it.
pub const SAMPLE_ONLY_ENV: &str = "CULLBENCH_AB_SAMPLE";

/// Whether this run is a sample of `ab` ([`SAMPLE_ONLY_ENV`], or counted under Valgrind).
pub fn sample_only() -> bool {
    std::env::var_os(SAMPLE_ONLY_ENV).is_some() || instructions::wanted()
}
pub mod measure;
pub mod plan;
pub mod progress;
pub mod provenance;
pub mod renders;
pub mod summarise;
pub mod yardstick;

use crate::analysis::cells::{aa_control, alpha_one};
use crate::config::experiment::Condition;
use crate::config::experiment::Experiment;
use crate::config::paper::PaperFigures;
use crate::config::scene_file::{self, SceneFile};
use crate::mesh::source;
use crate::results::atomic::{check_writable, remove_stale_temporaries};
use crate::results::{RawRow, SummaryRow, write_csv};
use anyhow::{Context, Result};
use measure::Group;
use plan::Plan;
use progress::Progress;
use std::path::PathBuf;
use tracer::Renderer;

pub struct RunOptions {
    pub out: PathBuf,
    pub resume: bool,
    /// Write into an `out` that holds other files (another run's): they are overwritten.
    pub overwrite: bool,
    pub quick: bool,
    /// `(k, n)`, 1-based `k`: run meshes `i` with `i % n == k - 1`.
    pub shard: Option<(usize, usize)>,
}

pub struct RunOutcome {
    pub rows: Vec<SummaryRow>,
    /// The run's manifest, as written at the end.
    pub manifest: crate::results::Manifest,
    /// Conservative cells that differ from the reference.
    pub conservative_failures: Vec<String>,
}

/// Where the scene around each mesh comes from, as messages name it.
fn scene_origin(c: &Condition) -> String {
    c.scene.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "default scene".into())
}

/// Each condition's scene description (read once).
fn scene_descs(exp: &Experiment) -> Result<Vec<Option<SceneFile>>> {
    exp.conditions.iter().map(|c| c.scene.as_deref().map(scene_file::read).transpose()).collect()
}

/// Every mesh file this run will use is loaded once before any timing, and the scene built around
/// it, so that a broken file late in the list fails the run now, not after an hour of finished
/// cells. (Generated meshes were checked with the experiment file.)
fn preflight(exp: &Experiment, todo: &[usize], descs: &[Option<SceneFile>]) -> Result<()> {
    let groups = exp.groups();
    for &gi in todo {
        let (mi, ci) = groups[gi];
        let (_, load_spec) = &exp.meshes[mi];
        if !load_spec.starts_with(source::GENERATED_PREFIX) {
            let key = || format!("{}: key `meshes[{mi}]`", exp.file.display());
            let mesh = source::load_mesh(load_spec).with_context(key)?;
            let (lo, hi) = mesh.bounds();
            let c = &exp.conditions[ci];
            scene_file::build(descs[ci].as_ref(), &scene_origin(c), lo, hi, exp.width, exp.height)
                .with_context(|| format!("{}: key `scene` ({})", exp.file.display(), scene_origin(c)))?;
        }
    }
    Ok(())
}

/// Refuses a shard that would hold no mesh group (it could never merge).
fn check_shard(exp: &Experiment, plan: &Plan, shard: Option<(usize, usize)>) -> Result<()> {
    if let Some((k, n)) = shard
        && !(0..plan.slugs.len()).any(|i| i % n == k - 1)
    {
        anyhow::bail!(
            "--shard {k}/{n}: {} has {} mesh groups, so shard {k} would hold none; use at most {} shards",
            exp.file.display(),
            plan.slugs.len(),
            plan.slugs.len()
        );
    }
    Ok(())
}

/// A warning when a conservative predicate runs with the camera farther from some triangle than
/// its margin covers (`tracer::cull::COVERED_REACH_RATIO`): exactness is then not promised,
/// and the image diff against `none` says whether pixels were lost.
pub fn reach_warning(
    scene: &tracer::Scene,
    mesh: &tracer::Mesh,
    mut modes: impl Iterator<Item = tracer::CullMode>,
) -> Option<String> {
    use tracer::cull::{COVERED_REACH_RATIO, farthest_in_longest_sides};
    if !modes.any(|m| m.is_predicate_cull()) {
        return None;
    }
    let far = farthest_in_longest_sides(scene.camera.look_from, &mesh.positions, &mesh.indices);
    (far > COVERED_REACH_RATIO).then(|| {
        format!(
            "the camera is {far:.0} longest sides from a triangle, beyond the {COVERED_REACH_RATIO:.0} the distance \
             and sphere tests' margin covers: they may lose pixels here (the diff against none shows it)"
        )
    })
}

/// What the run warns about before it times anything: a debug build, a `precision` no number of
/// rounds reaches.
fn start_warnings(exp: &Experiment, plan: &Plan, progress: &Progress) {
    if cfg!(debug_assertions) {
        progress.warn("debug build: timings are meaningless; build with --release");
    }
    if let Some(w) = measure::unreachable_precision(exp, plan) {
        progress.warn(&w);
    }
}

/// Measures `exp` into `opts.out`. The caller holds the folder's lock (`results::lock`) for the
/// run and its report, so a second run, `--resume` or `report` of the same folder meanwhile is
/// refused.
pub fn run(exp: &Experiment, opts: &RunOptions) -> Result<RunOutcome> {
    let out = &opts.out;
    crate::results::atomic::check_output_folders(out)?;
    check_writable(out)?;
    folder::check_out(opts)?;
    remove_stale_temporaries(out);
    let renderer = Renderer::new(exp.threads).context("cannot start the thread pool")?;
    let mut manifest = folder::start_manifest(exp, opts, renderer.threads());
    let (mut rows, mut raw) = folder::resume(exp, opts, &mut manifest)?;

    let paper = exp.paper.as_deref().map(PaperFigures::load).transpose()?;
    let descs = scene_descs(exp)?;
    let plan = Plan::new(exp);
    let todo = plan.todo(&rows, opts.shard);
    check_shard(exp, &plan, opts.shard)?;
    preflight(exp, &todo, &descs)?;
    if opts.overwrite && !opts.resume {
        folder::clear_for_overwrite(out)?;
    }
    crate::results::atomic::create_dir(&out.join("images"))?;
    let (summary_path, raw_path) = (out.join("summary.csv"), out.join("raw.csv"));
    manifest.write(out)?;
    if !opts.resume {
        write_csv::<SummaryRow>(&summary_path, &[])?;
        write_csv::<RawRow>(&raw_path, &[])?;
    }
    let per_mesh =
        plan.cells.len() as u64 * (1 + exp.warmup) as u64 + (plan.cells.len() as u64 + 1) * exp.repetitions as u64;
    let progress = Progress::new(per_mesh * todo.len() as u64);
    start_warnings(exp, &plan, &progress);

    let groups = exp.groups();
    for &gi in &todo {
        let (mi, ci) = groups[gi];
        let (spec, load_spec) = &exp.meshes[mi];
        let condition = &exp.conditions[ci];
        let slug = &plan.slugs[gi];
        // Drop any partial rows of this group (cannot happen with whole-group writes, but a
        // hand-edited folder must not produce duplicates).
        rows.retain(|r| &r.mesh != slug);
        raw.retain(|r| &r.mesh != slug);
        let (mesh, props) = source::load_with_properties(load_spec)?;
        mesh.warnings.iter().for_each(|w| progress.warn(w));
        let (lo, hi) = mesh.bounds();
        let mut scene = scene_file::build(descs[ci].as_ref(), &scene_origin(condition), lo, hi, exp.width, exp.height)?;
        if let Some(d) = condition.max_depth {
            scene.max_depth = d;
        }
        let far = reach_warning(&scene, &mesh, plan.cells.iter().map(|c| c.0));
        far.iter().for_each(|w| progress.warn(&format!("{slug}: {w}")));
        let g = Group {
            exp,
            plan: &plan,
            renderer: &renderer,
            mesh: &mesh,
            scene: &scene,
            slug,
            condition,
            triangles: props.triangles,
            progress: &progress,
            meshes_to_run: todo.len(),
        };
        let measured = measure::measure(&g)?;
        let mut group_rows = summarise::summarise(&g, &measured, &props, spec, paper.as_ref(), out)?;
        // A sample of `ab` reads the summary's times or counts only (and under Valgrind the
        // times are not the machine's): the cost model's timed calibration is left out.
        if !sample_only() {
            cost_model::add_costs(&g, &mut group_rows);
        }
        rows.extend(group_rows);
        raw.extend(measured.raw);
        write_csv(&raw_path, &raw)?;
        write_csv(&summary_path, &rows)?;
        progress.msg(format!("{slug}: done ({} cells)", plan.cells.len()));
    }
    progress.finish();

    rows.sort_by_key(|r| plan.order(r));
    write_csv(&summary_path, &rows)?;
    manifest.precision_target = exp.precision.map(|p| p.target);
    manifest.noise_floor = None;
    manifest.aa_control = aa_control(&raw, alpha_one(rows.len()));
    if let Some(c) = manifest.aa_control.filter(|c| c.busy_rounds > 0) {
        progress.warn(&format!(
            "the machine was busy: {} of {} rounds ran beside another process's load (left out of the estimates \
             where enough rounds remain)",
            c.busy_rounds, c.rounds
        ));
    }
    manifest.finished = provenance::now_rfc3339();
    manifest.write(out)?;
    let conservative_failures = rows
        .iter()
        .filter(|r| r.conservative_failure())
        .map(|r| format!("{} {}: {} pixels differ", r.mesh, r.mode, r.pixels_differing))
        .collect();
    Ok(RunOutcome { rows, manifest, conservative_failures })
}
