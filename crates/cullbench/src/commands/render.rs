//! `cullbench render`: one mesh, one mode, one image; wall time and counters.

use crate::cli::{AngleFormArg, ModeArg, RenderArgs};
use crate::config::scene_file;
use crate::mesh::source;
use crate::results::atomic::save_png;
use crate::results::limits::{MAX_IMAGE_SIDE, MAX_THREADS, MIN_ANGLE_DEG};
use crate::results::rows::named_counters;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::process::ExitCode;
use std::time::Instant;
use tracer::TriangleTest;
use tracer::simd::SimdIsa;
use tracer::{AngleForm, Counters, CullMode, Kernel, PreparedMesh, Renderer};

/// The counters as one JSON object, in column order, with `rays_total` last.
struct CountersJson(Counters);

impl Serialize for CountersJson {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let named = named_counters(&self.0);
        let mut m = s.serialize_map(Some(named.len() + 1))?;
        for (k, v) in named {
            m.serialize_entry(k, &v)?;
        }
        m.serialize_entry("rays_total", &self.0.rays_total())?;
        m.end()
    }
}

#[derive(Serialize)]
struct RenderReport {
    mesh: String,
    triangles: usize,
    mode: &'static str,
    angle_deg: Option<f32>,
    angle_form: Option<&'static str>,
    kernel: &'static str,
    triangle_test: &'static str,
    /// The simd kernel's instruction set (`avx2`, `avx512`); absent for other kernels.
    simd_isa: Option<&'static str>,
    width: u32,
    height: u32,
    threads: usize,
    /// Wall time of the timed render (no counting), seconds.
    time_s: f64,
    /// The mode's per-mesh pre-computation (edges; longest sides for `distance`, spheres for
    /// `sphere`, the build for `bvh`), seconds.
    preprocess_s: f64,
    /// Wall time of the separate counting render, seconds (null with --no-counters).
    count_time_s: Option<f64>,
    counters: Option<CountersJson>,
    out: String,
}

pub fn mode_from_args(mode: ModeArg, angle_deg: f32, form: AngleFormArg) -> Result<CullMode> {
    Ok(match mode {
        ModeArg::None => CullMode::None,
        ModeArg::Distance => CullMode::Distance,
        ModeArg::Sphere => CullMode::Sphere,
        ModeArg::Bvh => CullMode::Bvh,
        ModeArg::Embree => CullMode::Embree,
        ModeArg::Angle => {
            if !(angle_deg as f64 >= MIN_ANGLE_DEG && angle_deg <= 180.0) {
                bail!("--angle-deg {angle_deg}: the angle must be in [{MIN_ANGLE_DEG}, 180] degrees");
            }
            CullMode::Angle { angle_deg, form: AngleForm::from(form) }
        }
    })
}

/// What can be checked before loading or rendering anything.
fn check_args(a: &RenderArgs) -> Result<()> {
    if a.width == 0 || a.height == 0 {
        bail!("--width {} --height {}: the image must be at least 1x1", a.width, a.height);
    }
    if a.width > MAX_IMAGE_SIDE || a.height > MAX_IMAGE_SIDE {
        bail!("--width {} --height {}: larger than {MAX_IMAGE_SIDE} pixels per side", a.width, a.height);
    }
    if a.threads > MAX_THREADS {
        bail!("--threads {}: at most {MAX_THREADS} (0 = every core)", a.threads);
    }
    let png = a.out.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        bail!("--out {}: the image is written as PNG; give a file name ending in .png", a.out.display());
    }
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        bail!("--out {}: the folder {} does not exist", a.out.display(), dir.display());
    }
    Ok(())
}

pub fn run(a: &RenderArgs) -> Result<ExitCode> {
    let mode = mode_from_args(a.mode, a.angle_deg, a.angle_form)?;
    check_args(a)?;
    let mesh = source::load_mesh(&a.mesh)?;
    for w in &mesh.warnings {
        eprintln!("cullbench: warning: {}", crate::results::escape::one_line(w));
    }
    let scene_desc = a.scene.as_deref().map(scene_file::read).transpose()?;
    let origin = a.scene.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "default scene".into());
    let (min, max) = mesh.bounds();
    let scene = scene_file::build(scene_desc.as_ref(), &origin, min, max, a.width, a.height)?;
    if let Some(w) = crate::run::reach_warning(&scene, &mesh, std::iter::once(mode)) {
        eprintln!("cullbench: warning: {w}");
    }
    let renderer = Renderer::new(a.threads).context("cannot start the thread pool")?;

    let t0 = Instant::now();
    let kernel = Kernel::from(a.kernel);
    let test = TriangleTest::from(a.triangle_test);
    // In the renderer's pool, as the runner prepares (`run/measure.rs`).
    let mut prep = renderer
        .install(|| PreparedMesh::with_options(&mesh, mode, kernel, test))
        .map_err(|e| anyhow::anyhow!("--mode {} --kernel {}: {e}", mode.name(), kernel.name()))?;
    if let Some(isa) = Option::<SimdIsa>::from(a.simd_isa) {
        prep.set_simd_isa(isa).map_err(|e| anyhow::anyhow!("--simd-isa {}: {e}", isa.name()))?;
    }
    let preprocess_s = t0.elapsed().as_secs_f64();

    let t0 = Instant::now();
    let frame = renderer.render(&scene, &mesh, &prep, false);
    let time_s = t0.elapsed().as_secs_f64();

    let (count_time_s, counters) = if a.no_counters {
        (None, None)
    } else {
        let t0 = Instant::now();
        let counted = renderer.render(&scene, &mesh, &prep, true);
        let dt = t0.elapsed().as_secs_f64();
        if counted.rgb != frame.rgb {
            bail!("internal error: the counting render differs from the timed render");
        }
        (Some(dt), counted.counters)
    };

    let img = image::RgbImage::from_raw(frame.width, frame.height, frame.rgb).context("image buffer size")?;
    save_png(&a.out, &img)?;

    let report = RenderReport {
        mesh: mesh.name.clone(),
        triangles: mesh.triangle_count(),
        mode: mode.name(),
        angle_deg: mode.angle_deg(),
        angle_form: match mode {
            CullMode::Angle { form, .. } => Some(form.name()),
            _ => None,
        },
        kernel: prep.kernel.name(),
        triangle_test: prep.test.name(),
        simd_isa: match (prep.kernel, prep.mode) {
            (Kernel::Simd | Kernel::Fma | Kernel::Eye, m) if !m.is_accelerator() => prep.simd_isa.map(SimdIsa::name),
            _ => None,
        },
        width: a.width,
        height: a.height,
        threads: renderer.threads(),
        time_s,
        preprocess_s,
        count_time_s,
        counters: counters.map(CountersJson),
        out: a.out.display().to_string(),
    };
    if a.json {
        println!("{}", crate::results::escape::json_line(&report));
    } else {
        print_text(&report);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_text(r: &RenderReport) {
    let mode = match (r.angle_deg, r.angle_form) {
        (Some(d), Some(f)) => format!("angle {d} deg ({f})"),
        _ => r.mode.to_string(),
    };
    println!("mesh        {} ({} triangles)", crate::results::escape::one_line(&r.mesh), r.triangles);
    let isa = r.simd_isa.map(|i| format!(" on {i}")).unwrap_or_default();
    println!("mode        {mode} ({} kernel{isa}, {} triangle test)", r.kernel, r.triangle_test);
    println!("image       {}x{} -> {}", r.width, r.height, crate::results::escape::one_line(&r.out));
    println!("threads     {}", r.threads);
    println!("render      {:.4} s", r.time_s);
    println!("preprocess  {:.6} s", r.preprocess_s);
    if let Some(CountersJson(c)) = &r.counters {
        println!("counting    {:.4} s (separate pass)", r.count_time_s.unwrap_or(0.0));
        println!(
            "rays        {} total: {} primary, {} shadow, {} reflection, {} refraction",
            c.rays_total(),
            c.rays_primary,
            c.rays_shadow,
            c.rays_reflection,
            c.rays_refraction
        );
        println!("cull tests  {}", c.cull_tests);
        println!("tri tests   {}", c.triangle_tests);
        println!("tri hits    {}", c.triangle_hits);
        println!("obj tests   {}", c.object_tests);
        if c.nodes_visited > 0 {
            println!("bvh nodes   {}", c.nodes_visited);
        }
    }
}
