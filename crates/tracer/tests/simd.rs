//! The SIMD kernel against the scalar one: identical closest hits, any-hit answers, cull
//! decisions (through the counters) and whole frames, for every brute-force mode.

use glam::Vec3;
use tracer::brute::{BruteForce, MeshAccel};
use tracer::counters::Counters;
use tracer::cull::{AngleAcos, AngleCosine, DistanceCull, NoCull, Predicate, SphereCull, bounding_spheres, reach_sq};
use tracer::procedural::torus;
use tracer::render::TriangleTest;
use tracer::rng::SplitMix64;
use tracer::simd::{SimdBrute, SimdPred, simd_available};
use tracer::triangle::{MollerTrumbore, TriTest, TriangleSoA, Watertight};
use tracer::{AngleForm, CullMode, Kernel, Mesh, PreparedMesh, Ray, Renderer, Scene};

fn rays(mesh: &Mesh, n: usize, seed: u64) -> Vec<(Ray, f32)> {
    let (lo, hi) = mesh.bounds();
    let (c, size) = (0.5 * (lo + hi), (hi - lo).length());
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|k| {
            let ray = if k % 2 == 0 {
                let o = c + size * rng.unit_vec3();
                let t = c + 0.4 * size * rng.range(0.0, 1.0) * rng.unit_vec3();
                Ray::new(o, (t - o).normalize())
            } else {
                let tri = mesh.triangle((rng.next_u64() % mesh.triangle_count() as u64) as usize);
                Ray::new(tri[0] + 0.3 * (tri[1] - tri[0]) + 0.3 * (tri[2] - tri[0]), rng.unit_vec3())
            };
            (ray, if k % 3 == 0 { size * rng.range(0.05, 1.0) } else { f32::INFINITY })
        })
        .collect()
}

fn compare<P: Predicate + Copy>(mesh: &Mesh, scalar: P, simd: SimdPred<'_>, tris: &TriangleSoA, what: &str) {
    compare_with(mesh, scalar, simd, tris, MollerTrumbore, what);
    compare_with(mesh, scalar, simd, tris, Watertight, &format!("{what} (watertight)"));
}

fn compare_with<P: Predicate, T: TriTest>(
    mesh: &Mesh,
    scalar: P,
    simd: SimdPred<'_>,
    tris: &TriangleSoA,
    test: T,
    what: &str,
) {
    let a = BruteForce { tris, pred: scalar, test };
    let b = SimdBrute { tris, pred: simd, test };
    let (mut ca, mut cb) = (Counters::default(), Counters::default());
    let mut hits = 0;
    for (k, (r, t_max)) in rays(mesh, 3000, 11).iter().enumerate() {
        let ha = a.intersect(r, 0.0, *t_max, &mut ca);
        let hb = b.intersect(r, 0.0, *t_max, &mut cb);
        let bits = |h: Option<(f32, f32, f32, u32)>| h.map(|h| (h.0.to_bits(), h.1.to_bits(), h.2.to_bits(), h.3));
        assert_eq!(bits(ha), bits(hb), "{what}: closest hit of ray {k}");
        assert_eq!(a.occluded(r, 0.0, *t_max, &mut ca), b.occluded(r, 0.0, *t_max, &mut cb), "{what}: occluded {k}");
        assert_eq!(ca, cb, "{what}: counters after ray {k}");
        hits += ha.is_some() as usize;
    }
    assert!(hits > 300, "{what}: only {hits} hits");
}

#[test]
fn simd_matches_scalar_for_every_predicate() {
    if !simd_available() {
        eprintln!("no AVX2 on this CPU: the SIMD kernel is not available, nothing to compare");
        return;
    }
    // 1,539 triangles (not a multiple of 8, so the tail lanes are exercised) and a tiny mesh.
    let big = {
        let mut m = torus(Vec3::ZERO, 1.0, 0.4, 27, 28);
        m.indices.truncate(1539);
        m
    };
    let small = torus(Vec3::new(0.5, 0.2, 0.0), 1.0, 0.3, 3, 3);
    for mesh in [&big, &small] {
        let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
        let reach = reach_sq(&mesh.positions, &mesh.indices);
        let (c, r) = bounding_spheres(&mesh.positions, &mesh.indices);
        let (cx, cy, cz): (Vec<f32>, Vec<f32>, Vec<f32>) =
            (c.iter().map(|v| v.x).collect(), c.iter().map(|v| v.y).collect(), c.iter().map(|v| v.z).collect());
        compare(mesh, NoCull, SimdPred::None, &tris, "none");
        compare(mesh, DistanceCull { reach_sq: &reach }, SimdPred::Distance { reach_sq: &reach }, &tris, "distance");
        compare(
            mesh,
            SphereCull { cx: &cx, cy: &cy, cz: &cz, r: &r },
            SimdPred::Sphere { cx: &cx, cy: &cy, cz: &cz, r: &r },
            &tris,
            "sphere",
        );
        for a in [10.0f32, 30.0, 60.0, 120.0] {
            compare(mesh, AngleAcos { angle_deg: a }, SimdPred::AngleAcos { angle_deg: a }, &tris, "angle acos");
            let k = AngleCosine::new(a);
            compare(mesh, k, SimdPred::AngleCosine { k: k.k }, &tris, "angle cosine");
        }
    }
}

#[test]
fn simd_frames_equal_scalar_frames() {
    if !simd_available() {
        eprintln!("no AVX2 on this CPU: the SIMD kernel is not available, nothing to compare");
        return;
    }
    let mesh = torus(Vec3::ZERO, 1.0, 0.4, 16, 8);
    let (lo, hi) = mesh.bounds();
    let scene = Scene::default_for_mesh(lo, hi, 40, 30);
    let r = Renderer::new(2).unwrap();
    for mode in [
        CullMode::None,
        CullMode::Distance,
        CullMode::Sphere,
        CullMode::Angle { angle_deg: 30.0, form: AngleForm::Cosine },
    ] {
        for test in [TriangleTest::MollerTrumbore, TriangleTest::Watertight] {
            let prep = |k| PreparedMesh::with_options(&mesh, mode, k, test).unwrap();
            let a = r.render(&scene, &mesh, &prep(Kernel::Scalar), true);
            let b = r.render(&scene, &mesh, &prep(Kernel::Simd), true);
            assert_eq!(a, b, "{mode:?} {test:?}");
        }
    }
}
