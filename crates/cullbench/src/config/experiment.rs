//! Experiment files (experiments/*.toml): what to sweep. Keys are the Rust field names below and
//! are documented in experiments/README.md. Unknown keys and bad values are errors that name the
//! file and the key.

use crate::mesh::source;
use crate::results::input::{MAX_CONFIG_BYTES, read_input};
use crate::results::labels::{self, MODE_NAMES, mode_label};
use crate::results::limits::{MAX_IMAGE_SIDE, MAX_PASSES, MAX_REPETITIONS, MAX_THREADS, MAX_WARMUP, MIN_ANGLE_DEG};
use anyhow::{Result, anyhow, bail};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use tracer::TriangleTest;
use tracer::simd::SimdIsa;
use tracer::{AngleForm, CullMode, Kernel};

fn d_reference() -> String {
    "none".into()
}
fn d_width() -> u32 {
    128
}
fn d_height() -> u32 {
    96
}
fn d_repetitions() -> i64 {
    5
}
fn d_warmup() -> i64 {
    1
}

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// Defaults to the file's stem; names the output tables (`<name>.md`).
    pub name: Option<String>,
    #[serde(default)]
    pub description: String,
    /// OBJ paths (relative to this file's folder) or `generated:sphere:N`.
    pub meshes: Vec<String>,
    pub modes: Vec<ModeSpec>,
    /// The mode every cell is compared with (timing ratio, test ratio, image diff).
    #[serde(default = "d_reference")]
    pub reference: String,
    #[serde(default = "d_width")]
    pub width: u32,
    #[serde(default = "d_height")]
    pub height: u32,
    /// Recursion limit; absent: the scene's (5 in the default scene).
    pub max_depth: Option<u32>,
    /// Scene file (relative to this file's folder); absent: the default scene.
    pub scene: Option<String>,
    /// Variants of the scene every mesh runs under (a sensitivity study): each mesh becomes one
    /// group per condition, named `<mesh>@<condition>`, with its own reference cells. A
    /// condition's keys replace the experiment's `scene`, `max_depth` and `triangle_test`.
    #[serde(default)]
    pub conditions: Vec<ConditionSpec>,
    #[serde(default = "d_repetitions")]
    pub repetitions: i64,
    #[serde(default = "d_warmup")]
    pub warmup: i64,
    /// Repetitions sized from the measured variance: rounds are added (after `repetitions`, the
    /// minimum) until every cell's ratio, the control's and every cell's time against the
    /// yardstick would show a change of `precision` (0.05: 5 %) against an equal run
    /// (`run::measure`), `max_repetitions` are done, or `time_budget_s` is spent. Ignored with
    /// --quick.
    pub precision: Option<f64>,
    /// With `precision`: the most rounds (default 50).
    pub max_repetitions: Option<i64>,
    /// With `precision`: the wall time the added rounds may take, seconds, shared evenly by the
    /// meshes (default: no limit but `max_repetitions`).
    pub time_budget_s: Option<f64>,
    /// Worker threads, 0 = every core.
    #[serde(default)]
    pub threads: usize,
    /// Each timed sample repeats its render until it lasts at least this long, seconds (default
    /// 0.05; 0: one render per sample): raw.csv records the iterations, `time_s` is per render.
    pub min_sample_s: Option<f64>,
    /// Timed passes per round (default 1): a round times every cell, the control and the
    /// yardstick `passes` times, interleaved, and keeps each one's fastest pass as its sample
    /// (raw.csv records `passes`). On a machine whose noise is stolen time (the render is slowed,
    /// never sped up), the fastest of a few passes is the render's own time far more often than
    /// any one pass; see docs/comparing-runs.md.
    pub passes: Option<u32>,
    /// CSV of the paper's figures (relative to this file's folder) to show beside ours.
    pub paper: Option<String>,
    /// Brute-force kernels to run every mode with: `scalar` (the paper's algorithm) and/or `simd`.
    pub kernels: Option<Vec<String>>,
    /// Full ray/triangle test of every cell: `mt` (Möller–Trumbore, the paper's; default) or
    /// `watertight` (Woop, Benthin and Wald 2013).
    pub triangle_test: Option<String>,
    /// Instruction set of the `simd` kernel: `auto` (default: AVX-512 where the CPU has it, else
    /// AVX2), `avx2` or `avx512`.
    pub simd_isa: Option<String>,
    /// What `--quick` changes.
    pub quick: Option<QuickSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeSpec {
    /// `none`, `angle`, `distance`, `sphere` or `bvh`.
    pub mode: String,
    /// For `angle`: one or more thresholds in degrees, each in (0, 180].
    pub angle_deg: Option<Vec<f64>>,
    /// For `angle`: `acos` (the paper's, default) or `cosine`.
    pub angle_form: Option<String>,
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
pub struct QuickSpec {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub repetitions: Option<i64>,
    pub warmup: Option<i64>,
}

/// `--quick` defaults when the file has no `[quick]` section.
pub const QUICK_DEFAULT: QuickSpec =
    QuickSpec { width: Some(64), height: Some(48), repetitions: Some(2), warmup: Some(0) };

/// Rounds sized from the measured variance (see `ExperimentFile::precision`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Precision {
    /// Relative half-width of every cell's 95 % ratio interval to reach.
    pub target: f64,
    pub max_repetitions: u32,
    pub time_budget_s: Option<f64>,
}

/// `precision`, `max_repetitions`, `time_budget_s`: checked whichever runs; `None` with --quick
/// (it keeps its fixed small count).
fn parse_precision(path: &Path, f: &ExperimentFile, repetitions: i64, quick: bool) -> Result<Option<Precision>> {
    let p = path.display();
    let Some(target) = f.precision else {
        if f.max_repetitions.is_some() || f.time_budget_s.is_some() {
            bail!("{p}: key `max_repetitions`/`time_budget_s`: only with `precision`");
        }
        return Ok(None);
    };
    if !(target > 0.0 && target < 1.0) {
        bail!("{p}: key `precision`: {target} must be in (0, 1) (0.05 is 5 %)");
    }
    let max = f.max_repetitions.unwrap_or(50);
    if !(repetitions.max(3)..=MAX_REPETITIONS).contains(&max) {
        bail!("{p}: key `max_repetitions`: {max} must be in [{}, {MAX_REPETITIONS}]", repetitions.max(3));
    }
    if let Some(b) = f.time_budget_s
        && !(b > 0.0 && b.is_finite())
    {
        bail!("{p}: key `time_budget_s`: {b} must be a positive number of seconds");
    }
    Ok((!quick).then_some(Precision { target, max_repetitions: max as u32, time_budget_s: f.time_budget_s }))
}

/// One entry of `conditions`, as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionSpec {
    pub name: String,
    pub scene: Option<String>,
    pub max_depth: Option<u32>,
    pub triangle_test: Option<String>,
}

/// What a group of cells runs under: a scene, a recursion limit, a full test. An experiment
/// without `conditions` has one, named `""`, made of its own keys.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub name: String,
    pub scene: Option<PathBuf>,
    pub max_depth: Option<u32>,
    pub triangle_test: TriangleTest,
}

/// A validated experiment with paths resolved.
#[derive(Debug, Clone)]
pub struct Experiment {
    pub name: String,
    pub description: String,
    pub file: PathBuf,
    /// SHA-256 of the file's bytes.
    pub file_sha256: String,
    /// (spec as written, spec to load).
    pub meshes: Vec<(String, String)>,
    /// Every cell's mode, the reference first.
    pub modes: Vec<CullMode>,
    /// Kernels, each running every mode (the BVH once, with the first).
    pub kernels: Vec<Kernel>,
    pub triangle_test: TriangleTest,
    /// The `simd` kernel's instruction set, resolved (`auto` is the widest this CPU has).
    pub simd_isa: Option<SimdIsa>,
    pub width: u32,
    pub height: u32,
    pub max_depth: Option<u32>,
    pub scene: Option<PathBuf>,
    pub repetitions: u32,
    pub warmup: u32,
    /// `precision`, `max_repetitions` and `time_budget_s` (None: a fixed count, `repetitions`).
    pub precision: Option<Precision>,
    pub threads: usize,
    /// The shortest timed sample, seconds (`min_sample_s`).
    pub min_sample_s: f64,
    /// Timed passes per round, the fastest kept (`passes`, 1..=[`MAX_PASSES`]).
    pub passes: u32,
    pub paper: Option<PathBuf>,
    /// At least one (see [`Condition`]).
    pub conditions: Vec<Condition>,
}

impl Experiment {
    /// The groups of cells, mesh by mesh, each mesh under every condition: (mesh, condition).
    pub fn groups(&self) -> Vec<(usize, usize)> {
        (0..self.meshes.len()).flat_map(|m| (0..self.conditions.len()).map(move |c| (m, c))).collect()
    }

    pub fn load(path: &Path, quick: bool) -> Result<Experiment> {
        let bytes = read_input(path, "experiment file", MAX_CONFIG_BYTES)?;
        Self::parse(path, &bytes, quick)
    }

    /// Parses and checks experiment-file bytes; `path` names them in messages and is the folder
    /// relative paths start from (the files they name must exist). The fuzz target's entry point.
    pub fn parse(path: &Path, bytes: &[u8], quick: bool) -> Result<Experiment> {
        let text = std::str::from_utf8(bytes).map_err(|_| anyhow!("{}: not UTF-8 text", path.display()))?;
        let f: ExperimentFile =
            toml::from_str(text).map_err(|e| anyhow!("{}: invalid experiment file: {e}", path.display()))?;
        let sha = {
            use sha2::Digest;
            let d = sha2::Sha256::digest(bytes);
            d.iter().map(|b| format!("{b:02x}")).collect::<String>()
        };
        Self::from_file(path, f, sha, quick)
    }

    fn from_file(path: &Path, f: ExperimentFile, file_sha256: String, quick: bool) -> Result<Experiment> {
        let p = path.display();
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let resolve = |s: &str| -> PathBuf {
            let q = Path::new(s);
            if q.is_absolute() { q.to_path_buf() } else { dir.join(q) }
        };
        let meshes = parse_meshes(path, &f.meshes, &resolve)?;
        let modes = parse_modes(path, &f.modes, &f.reference)?;
        let kernels = parse_kernels(path, f.kernels.as_deref())?;
        let parse_test = |key: &str, t: Option<&str>| match t {
            None => Ok(TriangleTest::MollerTrumbore),
            Some(t) => TriangleTest::parse(t)
                .ok_or_else(|| anyhow!("{p}: key `{key}`: unknown test {t:?} (mt, watertight or geometric)")),
        };
        let triangle_test = parse_test("triangle_test", f.triangle_test.as_deref())?;
        let simd_isa = parse_simd_isa(path, f.simd_isa.as_deref(), &kernels)?;
        let (width, height, repetitions, warmup) = sizes(path, &f, quick)?;
        let precision = parse_precision(path, &f, repetitions, quick)?;
        if let Some(d) = f.max_depth
            && d > tracer::scene::MAX_DEPTH
        {
            bail!("{p}: key `max_depth`: {d} is over the limit of {}", tracer::scene::MAX_DEPTH);
        }
        let scene = f.scene.as_deref().map(resolve);
        if let Some(s) = &scene {
            check_path(s, "scene file").map_err(|e| anyhow!("{p}: key `scene`: {e}"))?;
        }
        let conditions = parse_conditions(path, &f, &resolve, &scene, triangle_test, &parse_test)?;
        let paper = f.paper.as_deref().map(resolve);
        if let Some(s) = &paper {
            check_path(s, "file").map_err(|e| anyhow!("{p}: key `paper`: {e}"))?;
        }
        let name = match f.name {
            Some(n) => n,
            None => path.file_stem().and_then(|s| s.to_str()).unwrap_or("experiment").to_string(),
        };
        labels::check_experiment_name(&name).map_err(|e| anyhow!("{p}: key `name`: {e}"))?;
        if f.threads > MAX_THREADS {
            bail!("{p}: key `threads`: {} is over the limit of {MAX_THREADS} (0 = every core)", f.threads);
        }
        check_sweep(path, &modes, &kernels, meshes.len(), conditions.len(), (width, height))?;
        let min_sample_s = f.min_sample_s.unwrap_or(DEFAULT_MIN_SAMPLE_S);
        if !(0.0..=MAX_MIN_SAMPLE_S).contains(&min_sample_s) {
            bail!("{p}: key `min_sample_s`: {min_sample_s} must be in [0, {MAX_MIN_SAMPLE_S}] seconds");
        }
        let passes = f.passes.unwrap_or(1);
        if !(1..=MAX_PASSES).contains(&passes) {
            bail!("{p}: key `passes`: {passes} must be a whole number from 1 to {MAX_PASSES}");
        }
        Ok(Experiment {
            name,
            description: f.description,
            file: path.to_path_buf(),
            file_sha256,
            meshes,
            modes,
            kernels,
            triangle_test,
            simd_isa,
            width,
            height,
            max_depth: f.max_depth,
            scene,
            repetitions: repetitions as u32,
            warmup: warmup as u32,
            precision,
            threads: f.threads,
            min_sample_s,
            passes,
            paper,
            conditions,
        })
    }
}

/// The default shortest timed sample: 50 ms, far above the timer's resolution and the
/// scheduler's quantum, so that no cell is too short to judge (the 10 ms rule this replaced left
/// every BVH cell of the reproduction unjudged).
pub const DEFAULT_MIN_SAMPLE_S: f64 = 0.05;
/// The longest `min_sample_s` accepted.
pub const MAX_MIN_SAMPLE_S: f64 = 10.0;

/// The sweep's size against the limits (`results::limits`): cells per mesh (modes x kernels),
/// groups (meshes x conditions), and the images one group keeps in memory, with the estimate in
/// the message, before anything runs.
fn check_sweep(
    path: &Path,
    modes: &[CullMode],
    kernels: &[Kernel],
    meshes: usize,
    conditions: usize,
    (width, height): (u32, u32),
) -> Result<()> {
    use crate::results::limits::{BYTES_PER_CELL_PIXEL, MAX_CELLS, MAX_GROUP_IMAGE_BYTES, MAX_GROUPS};
    let p = path.display();
    let accelerators = modes.iter().filter(|m| m.is_accelerator()).count();
    let cells = (modes.len() - accelerators) * kernels.len() + accelerators;
    let groups = meshes * conditions;
    if cells > MAX_CELLS {
        bail!(
            "{p}: key `modes`: {cells} cells per mesh (modes x angles x kernels), over the limit of {MAX_CELLS}; at \
             {width}x{height} they would keep about {:.1} GB of images in memory per mesh",
            (cells as f64 * (width as f64 * height as f64) * BYTES_PER_CELL_PIXEL as f64) / 1e9
        );
    }
    if cells * groups > crate::results::limits::MAX_RUN_CELLS {
        bail!(
            "{p}: {cells} cells per mesh x {groups} groups = {} cells, over the limit of {} a run may hold; split \
             the sweep into several experiment files",
            cells * groups,
            crate::results::limits::MAX_RUN_CELLS
        );
    }
    if groups > MAX_GROUPS {
        bail!(
            "{p}: keys `meshes` and `conditions`: {meshes} meshes x {conditions} conditions = {groups} groups, over \
             the limit of {MAX_GROUPS}; split the sweep into several experiment files"
        );
    }
    let bytes = cells as u64 * width as u64 * height as u64 * BYTES_PER_CELL_PIXEL;
    if bytes > MAX_GROUP_IMAGE_BYTES {
        bail!(
            "{p}: keys `modes` and `width`/`height`: {cells} cells at {width}x{height} keep about {:.1} GB of images \
             in memory per mesh, over the limit of {:.0} GB; use fewer cells or smaller images",
            bytes as f64 / 1e9,
            MAX_GROUP_IMAGE_BYTES as f64 / 1e9
        );
    }
    Ok(())
}

/// A file an experiment names (mesh, scene, paper figures): one message per way it can be wrong
/// (a folder, a FIFO or device, missing, unreadable), each naming the path as resolved.
fn check_path(r: &Path, what: &str) -> Result<()> {
    match std::fs::metadata(r) {
        Ok(m) if m.is_dir() => bail!("{} is a folder, not a {what}", r.display()),
        Ok(m) if !m.is_file() => bail!("{} is not a regular file (a FIFO, socket or device)", r.display()),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            bail!("{what} {} does not exist (paths are relative to the experiment file's folder)", r.display())
        }
        Err(e) => bail!("{what} {} cannot be read: {e}", r.display()),
    }
}

/// `conditions`: names unique and folder-safe, scene files present, limits kept; none given: one,
/// the experiment's own keys.
fn parse_conditions(
    path: &Path,
    f: &ExperimentFile,
    resolve: &dyn Fn(&str) -> PathBuf,
    scene: &Option<PathBuf>,
    test: TriangleTest,
    parse_test: &dyn Fn(&str, Option<&str>) -> Result<TriangleTest>,
) -> Result<Vec<Condition>> {
    let p = path.display();
    if f.conditions.is_empty() {
        return Ok(vec![Condition {
            name: String::new(),
            scene: scene.clone(),
            max_depth: f.max_depth,
            triangle_test: test,
        }]);
    }
    let mut out: Vec<Condition> = Vec::new();
    for (i, c) in f.conditions.iter().enumerate() {
        let key = format!("conditions[{i}]");
        if c.name.is_empty() || !c.name.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '-' || ch == '_') {
            bail!("{p}: key `{key}.name`: {:?} must be letters, digits, - or _", c.name);
        }
        if out.iter().any(|o| o.name == c.name) {
            bail!("{p}: key `{key}.name`: {:?} is used twice", c.name);
        }
        let cscene = match &c.scene {
            Some(s) => {
                let s = resolve(s);
                check_path(&s, "scene file").map_err(|e| anyhow!("{p}: key `{key}.scene`: {e}"))?;
                Some(s)
            }
            None => scene.clone(),
        };
        if let Some(d) = c.max_depth
            && d > tracer::scene::MAX_DEPTH
        {
            bail!("{p}: key `{key}.max_depth`: {d} is over the limit of {}", tracer::scene::MAX_DEPTH);
        }
        let triangle_test = match &c.triangle_test {
            Some(t) => parse_test(&format!("{key}.triangle_test"), Some(t))?,
            None => test,
        };
        out.push(Condition {
            name: c.name.clone(),
            scene: cscene,
            max_depth: c.max_depth.or(f.max_depth),
            triangle_test,
        });
    }
    Ok(out)
}

/// `meshes`: each (spec as written, spec to load); files must exist, generated specs must parse.
fn parse_meshes(path: &Path, specs: &[String], resolve: &dyn Fn(&str) -> PathBuf) -> Result<Vec<(String, String)>> {
    let p = path.display();
    if specs.is_empty() {
        bail!("{p}: key `meshes`: at least one mesh is needed");
    }
    let mut meshes = Vec::new();
    for (i, m) in specs.iter().enumerate() {
        if m.starts_with(source::GENERATED_PREFIX) {
            source::parse_generated(m).map_err(|e| anyhow!("{p}: key `meshes[{i}]`: {e:#}"))?;
            meshes.push((m.clone(), m.clone()));
        } else {
            let r = resolve(m);
            check_path(&r, "mesh file").map_err(|e| anyhow!("{p}: key `meshes[{i}]`: {e}"))?;
            meshes.push((m.clone(), r.display().to_string()));
        }
    }
    Ok(meshes)
}

/// `modes` and `reference`: every cell's mode, the reference first, none listed twice.
fn parse_modes(path: &Path, specs: &[ModeSpec], reference: &str) -> Result<Vec<CullMode>> {
    let p = path.display();
    if specs.is_empty() {
        bail!("{p}: key `modes`: at least one mode is needed");
    }
    let mut modes = Vec::new();
    for (i, m) in specs.iter().enumerate() {
        let key = format!("modes[{i}]");
        if !MODE_NAMES.contains(&m.mode.as_str()) {
            bail!("{p}: key `{key}.mode`: unknown mode {:?} ({})", m.mode, or_list(&MODE_NAMES));
        }
        if m.mode != "angle" {
            if m.angle_deg.is_some() || m.angle_form.is_some() {
                bail!("{p}: key `{key}.angle_deg`: only mode `angle` takes an angle");
            }
            modes.extend(labels::parse_mode(&m.mode, None));
            continue;
        }
        let form = match m.angle_form.as_deref() {
            None => AngleForm::Acos,
            Some(s) => labels::parse_angle_form(s)
                .ok_or_else(|| anyhow!("{p}: key `{key}.angle_form`: unknown angle form {s:?} (acos or cosine)"))?,
        };
        let angles = m.angle_deg.as_ref().filter(|a| !a.is_empty()).ok_or_else(|| {
            anyhow!("{p}: key `{key}.angle_deg`: mode `angle` needs a list of angles, e.g. [30, 45, 60]")
        })?;
        for &a in angles {
            if !(a > 0.0 && a <= 180.0) {
                bail!("{p}: key `{key}.angle_deg`: {a} is outside (0, 180] degrees");
            }
            if a < MIN_ANGLE_DEG {
                bail!("{p}: key `{key}.angle_deg`: {a} is below {MIN_ANGLE_DEG} degrees, the smallest threshold");
            }
            modes.extend(labels::parse_mode("angle", Some((a as f32, form))));
        }
    }
    let reference = labels::parse_mode(reference, None).filter(CullMode::is_conservative).ok_or_else(|| {
        let ok: Vec<&str> = MODE_NAMES
            .into_iter()
            .filter(|n| labels::parse_mode(n, None).is_some_and(|m| m.is_conservative()))
            .collect();
        anyhow!("{p}: key `reference`: {reference:?} must be a conservative mode ({})", or_list(&ok))
    })?;
    let mut seen = std::collections::HashSet::new();
    for m in &modes {
        if !seen.insert(mode_label(m)) {
            bail!("{p}: key `modes`: mode {} is listed twice", mode_label(m));
        }
    }
    modes.retain(|m| *m != reference);
    modes.insert(0, reference);
    Ok(modes)
}

/// `a, b or c`.
fn or_list(names: &[&str]) -> String {
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// `kernels`: default `scalar`; each once; `simd` only where the CPU has AVX2.
fn parse_kernels(path: &Path, names: Option<&[String]>) -> Result<Vec<Kernel>> {
    let p = path.display();
    let mut kernels = Vec::new();
    let default = [String::from("scalar")];
    for (i, k) in names.unwrap_or(&default).iter().enumerate() {
        let kernel = labels::parse_kernel(k)
            .ok_or_else(|| anyhow!("{p}: key `kernels[{i}]`: unknown kernel {k:?} (scalar, simd, fma or eye)"))?;
        if kernels.contains(&kernel) {
            bail!("{p}: key `kernels`: {k} is listed twice");
        }
        if kernel.is_simd() && !tracer::simd::simd_available() {
            bail!("{p}: key `kernels[{i}]`: the {k} kernel needs AVX2 and FMA, which this CPU does not have");
        }
        kernels.push(kernel);
    }
    if kernels.is_empty() {
        bail!("{p}: key `kernels`: give at least one kernel");
    }
    Ok(kernels)
}

/// `simd_isa`: `auto` (the widest this CPU has) or a set the CPU has, only with simd cells.
fn parse_simd_isa(path: &Path, s: Option<&str>, kernels: &[Kernel]) -> Result<Option<SimdIsa>> {
    let p = path.display();
    match s {
        None | Some("auto") => Ok(tracer::simd::best_isa()),
        Some(s) => {
            let isa = SimdIsa::parse(s)
                .ok_or_else(|| anyhow!("{p}: key `simd_isa`: unknown instruction set {s:?} (auto, avx2 or avx512)"))?;
            if !kernels.iter().any(|k| k.is_simd()) {
                bail!(
                    "{p}: key `simd_isa`: no cell runs a SIMD kernel (add \"simd\", \"fma\" or \"eye\" to `kernels`)"
                );
            }
            if !isa.available() {
                bail!("{p}: key `simd_isa`: this CPU does not have {s}");
            }
            Ok(Some(isa))
        }
    }
}

/// Width, height, repetitions and warm-up of the run (`quick` or not). Both settings are checked
/// whichever runs, so that a file's `[quick]` section cannot hide a mistake until somebody first
/// runs it with --quick.
fn sizes(path: &Path, f: &ExperimentFile, quick: bool) -> Result<(u32, u32, i64, i64)> {
    let p = path.display();
    let q = f.quick.unwrap_or(QUICK_DEFAULT);
    let full = (f.width, f.height, f.repetitions, f.warmup);
    let quickened = (
        q.width.unwrap_or(f.width),
        q.height.unwrap_or(f.height),
        q.repetitions.unwrap_or(f.repetitions),
        q.warmup.unwrap_or(f.warmup),
    );
    for (prefix, (width, height, repetitions, warmup)) in [("", full), ("quick.", quickened)] {
        if width == 0 || height == 0 {
            bail!("{p}: key `{prefix}{}`: the image must be at least 1x1", if width == 0 { "width" } else { "height" });
        }
        if width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
            bail!("{p}: key `{prefix}width`/`{prefix}height`: {width}x{height} is larger than {MAX_IMAGE_SIDE}");
        }
        if !(1..=MAX_REPETITIONS).contains(&repetitions) {
            bail!("{p}: key `{prefix}repetitions`: {repetitions} must be in [1, {MAX_REPETITIONS}]");
        }
        if !(0..=MAX_WARMUP).contains(&warmup) {
            bail!("{p}: key `{prefix}warmup`: {warmup} must be in [0, {MAX_WARMUP}]");
        }
    }
    Ok(if quick { quickened } else { full })
}
