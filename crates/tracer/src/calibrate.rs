//! Per-test costs of the scalar kernel, measured on a mesh's own triangles and a camera's primary
//! rays, for the runner's cost model (cold code: it allocates and times loops; nothing here runs
//! inside a render).
//!
//! The model (issue 5): a brute-force cell's time ratio to `none` is predicted as
//! `(c_pred x cull tests + c_full' x full tests) / (c_full x full tests of none)`, from the cell's
//! exact counters and the costs measured here, on the scalar kernel's own loop
//! (`BruteForce::intersect` over the camera's primary rays): `c_full` is the `none` kernel's time
//! per (ray, triangle); `c_full'` is the full test (the render's: Möller–Trumbore, watertight or
//! geometric) timed alone on exactly the pairs a predicate
//! passes; `c_pred` is the rest of that predicate's kernel time, per pair (loop and predicate).
//! Two full-test costs are measured because they differ:
//! Möller–Trumbore leaves most far-away triangles after its first barycentric test, so a test on a
//! random triangle (`full_ns`, what `none` does) is cheaper than a test on a triangle that passed a
//! culling predicate (`full_after_pass_ns`: the triangles near the ray, which reach the second
//! cross product more often).

use crate::brute::{BruteForce, MeshAccel};
use crate::camera::Camera;
use crate::counters::NoStats;
use crate::cull::{
    AngleAcos, AngleCosine, DistanceCull, NoCull, Predicate, SphereCull, bounding_spheres_soa, reach_sq,
};
use crate::mesh::Mesh;
use crate::ray::Ray;
use crate::triangle::{Geometric, MollerTrumbore, TriTest, TriangleSoA, Watertight};
use crate::{AngleForm, CullMode, TriangleTest};
use std::hint::black_box;
use std::time::Instant;

/// Costs in nanoseconds per (ray, triangle) pair, one thread.
#[derive(Clone, Debug, PartialEq)]
pub struct Costs {
    /// Möller–Trumbore on every triangle.
    pub full_ns: f64,
    /// Per brute-force culling mode: the predicate's cost per triangle, and the full test's cost
    /// per triangle that passed it, timed on exactly those pairs (`None` when fewer than 1,000
    /// pairs passed; for `none`, `full_ns`), first for primary rays, then for rays leaving the
    /// mesh's surface ([`surface_rays`]: what secondary and shadow rays see).
    pub modes: Vec<ModeCost>,
    /// Rays and triangles per timed pass.
    pub rays: usize,
    pub triangles: usize,
}

/// One mode's costs (see [`Costs::modes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeCost {
    pub mode: CullMode,
    pub pred_ns: f64,
    pub after_pass_ns: Option<f64>,
    pub after_pass_surface_ns: Option<f64>,
}

/// Rays leaving the mesh's surface, as reflection, refraction and shadow rays from the mesh do:
/// from the centroid of evenly spaced triangles, just off the surface, in a direction drawn
/// (seeded, so the same every time) from the hemisphere on the normal's side; about `n` of them.
pub fn surface_rays(mesh: &Mesh, n: usize) -> Vec<Ray> {
    let tris = mesh.triangle_count();
    if tris == 0 {
        return Vec::new();
    }
    let (lo, hi) = mesh.bounds();
    let eps = 1e-4 * (hi - lo).length().max(f32::MIN_POSITIVE);
    let mut rng = crate::rng::SplitMix64::new(0x5eed);
    let step = (tris / n.max(1)).max(1);
    (0..tris)
        .step_by(step)
        .map(|i| {
            let [a, b, c] = mesh.indices[i].map(|k| mesh.positions[k as usize]);
            let nrm = mesh.geometric_normal(i);
            let mut d = rng.unit_vec3();
            if d.dot(nrm) < 0.0 {
                d = -d;
            }
            Ray::new((a + b + c) / 3.0 + nrm * eps, d)
        })
        .collect()
}

/// Times `f` (one pass over all rays and triangles): the fastest of 5 runs, each repeated until it
/// takes at least 20 ms.
fn time_pass(mut f: impl FnMut() -> u64) -> f64 {
    let mut reps = 1u32;
    loop {
        let t0 = Instant::now();
        for _ in 0..reps {
            black_box(f());
        }
        if t0.elapsed().as_secs_f64() >= 0.02 {
            break;
        }
        reps *= 2;
    }
    (0..5)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..reps {
                black_box(f());
            }
            t0.elapsed().as_secs_f64() / reps as f64
        })
        .fold(f64::INFINITY, f64::min)
}

/// The pairs the predicate passes, and the brute-force kernel's time per pass with it and full
/// test `T` (closest hit of every ray: the loop the renderer runs).
fn pred_pass<P: Predicate, T: TriTest>(
    tris: &TriangleSoA,
    rays: &[Ray],
    pred: P,
    time: bool,
) -> (f64, Vec<(u32, u32)>) {
    let mut passed = Vec::new();
    for (k, r) in rays.iter().enumerate() {
        let rd = pred.ray_data(r);
        for i in 0..tris.len() {
            if pred.pass(&rd, i, tris.v0(i)) {
                passed.push((k as u32, i as u32));
            }
        }
    }
    let t = if time { kernel_time(&BruteForce { tris, pred, test: T::default() }, rays) } else { 0.0 };
    (t, passed)
}

fn kernel_time<A: MeshAccel>(accel: &A, rays: &[Ray]) -> f64 {
    time_pass(|| {
        rays.iter().map(|r| accel.intersect(r, 0.0, f32::INFINITY, &mut NoStats).map_or(0, |h| h.3 as u64)).sum()
    })
}

/// The full test `T`'s time per pair over the given pairs (in their order: ray by ray).
fn full_on_pairs<T: TriTest>(tris: &TriangleSoA, rays: &[Ray], pairs: &[(u32, u32)]) -> f64 {
    time_pass(|| {
        let mut hits = 0;
        let mut last = u32::MAX;
        let mut tr = T::prepare(rays[0].origin, rays[0].dir);
        for &(k, i) in pairs {
            let (r, i) = (&rays[k as usize], i as usize);
            if k != last {
                (tr, last) = (T::prepare(r.origin, r.dir), k);
            }
            hits += T::test(&tr, r.origin, r.dir, tris, i, tris.v0(i), 0.0, f32::INFINITY).is_some() as u64;
        }
        hits
    }) / pairs.len() as f64
}

/// Measures the costs for `modes` (brute-force ones; others are skipped) on `mesh`, with the
/// primary rays of `camera` on a grid of about `target_rays` pixels and the full test `test`.
pub fn measure(mesh: &Mesh, camera: &Camera, modes: &[CullMode], target_rays: usize, test: TriangleTest) -> Costs {
    match test {
        TriangleTest::MollerTrumbore => measure_with::<MollerTrumbore>(mesh, camera, modes, target_rays),
        TriangleTest::Watertight => measure_with::<Watertight>(mesh, camera, modes, target_rays),
        TriangleTest::Geometric => measure_with::<Geometric>(mesh, camera, modes, target_rays),
    }
}

fn measure_with<T: TriTest>(mesh: &Mesh, camera: &Camera, modes: &[CullMode], target_rays: usize) -> Costs {
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let basis = camera.basis();
    let (w, h) = (camera.width.max(1), camera.height.max(1));
    let step = (((w as f64 * h as f64) / target_rays.max(1) as f64).sqrt().floor() as u32).max(1);
    let rays: Vec<Ray> = (0..h)
        .step_by(step as usize)
        .flat_map(|y| (0..w).step_by(step as usize).map(move |x| (x, y)))
        .map(|(x, y)| basis.ray(x, y))
        .collect();
    let pairs = (rays.len() * tris.len()) as f64;
    let full_ns = 1e9 * kernel_time(&BruteForce { tris: &tris, pred: NoCull, test: T::default() }, &rays) / pairs;
    let reach = reach_sq(&mesh.positions, &mesh.indices);
    let ([cx, cy, cz], r) = bounding_spheres_soa(&mesh.positions, &mesh.indices);
    let surface = surface_rays(mesh, rays.len());
    let mut out = Vec::new();
    for &mode in modes {
        if mode == CullMode::None {
            let none =
                ModeCost { mode, pred_ns: 0.0, after_pass_ns: Some(full_ns), after_pass_surface_ns: Some(full_ns) };
            out.push(none);
            continue;
        }
        // The kernel's time on the primary rays, and the pairs passed by primary and surface rays.
        let run = |rays: &[Ray], time: bool| match mode {
            CullMode::Angle { angle_deg, form: AngleForm::Acos } => {
                pred_pass::<_, T>(&tris, rays, AngleAcos { angle_deg }, time)
            }
            CullMode::Angle { angle_deg, form: AngleForm::Cosine } => {
                pred_pass::<_, T>(&tris, rays, AngleCosine::new(angle_deg), time)
            }
            CullMode::Distance => pred_pass::<_, T>(&tris, rays, DistanceCull { reach_sq: &reach }, time),
            CullMode::Sphere => pred_pass::<_, T>(&tris, rays, SphereCull { cx: &cx, cy: &cy, cz: &cz, r: &r }, time),
            CullMode::None | CullMode::Bvh | CullMode::Embree => (0.0, Vec::new()),
        };
        if matches!(mode, CullMode::Bvh | CullMode::Embree) {
            continue;
        }
        let (kernel, passed) = run(&rays, true);
        let (_, passed_surface) = run(&surface, false);
        // The full tests on exactly the passed pairs, timed alone (when there are enough of them);
        // the rest of the kernel's time is the predicate's.
        let after_s = if passed.len() >= 1000 { full_on_pairs::<T>(&tris, &rays, &passed) } else { full_ns * 1e-9 };
        let surface_s = (passed_surface.len() >= 1000).then(|| full_on_pairs::<T>(&tris, &surface, &passed_surface));
        let pred_ns = 1e9 * ((kernel - after_s * passed.len() as f64) / pairs).max(0.0);
        out.push(ModeCost {
            mode,
            pred_ns,
            after_pass_ns: (passed.len() >= 1000).then_some(1e9 * after_s),
            after_pass_surface_ns: surface_s.map(|x| 1e9 * x),
        });
    }
    Costs { full_ns, modes: out, rays: rays.len(), triangles: tris.len() }
}
