//! The experiment runner: for each mesh, every mode of the experiment, timed interleaved, counted
//! in a separate pass, diffed against the reference, written row by row.
//!
//! Per mesh (a "group": all its modes run on one machine, so its ratios come from one machine):
//! 1. load the mesh and its statistics, build the scene (outside every timed region);
//! 2. per mode: pre-process (timed on its own), one counting render (counters, image, ID buffer,
//!    per-pixel tests), diff against the reference's counting render;
//! 3. warm-up renders of every mode, then `repetitions` rounds; each round renders every mode once
//!    (none, distance, none, distance, ...), the order rotated by one each round so no mode always
//!    runs first; every sample is kept;
//! 4. the group's rows are added to raw.csv and summary.csv, each rewritten whole (temp file and
//!    rename). An interrupted run loses at most the group in progress; `--resume` skips groups
//!    already in summary.csv.

use crate::diff::{self, ImageDiff};
use crate::experiment::{Experiment, cell_label};
use crate::manifest::{Manifest, now_rfc3339};
use crate::mesh_cmds::write_atomic;
use crate::paper::PaperFigures;
use crate::stats_math::{mad, median, ratio_ci};
use crate::{outputs, scene_file, source};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tracer::render::TriangleTest;
use tracer::{CullMode, Frame, Kernel, PreparedMesh, Renderer};

/// One timing sample.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RawRow {
    pub experiment: String,
    pub mesh: String,
    pub mode: String,
    pub angle_deg: Option<f32>,
    pub width: u32,
    pub height: u32,
    pub threads: usize,
    /// 0-based repetition (round) index.
    pub repetition: u32,
    /// Position of this render within its round (0 = first).
    pub position: u32,
    pub time_s: f64,
}

/// One cell (mesh x mode): flat, long format, units in the column names.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SummaryRow {
    pub experiment: String,
    pub mesh: String,
    pub mesh_spec: String,
    pub triangles: u64,
    pub vertices: u64,
    pub longest_side_avg: f64,
    pub neighbors_avg: f64,
    /// The mode's label: none, distance, angle-30, angle-30-cosine.
    pub mode: String,
    /// The mode's family: none, angle, distance.
    pub mode_kind: String,
    pub angle_deg: Option<f32>,
    pub angle_form: Option<String>,
    /// `scalar` or `simd` (`bvh` has one kernel, reported as scalar).
    pub kernel: String,
    pub reference: String,
    pub conservative: bool,
    pub width: u32,
    pub height: u32,
    pub threads: usize,
    pub repetitions: u32,
    pub warmup: u32,
    pub time_median_s: f64,
    pub time_min_s: f64,
    pub time_max_s: f64,
    pub time_mad_s: f64,
    pub ratio_vs_ref: f64,
    pub ratio_ci_low: f64,
    pub ratio_ci_high: f64,
    pub preprocess_s: f64,
    pub rays_total: u64,
    pub rays_primary: u64,
    pub rays_shadow: u64,
    pub rays_reflection: u64,
    pub rays_refraction: u64,
    pub cull_tests: u64,
    pub triangle_tests: u64,
    pub triangle_hits: u64,
    pub object_tests: u64,
    pub nodes_visited: u64,
    pub tests_ratio_vs_ref: f64,
    pub pixels_differing: u64,
    pub pixels_differing_fraction: f64,
    pub max_abs_diff: u8,
    pub mean_abs_diff: f64,
    pub psnr_db: f64,
    pub ssim: f64,
    pub hit_id_mismatches: u64,
    pub corrupted: bool,
    /// The paper's mesh of the same triangle count, when the experiment names a paper CSV.
    pub paper_mesh: Option<String>,
    pub paper_time_s: Option<f64>,
    pub paper_ratio: Option<f64>,
    pub image: String,
    pub diff_image: String,
    pub tests_image: String,
    /// Measurement warnings, separated by "; ".
    pub warnings: String,
    /// The cost model (scalar brute-force cells with the Möller–Trumbore test and reference
    /// `none`; see `tracer::calibrate`): this mode's predicate cost, the full test's cost on any
    /// triangle and on a triangle that passed the predicate, ns per (ray, triangle) on one thread,
    /// measured on this mesh after the timed rounds; and the predicted ratio to `none`,
    /// `(pred x cull_tests + full_after_pass x triangle_tests) / (full x triangle_tests of none)`.
    #[serde(default)]
    pub cost_pred_ns: Option<f64>,
    #[serde(default)]
    pub cost_full_ns: Option<f64>,
    #[serde(default)]
    pub cost_full_after_pass_ns: Option<f64>,
    #[serde(default)]
    pub predicted_ratio: Option<f64>,
}

pub struct RunOptions {
    pub out: PathBuf,
    pub resume: bool,
    pub quick: bool,
    /// `(k, n)`, 1-based `k`: run meshes `i` with `i % n == k - 1`.
    pub shard: Option<(usize, usize)>,
}

pub struct RunOutcome {
    pub rows: Vec<SummaryRow>,
    /// Conservative cells that differ from the reference.
    pub conservative_failures: Vec<String>,
}

/// A short file-name-safe name for a mesh spec: the file stem, or `sphere-N`.
pub fn mesh_slug(spec: &str) -> String {
    let base = match spec.strip_prefix(source::GENERATED_PREFIX) {
        Some(rest) => rest.replace(':', "-"),
        None => Path::new(spec).file_stem().and_then(|s| s.to_str()).unwrap_or("mesh").to_string(),
    };
    base.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

pub fn read_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("{}: cannot read", path.display()))?;
    r.deserialize().collect::<Result<Vec<T>, _>>().with_context(|| format!("{}: malformed CSV", path.display()))
}

pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
    write_atomic(path, &bytes)
}

/// Progress on a terminal (a bar with the current cell and an ETA), plain lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    fn new(total: u64) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} renders, ETA {eta}  {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Progress { bar }
    }
    fn msg(&self, s: String) {
        match &self.bar {
            Some(b) => b.set_message(s),
            None => eprintln!("cullbench: {s}"),
        }
    }
    /// Shown on the bar only (plain output prints phases, not every render).
    fn detail(&self, s: String) {
        if let Some(b) = &self.bar {
            b.set_message(s);
        }
    }
    fn inc(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
        }
    }
    fn warn(&self, s: &str) {
        match &self.bar {
            Some(b) => b.println(format!("cullbench: warning: {s}")),
            None => eprintln!("cullbench: warning: {s}"),
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

fn check_writable(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output folder", dir.display()))?;
    let probe = dir.join(".cullbench-write-test");
    std::fs::write(&probe, b"").with_context(|| format!("{}: the output folder is not writable", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Removes what an atomic write killed between writing and renaming left behind
/// (`summary.csv.tmp<pid>` and the like; see `write_atomic`).
fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let stale = ["summary.csv.tmp", "raw.csv.tmp", "manifest.toml.tmp"].iter().any(|p| {
            name.strip_prefix(p).is_some_and(|pid| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
        });
        if stale {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

pub fn run(exp: &Experiment, opts: &RunOptions) -> Result<RunOutcome> {
    let out = &opts.out;
    check_writable(out)?;
    remove_stale_temporaries(out);
    std::fs::create_dir_all(out.join("images"))?;
    let summary_path = out.join("summary.csv");
    let raw_path = out.join("raw.csv");
    let manifest_path = out.join("manifest.toml");
    let renderer = Renderer::new(exp.threads).context("cannot start the thread pool")?;

    let mut manifest = crate::manifest::machine();
    manifest.threads = renderer.threads();
    manifest.experiment = exp.name.clone();
    manifest.experiment_file = exp.file.display().to_string();
    manifest.experiment_sha256 = exp.file_sha256.clone();
    manifest.width = exp.width;
    manifest.height = exp.height;
    manifest.repetitions = exp.repetitions;
    manifest.warmup = exp.warmup;
    manifest.triangle_test = exp.triangle_test.name().into();
    if exp.kernels.contains(&Kernel::Simd) {
        manifest.simd = exp.simd_isa.map_or_else(|| "none".into(), |i| i.describe());
    }
    manifest.quick = opts.quick;
    manifest.shard = opts.shard.map(|(k, n)| format!("{k}/{n}")).unwrap_or_default();

    let (mut rows, mut raw): (Vec<SummaryRow>, Vec<RawRow>) = if opts.resume && summary_path.exists() {
        let old: Manifest = toml::from_str(&std::fs::read_to_string(&manifest_path).unwrap_or_default())
            .with_context(|| format!("{}: cannot resume: no readable manifest", manifest_path.display()))?;
        if old.experiment_sha256 != exp.file_sha256 || old.quick != opts.quick || old.shard != manifest.shard {
            bail!(
                "{}: cannot resume: the folder holds a run of another experiment file, --quick setting or shard; use another --out",
                out.display()
            );
        }
        if exp.kernels.contains(&Kernel::Simd) && !old.simd.is_empty() && old.simd != manifest.simd {
            bail!(
                "{}: cannot resume: its simd cells ran on {}, this run would use {}; use another --out",
                out.display(),
                old.simd,
                manifest.simd
            );
        }
        manifest.started = old.started;
        (read_csv(&summary_path)?, if raw_path.exists() { read_csv(&raw_path)? } else { Vec::new() })
    } else {
        (Vec::new(), Vec::new())
    };

    let paper = exp.paper.as_deref().map(PaperFigures::load).transpose()?;
    let scene_desc = exp.scene.as_deref().map(scene_file::read).transpose()?;
    // Cells: every mode with every kernel (the BVH once); each cell's reference is the reference
    // mode run with the same kernel.
    let mut cells: Vec<(CullMode, Kernel)> = Vec::new();
    for (ki, &k) in exp.kernels.iter().enumerate() {
        for &m in &exp.modes {
            let single = matches!(m, CullMode::Bvh | CullMode::Embree);
            if single && ki > 0 {
                continue;
            }
            cells.push((m, if single { Kernel::Scalar } else { k }));
        }
    }
    let ref_of: Vec<usize> = cells
        .iter()
        .map(|&(_, k)| cells.iter().position(|&(m, k2)| m == exp.modes[0] && k2 == k).unwrap_or(0))
        .collect();
    let labels: Vec<String> = cells.iter().map(|(m, k)| cell_label(m, *k)).collect();

    let mut slugs: Vec<String> = Vec::new();
    for (spec, _) in &exp.meshes {
        let mut s = mesh_slug(spec);
        if slugs.contains(&s) {
            s = format!("{s}-{}", slugs.len());
        }
        slugs.push(s);
    }
    let todo: Vec<usize> = (0..exp.meshes.len())
        .filter(|i| opts.shard.is_none_or(|(k, n)| i % n == k - 1))
        .filter(|&i| !labels.iter().all(|l| rows.iter().any(|r| r.mesh == slugs[i] && &r.mode == l)))
        .collect();
    // Every mesh file this run will use is loaded once before any timing, and the scene built
    // around it, so that a broken file late in the list fails the run now, not after an hour of
    // finished cells. (Generated meshes were checked with the experiment file.)
    let origin = exp.scene.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "default scene".into());
    for &mi in &todo {
        let (_, load_spec) = &exp.meshes[mi];
        if !load_spec.starts_with(source::GENERATED_PREFIX) {
            let key = || format!("{}: key `meshes[{mi}]`", exp.file.display());
            let mesh = source::load_mesh(load_spec).with_context(key)?;
            let (lo, hi) = mesh.bounds();
            scene_file::build(scene_desc.as_ref(), &origin, lo, hi, exp.width, exp.height)
                .with_context(|| format!("{}: key `scene`", exp.file.display()))?;
        }
    }
    write_atomic(&manifest_path, toml::to_string(&manifest)?.as_bytes())?;
    if !opts.resume {
        write_csv::<SummaryRow>(&summary_path, &[])?;
        write_csv::<RawRow>(&raw_path, &[])?;
    }
    let per_mesh = cells.len() as u64 * (1 + exp.warmup + exp.repetitions) as u64;
    let progress = Progress::new(per_mesh * todo.len() as u64);
    if cfg!(debug_assertions) {
        progress.warn("debug build: timings are meaningless; build with --release");
    }

    for &mi in &todo {
        let (spec, load_spec) = &exp.meshes[mi];
        let slug = &slugs[mi];
        // Drop any partial rows of this group (cannot happen with whole-group writes, but a
        // hand-edited folder must not produce duplicates).
        rows.retain(|r| &r.mesh != slug);
        raw.retain(|r| &r.mesh != slug);
        let (mesh, st) = source::load_with_stats(load_spec)?;
        for w in &mesh.warnings {
            progress.warn(w);
        }
        let (lo, hi) = mesh.bounds();
        let mut scene = scene_file::build(scene_desc.as_ref(), &origin, lo, hi, exp.width, exp.height)?;
        if let Some(d) = exp.max_depth {
            scene.max_depth = d;
        }

        // Pre-processing and the counting pass, per mode.
        let mut preps = Vec::new();
        let mut counted: Vec<Frame> = Vec::new();
        progress.msg(format!(
            "{slug} ({} triangles): pre-processing and counting pass, {} cells",
            st.triangles,
            cells.len()
        ));
        for (k, (mode, kernel)) in cells.iter().enumerate() {
            progress.detail(format!("{slug} {}: counting pass", labels[k]));
            let t0 = Instant::now();
            let mut prep =
                PreparedMesh::with_options(&mesh, *mode, *kernel, exp.triangle_test).map_err(anyhow::Error::msg)?;
            if let (Kernel::Simd, Some(isa)) = (*kernel, exp.simd_isa) {
                prep.set_simd_isa(isa).map_err(anyhow::Error::msg)?;
            }
            let pre_s = t0.elapsed().as_secs_f64();
            counted.push(renderer.render(&scene, &mesh, &prep, true));
            preps.push((prep, pre_s));
            progress.inc();
        }
        // Warm-up, then interleaved timed rounds.
        for w in 0..exp.warmup {
            progress.msg(format!("{slug}: warm-up {}/{}", w + 1, exp.warmup));
            for (k, (prep, _)) in preps.iter().enumerate() {
                progress.detail(format!("{slug} {}: warm-up {}/{}", labels[k], w + 1, exp.warmup));
                renderer.render(&scene, &mesh, prep, false);
                progress.inc();
            }
        }
        let m = cells.len();
        let mut samples = vec![Vec::new(); m];
        for rep in 0..exp.repetitions {
            progress.msg(format!("{slug}: repetition {}/{}", rep + 1, exp.repetitions));
            for pos in 0..m {
                let k = (pos + rep as usize) % m;
                progress.detail(format!("{slug} {}: repetition {}/{}", labels[k], rep + 1, exp.repetitions));
                let t0 = Instant::now();
                let f = renderer.render(&scene, &mesh, &preps[k].0, false);
                let dt = t0.elapsed().as_secs_f64();
                if f.rgb != counted[k].rgb {
                    bail!("internal error: {slug} {}: the timed render differs from the counting render", labels[k]);
                }
                samples[k].push(dt);
                raw.push(RawRow {
                    experiment: exp.name.clone(),
                    mesh: slug.clone(),
                    mode: labels[k].clone(),
                    angle_deg: cells[k].0.angle_deg(),
                    width: exp.width,
                    height: exp.height,
                    threads: renderer.threads(),
                    repetition: rep,
                    position: pos as u32,
                    time_s: dt,
                });
                progress.inc();
            }
        }

        // Summaries, images, diffs.
        let max_tests = counted[0].triangle_tests_per_pixel.as_ref().and_then(|t| t.iter().copied().max()).unwrap_or(1);
        for (k, (mode, kernel)) in cells.iter().enumerate() {
            let reference = &counted[ref_of[k]];
            let ref_counters = reference.counters.unwrap_or_default();
            let ref_median = median(&samples[ref_of[k]]);
            let f = &counted[k];
            let c = f.counters.unwrap_or_default();
            let d: ImageDiff = diff::diff(reference, f)?;
            let label = &labels[k];
            let image = format!("images/{slug}__{label}.png");
            diff::to_image(f)
                .save(out.join(&image))
                .with_context(|| format!("{}: cannot write", out.join(&image).display()))?;
            let diff_image = if d.pixels_differing > 0 {
                let p = format!("images/{slug}__{label}__diff.png");
                diff::diff_heatmap(reference, f).save(out.join(&p))?;
                p
            } else {
                String::new()
            };
            let tests_image = match diff::tests_heatmap(f, max_tests) {
                Some(img) => {
                    let p = format!("images/{slug}__{label}__tests.png");
                    img.save(out.join(&p))?;
                    p
                }
                None => String::new(),
            };
            let s = &samples[k];
            let med = median(s);
            let (ci_lo, ci_hi) = ratio_ci(&samples[ref_of[k]], s);
            let mut warnings = Vec::new();
            if med < 0.010 {
                warnings
                    .push("samples under 10 ms: timer and scheduling noise dominate; raise width/height".to_string());
            }
            if s.len() >= 3 && s[0] > 1.5 * median(&s[1..]) {
                warnings
                    .push("first sample much slower than the rest: caches or clock ramp-up? add warm-up runs".into());
            }
            if med > 0.0 && mad(s) / med > 0.05 {
                warnings.push(format!(
                    "spread {:.0} % (MAD/median) is over 5 %: was the machine busy?",
                    100.0 * mad(s) / med
                ));
            }
            if cfg!(debug_assertions) {
                warnings.push("debug build".into());
            }
            for w in &warnings {
                progress.warn(&format!("{slug} {label}: {w}"));
            }
            let (paper_time_s, paper_ratio) = match &paper {
                Some(p) => p.lookup(st.triangles as u64, mode),
                None => (None, None),
            };
            rows.push(SummaryRow {
                experiment: exp.name.clone(),
                mesh: slug.clone(),
                mesh_spec: spec.clone(),
                triangles: st.triangles as u64,
                vertices: st.vertices as u64,
                longest_side_avg: st.longest_side_avg,
                neighbors_avg: st.neighbors_avg,
                mode: label.clone(),
                mode_kind: mode.name().to_string(),
                angle_deg: mode.angle_deg(),
                angle_form: match mode {
                    CullMode::Angle { form, .. } => Some(form.name().to_string()),
                    _ => None,
                },
                kernel: kernel.name().to_string(),
                reference: labels[ref_of[k]].clone(),
                conservative: mode.is_conservative(),
                width: exp.width,
                height: exp.height,
                threads: renderer.threads(),
                repetitions: exp.repetitions,
                warmup: exp.warmup,
                time_median_s: med,
                time_min_s: s.iter().copied().fold(f64::INFINITY, f64::min),
                time_max_s: s.iter().copied().fold(0.0, f64::max),
                time_mad_s: mad(s),
                ratio_vs_ref: med / ref_median,
                ratio_ci_low: ci_lo,
                ratio_ci_high: ci_hi,
                preprocess_s: preps[k].1,
                rays_total: c.rays_total(),
                rays_primary: c.rays_primary,
                rays_shadow: c.rays_shadow,
                rays_reflection: c.rays_reflection,
                rays_refraction: c.rays_refraction,
                cull_tests: c.cull_tests,
                triangle_tests: c.triangle_tests,
                triangle_hits: c.triangle_hits,
                object_tests: c.object_tests,
                nodes_visited: c.nodes_visited,
                tests_ratio_vs_ref: c.triangle_tests as f64 / ref_counters.triangle_tests.max(1) as f64,
                pixels_differing: d.pixels_differing,
                pixels_differing_fraction: d.pixels_differing_fraction,
                max_abs_diff: d.max_abs_diff,
                mean_abs_diff: d.mean_abs_diff,
                psnr_db: d.psnr_db,
                ssim: d.ssim,
                hit_id_mismatches: d.hit_id_mismatches,
                corrupted: d.pixels_differing > 0,
                paper_mesh: paper.as_ref().and_then(|p| p.mesh_name(st.triangles as u64)).map(str::to_string),
                paper_time_s,
                paper_ratio,
                image,
                diff_image,
                tests_image,
                warnings: warnings.join("; "),
                cost_pred_ns: None,
                cost_full_ns: None,
                cost_full_after_pass_ns: None,
                predicted_ratio: None,
            });
        }
        // The cost model's per-test costs, measured on this mesh now that its timings are done.
        let model_cells: Vec<usize> = (0..m)
            .filter(|&k| {
                let (mode, kernel) = cells[k];
                kernel == Kernel::Scalar
                    && exp.triangle_test == TriangleTest::MollerTrumbore
                    && !matches!(mode, CullMode::Bvh | CullMode::Embree)
                    && cells[ref_of[k]].0 == CullMode::None
            })
            .collect();
        if !model_cells.is_empty() {
            progress.detail(format!("{slug}: per-test costs for the cost model"));
            let modes: Vec<CullMode> = model_cells.iter().map(|&k| cells[k].0).collect();
            // About 4 million (ray, triangle) pairs per timed pass.
            let target_rays = (4_000_000 / st.triangles.max(1)).max(64);
            let costs = tracer::calibrate::measure(&mesh, &scene.camera, &modes, target_rays);
            let first = rows.len() - m;
            for &k in &model_cells {
                let ref_tests = rows[first + ref_of[k]].triangle_tests as f64;
                let Some(&(_, pred, after)) = costs.modes.iter().find(|c| c.0 == cells[k].0) else { continue };
                let after = after.unwrap_or(costs.full_ns);
                let predicted = {
                    let r = &rows[first + k];
                    (pred * r.cull_tests as f64 + after * r.triangle_tests as f64) / (costs.full_ns * ref_tests)
                };
                let r = &mut rows[first + k];
                r.cost_pred_ns = Some(pred);
                r.cost_full_ns = Some(costs.full_ns);
                r.cost_full_after_pass_ns = Some(after);
                r.predicted_ratio = Some(predicted);
            }
        }
        write_csv(&raw_path, &raw)?;
        write_csv(&summary_path, &rows)?;
        progress.msg(format!("{slug}: done ({} cells)", m));
    }
    progress.finish();

    // Keep the experiment's row order (mesh order, then mode order) whatever order groups ran in.
    let order = |r: &SummaryRow| {
        (
            slugs.iter().position(|s| *s == r.mesh).unwrap_or(usize::MAX),
            labels.iter().position(|l| *l == r.mode).unwrap_or(usize::MAX),
        )
    };
    rows.sort_by_key(order);
    write_csv(&summary_path, &rows)?;
    manifest.finished = now_rfc3339();
    write_atomic(&manifest_path, toml::to_string(&manifest)?.as_bytes())?;
    outputs::write_experiment_outputs(out, exp.name.as_str(), &exp.description, &rows, &manifest)?;
    let conservative_failures = rows
        .iter()
        .filter(|r| r.conservative && (r.pixels_differing > 0 || r.hit_id_mismatches > 0))
        .map(|r| format!("{} {}: {} pixels differ", r.mesh, r.mode, r.pixels_differing))
        .collect();
    Ok(RunOutcome { rows, conservative_failures })
}
