//! Experiment files (experiments/*.toml): what to sweep. Keys are the Rust field names below and
//! are documented in experiments/README.md. Unknown keys and bad values are errors that name the
//! file and the key.

use anyhow::{Context, Result, anyhow, bail};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use tracer::render::TriangleTest;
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
    #[serde(default = "d_repetitions")]
    pub repetitions: i64,
    #[serde(default = "d_warmup")]
    pub warmup: i64,
    /// Worker threads, 0 = every core.
    #[serde(default)]
    pub threads: usize,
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
    pub threads: usize,
    pub paper: Option<PathBuf>,
}

/// A cell's label: the mode's, with `-simd` for the SIMD kernel (`distance-simd`).
pub fn cell_label(m: &CullMode, k: Kernel) -> String {
    match (k, m) {
        (Kernel::Simd, m) if !matches!(m, CullMode::Bvh | CullMode::Embree) => format!("{}-simd", mode_label(m)),
        _ => mode_label(m),
    }
}

/// A stable label for a mode: `none`, `distance`, `angle-30`, `angle-30-cosine`.
pub fn mode_label(m: &CullMode) -> String {
    match m {
        CullMode::None => "none".into(),
        CullMode::Distance => "distance".into(),
        CullMode::Sphere => "sphere".into(),
        CullMode::Bvh => "bvh".into(),
        CullMode::Embree => "embree".into(),
        CullMode::Angle { angle_deg, form } => {
            let a = fmt_angle(*angle_deg);
            match form {
                AngleForm::Acos => format!("angle-{a}"),
                AngleForm::Cosine => format!("angle-{a}-cosine"),
            }
        }
    }
}

pub fn fmt_angle(a: f32) -> String {
    if a.fract() == 0.0 { format!("{a:.0}") } else { format!("{a}") }
}

fn parse_form(file: &Path, key: &str, s: Option<&str>) -> Result<AngleForm> {
    match s {
        None | Some("acos") => Ok(AngleForm::Acos),
        Some("cosine") => Ok(AngleForm::Cosine),
        Some(o) => bail!("{}: key `{key}`: unknown angle form {o:?} (acos or cosine)", file.display()),
    }
}

impl Experiment {
    pub fn load(path: &Path, quick: bool) -> Result<Experiment> {
        let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read experiment file", path.display()))?;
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
        if f.meshes.is_empty() {
            bail!("{p}: key `meshes`: at least one mesh is needed");
        }
        let mut meshes = Vec::new();
        for (i, m) in f.meshes.iter().enumerate() {
            if m.starts_with(crate::source::GENERATED_PREFIX) {
                crate::source::parse_generated(m).map_err(|e| anyhow!("{p}: key `meshes[{i}]`: {e:#}"))?;
                meshes.push((m.clone(), m.clone()));
            } else {
                let r = resolve(m);
                if !r.is_file() {
                    bail!(
                        "{p}: key `meshes[{i}]`: mesh file {} does not exist (paths are relative to the experiment file's folder)",
                        r.display()
                    );
                }
                meshes.push((m.clone(), r.display().to_string()));
            }
        }
        if f.modes.is_empty() {
            bail!("{p}: key `modes`: at least one mode is needed");
        }
        let mut modes = Vec::new();
        for (i, m) in f.modes.iter().enumerate() {
            let key = format!("modes[{i}]");
            match m.mode.as_str() {
                "none" | "distance" | "sphere" | "bvh" | "embree" => {
                    if m.angle_deg.is_some() || m.angle_form.is_some() {
                        bail!("{p}: key `{key}.angle_deg`: only mode `angle` takes an angle");
                    }
                    modes.push(match m.mode.as_str() {
                        "none" => CullMode::None,
                        "distance" => CullMode::Distance,
                        "sphere" => CullMode::Sphere,
                        "embree" => CullMode::Embree,
                        _ => CullMode::Bvh,
                    });
                }
                "angle" => {
                    let form = parse_form(path, &format!("{key}.angle_form"), m.angle_form.as_deref())?;
                    let angles = m.angle_deg.as_ref().filter(|a| !a.is_empty()).ok_or_else(|| {
                        anyhow!("{p}: key `{key}.angle_deg`: mode `angle` needs a list of angles, e.g. [30, 45, 60]")
                    })?;
                    for &a in angles {
                        if !(a > 0.0 && a <= 180.0) {
                            bail!("{p}: key `{key}.angle_deg`: {a} is outside (0, 180] degrees");
                        }
                        modes.push(CullMode::Angle { angle_deg: a as f32, form });
                    }
                }
                other => bail!(
                    "{p}: key `{key}.mode`: unknown mode {other:?} (none, angle, distance, sphere, bvh or embree)"
                ),
            }
        }
        let reference = match f.reference.as_str() {
            "none" => CullMode::None,
            "distance" => CullMode::Distance,
            "sphere" => CullMode::Sphere,
            "bvh" => CullMode::Bvh,
            other => {
                bail!("{p}: key `reference`: {other:?} must be a conservative mode (none, distance, sphere or bvh)")
            }
        };
        let mut seen = std::collections::HashSet::new();
        for m in &modes {
            if !seen.insert(mode_label(m)) {
                bail!("{p}: key `modes`: mode {} is listed twice", mode_label(m));
            }
        }
        modes.retain(|m| *m != reference);
        modes.insert(0, reference);
        let mut kernels = Vec::new();
        for (i, k) in f.kernels.clone().unwrap_or_else(|| vec!["scalar".into()]).iter().enumerate() {
            let kernel = match k.as_str() {
                "scalar" => Kernel::Scalar,
                "simd" => Kernel::Simd,
                other => bail!("{p}: key `kernels[{i}]`: unknown kernel {other:?} (scalar or simd)"),
            };
            if kernels.contains(&kernel) {
                bail!("{p}: key `kernels`: {k} is listed twice");
            }
            if kernel == Kernel::Simd && !tracer::simd::simd_available() {
                bail!("{p}: key `kernels[{i}]`: the simd kernel needs AVX2, which this CPU does not have");
            }
            kernels.push(kernel);
        }
        if kernels.is_empty() {
            bail!("{p}: key `kernels`: give at least one kernel");
        }
        let triangle_test = match f.triangle_test.as_deref() {
            None => TriangleTest::MollerTrumbore,
            Some(t) => TriangleTest::parse(t)
                .ok_or_else(|| anyhow!("{p}: key `triangle_test`: unknown test {t:?} (mt or watertight)"))?,
        };
        let simd_isa = match f.simd_isa.as_deref() {
            None | Some("auto") => tracer::simd::best_isa(),
            Some(s) => {
                let isa = SimdIsa::parse(s).ok_or_else(|| {
                    anyhow!("{p}: key `simd_isa`: unknown instruction set {s:?} (auto, avx2 or avx512)")
                })?;
                if !kernels.contains(&Kernel::Simd) {
                    bail!("{p}: key `simd_isa`: no cell runs the simd kernel (add \"simd\" to `kernels`)");
                }
                if !isa.available() {
                    bail!("{p}: key `simd_isa`: this CPU does not have {s}");
                }
                Some(isa)
            }
        };
        // Both settings are checked whichever runs, so that a file's `[quick]` section cannot
        // hide a mistake until somebody first runs it with --quick.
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
                bail!(
                    "{p}: key `{prefix}{}`: the image must be at least 1x1",
                    if width == 0 { "width" } else { "height" }
                );
            }
            if width > 16384 || height > 16384 {
                bail!("{p}: key `{prefix}width`/`{prefix}height`: {width}x{height} is larger than 16384");
            }
            if repetitions < 1 {
                bail!("{p}: key `{prefix}repetitions`: {repetitions} must be at least 1");
            }
            if warmup < 0 {
                bail!("{p}: key `{prefix}warmup`: {warmup} must be 0 or more");
            }
        }
        let (width, height, repetitions, warmup) = if quick { quickened } else { full };
        let scene = f.scene.as_deref().map(resolve);
        if let Some(s) = &scene
            && !s.is_file()
        {
            bail!("{p}: key `scene`: scene file {} does not exist", s.display());
        }
        let paper = f.paper.as_deref().map(resolve);
        if let Some(s) = &paper
            && !s.is_file()
        {
            bail!("{p}: key `paper`: file {} does not exist", s.display());
        }
        let name = match f.name {
            Some(n) => n,
            None => path.file_stem().and_then(|s| s.to_str()).unwrap_or("experiment").to_string(),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            bail!("{p}: key `name`: {name:?} must be letters, digits, - or _");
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
            threads: f.threads,
            paper,
        })
    }
}
