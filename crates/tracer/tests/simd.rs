//! The SIMD kernel against the scalar one: identical closest hits, any-hit answers, cull
//! decisions (through the counters) and whole frames, for every brute-force mode.

mod common;

use common::{centre_and_size, hit_bits, random_triangle, ray_from_outside, scene_for};
use glam::Vec3;
use tracer::brute::{BruteForce, MeshAccel};
use tracer::counters::{Counters, NoStats};
use tracer::cull::{
    AngleAcos, AngleCosine, DistanceCull, DistanceEye, EyeTable, NoCull, SphereCull, bounding_spheres_soa, reach_sq,
};
use tracer::procedural::torus;
use tracer::rng::SplitMix64;
use tracer::simd::{Avx2, Avx512, Isa, SimdBrute, SimdIsa, SimdPredicate, simd_available};
use tracer::triangle::{MollerTrumbore, TriTest, TriangleSoA, Watertight};
use tracer::{AngleForm, CullMode, Kernel, Mesh, PreparedMesh, Ray, Renderer, TriangleTest};

fn rays(mesh: &Mesh, n: usize, seed: u64) -> Vec<(Ray, f32)> {
    let (c, size) = centre_and_size(mesh);
    let mut rng = SplitMix64::new(seed);
    (0..n)
        .map(|k| {
            let ray = if k % 2 == 0 {
                ray_from_outside(&mut rng, c, size, 0.4)
            } else {
                let tri = mesh.triangle(random_triangle(&mut rng, mesh));
                Ray::new(tri[0] + 0.3 * (tri[1] - tri[0]) + 0.3 * (tri[2] - tri[0]), rng.unit_vec3())
            };
            (ray, if k % 3 == 0 { size * rng.range(0.05, 1.0) } else { f32::INFINITY })
        })
        .collect()
}

/// Every available instruction set, both full tests.
fn compare<P: SimdPredicate + Copy>(mesh: &Mesh, pred: P, tris: &TriangleSoA, what: &str) {
    let mut isas = 0;
    if SimdIsa::Avx2.available() {
        compare_with(mesh, pred, tris, MollerTrumbore, Avx2, &format!("{what} avx2"));
        compare_with(mesh, pred, tris, Watertight, Avx2, &format!("{what} avx2 (watertight)"));
        isas += 1;
    }
    if SimdIsa::Avx512.available() {
        compare_with(mesh, pred, tris, MollerTrumbore, Avx512, &format!("{what} avx512"));
        compare_with(mesh, pred, tris, Watertight, Avx512, &format!("{what} avx512 (watertight)"));
        isas += 1;
    } else {
        eprintln!("no AVX-512 on this CPU: only the AVX2 kernel is compared");
    }
    assert!(isas > 0);
}

fn compare_with<P: SimdPredicate + Copy, T: TriTest, I: Isa>(
    mesh: &Mesh,
    pred: P,
    tris: &TriangleSoA,
    test: T,
    isa: I,
    what: &str,
) {
    let a = BruteForce { tris, pred, test };
    let b = SimdBrute::new(tris, pred, test, isa).expect("the instruction set was checked");
    let (mut ca, mut cb) = (Counters::default(), Counters::default());
    let mut hits = 0;
    let rays = rays(mesh, 3000, 11);
    for (k, (r, t_max)) in rays.iter().enumerate() {
        let ha = a.intersect(r, 0.0, *t_max, &mut ca);
        let hb = b.intersect(r, 0.0, *t_max, &mut cb);
        assert_eq!(hit_bits(ha), hit_bits(hb), "{what}: closest hit of ray {k}");
        assert_eq!(a.occluded(r, 0.0, *t_max, &mut ca), b.occluded(r, 0.0, *t_max, &mut cb), "{what}: occluded {k}");
        assert_eq!(ca, cb, "{what}: counters after ray {k}");
        hits += ha.is_some() as usize;
    }
    assert!(hits > 300, "{what}: only {hits} hits");
    // The blocked kernel gives every ray the one-ray kernel's closest hit, in blocks of several
    // sizes (1, fewer than the lanes, and more than a chunk's worth of rays).
    let (rs, tm): (Vec<Ray>, Vec<f32>) = rays.iter().copied().unzip();
    for block in [1, 5, 700, rs.len()] {
        for (c, (rc, tc)) in rs.chunks(block).zip(tm.chunks(block)).enumerate() {
            let mut out = vec![Some((1.0, 2.0, 3.0, 4)); rc.len()];
            b.intersect_many(rc, 0.0, tc, &mut out);
            for (k, (r, t)) in rc.iter().zip(tc).enumerate() {
                let one = a.intersect(r, 0.0, *t, &mut Counters::default());
                assert_eq!(
                    hit_bits(out[k]),
                    hit_bits(one),
                    "{what}: intersect_many, block {block}, ray {}",
                    c * block + k
                );
            }
            // The blocked any-hit query gives the one-ray answer (it starts from `true`, so a
            // block that wrote nothing fails).
            let mut blocked = vec![true; rc.len()];
            b.occluded_many(rc, 0.0, tc, &mut blocked);
            for (k, (r, t)) in rc.iter().zip(tc).enumerate() {
                let one = a.occluded(r, 0.0, *t, &mut Counters::default());
                assert_eq!(blocked[k], one, "{what}: occluded_many, block {block}, ray {}", c * block + k);
            }
        }
    }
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
        let ([cx, cy, cz], r) = bounding_spheres_soa(&mesh.positions, &mesh.indices);
        compare(mesh, NoCull, &tris, "none");
        compare(mesh, DistanceCull { reach_sq: &reach }, &tris, "distance");
        compare(mesh, SphereCull { cx: &cx, cy: &cy, cz: &cz, r: &r }, &tris, "sphere");
        for a in [10.0f32, 30.0, 60.0, 120.0] {
            compare(mesh, AngleAcos { angle_deg: a }, &tris, "angle acos");
            compare(mesh, AngleCosine::new(a), &tris, "angle cosine");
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
    let scene = scene_for(&mesh, 40, 30);
    let r = Renderer::new(2).unwrap();
    for mode in [
        CullMode::None,
        CullMode::Distance,
        CullMode::Sphere,
        CullMode::Angle { angle_deg: 30.0, form: AngleForm::Cosine },
    ] {
        for test in [TriangleTest::MollerTrumbore, TriangleTest::Watertight, TriangleTest::Geometric] {
            let prep = |k| PreparedMesh::with_options(&mesh, mode, k, test).unwrap();
            let a = r.render(&scene, &mesh, &prep(Kernel::Scalar), true);
            let a_timed = r.render(&scene, &mesh, &prep(Kernel::Scalar), false);
            for isa in [SimdIsa::Avx2, SimdIsa::Avx512] {
                if !isa.available() {
                    continue;
                }
                let mut p = prep(Kernel::Simd);
                p.set_simd_isa(isa).unwrap();
                let b = r.render(&scene, &mesh, &p, true);
                assert_eq!(a, b, "{mode:?} {test:?} {isa:?}: counting renders");
                // Timed renders run the primary rays through the blocked kernel.
                let b_timed = r.render(&scene, &mesh, &p, false);
                assert_eq!(
                    (&a_timed.rgb, &a_timed.primary_ids),
                    (&b_timed.rgb, &b_timed.primary_ids),
                    "{mode:?} {test:?} {isa:?}: timed renders"
                );
                assert_eq!(
                    (&a.rgb, &a.primary_ids),
                    (&b_timed.rgb, &b_timed.primary_ids),
                    "{mode:?} {test:?} {isa:?}: timed against counting"
                );
            }
        }
    }
}

/// The fma kernel rounds differently, so it is compared with the scalar kernel up to rounding:
/// the same hit or miss on all but a few rays (rays through shared edges and vertices), the
/// same distance within 1e-4 where both hit (from 1e-4 along the ray), and its own blocked
/// queries equal its one-ray ones bit for bit (the same operations in the same order).
#[test]
fn fma_kernel_agrees_with_scalar_up_to_rounding() {
    if !simd_available() {
        eprintln!("no AVX2 on this CPU: the SIMD kernel is not available, nothing to compare");
        return;
    }
    let mesh = torus(Vec3::ZERO, 1.0, 0.4, 27, 28);
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let reach = reach_sq(&mesh.positions, &mesh.indices);
    if SimdIsa::Avx2.available() {
        fma_against_scalar(&mesh, &tris, NoCull, tracer::simd::Fma(Avx2), "none avx2");
        fma_against_scalar(&mesh, &tris, DistanceCull { reach_sq: &reach }, tracer::simd::Fma(Avx2), "distance avx2");
    }
    if SimdIsa::Avx512.available() {
        fma_against_scalar(&mesh, &tris, NoCull, tracer::simd::Fma(Avx512), "none avx512");
        let d = DistanceCull { reach_sq: &reach };
        fma_against_scalar(&mesh, &tris, d, tracer::simd::Fma(Avx512), "distance avx512");
        fma_against_scalar(&mesh, &tris, AngleCosine::new(30.0), tracer::simd::Fma(Avx512), "cosine avx512");
    }
}

/// The eye kernel (the fma kernel with the distance comparison's shared-point form for rays from
/// the camera's eye or to a light) against the scalar kernel's distance mode, up to rounding as
/// for fma: on rays from the eye towards the mesh and on shadow rays to the light, which take the
/// form, and on other rays, which do not. Its blocked queries equal its one-ray ones bit for bit;
/// and on the eye's and the light's rays it passes no fewer triangles than the scalar comparison,
/// at most 1 % more (its slack and band).
#[test]
fn eye_kernel_agrees_with_scalar_up_to_rounding() {
    if !SimdIsa::Avx2.available() {
        eprintln!("no AVX2 on this CPU: the SIMD kernel is not available, nothing to compare");
        return;
    }
    let mesh = torus(Vec3::ZERO, 1.0, 0.4, 27, 28);
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let reach = reach_sq(&mesh.positions, &mesh.indices);
    let (c, size) = centre_and_size(&mesh);
    let eye = c + Vec3::new(0.3, 0.5, 2.5) * size;
    let table = EyeTable::new([&tris.v0x, &tris.v0y, &tris.v0z], &reach, eye);
    let mut rng = SplitMix64::new(11);
    let from_eye: Vec<(Ray, f32)> = (0..3000)
        .map(|k| {
            let tri = mesh.triangle(random_triangle(&mut rng, &mesh));
            let target = tri[0] + 0.3 * (tri[1] - tri[0]) + 0.3 * (tri[2] - tri[0]) + 0.2 * size * rng.unit_vec3();
            (Ray::new(eye, (target - eye).normalize()), if k % 3 == 0 { 2.0 * size } else { f32::INFINITY })
        })
        .collect();
    let exact = DistanceCull { reach_sq: &reach };
    let light = c + Vec3::new(-1.5, 2.0, 1.0) * size;
    let v0 = [&tris.v0x[..], &tris.v0y[..], &tris.v0z[..]];
    let tables = [table, EyeTable::toward(v0, &reach, light)];
    let eye_form = DistanceEye { reach_sq: &reach, tables: &tables };
    // Shadow rays as the renderer makes them: from a point of the mesh, lifted off it, to the
    // light, the segment ending there.
    let to_light: Vec<(Ray, f32)> = (0..3000)
        .map(|_| {
            let tri = mesh.triangle(random_triangle(&mut rng, &mesh));
            let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
            let p = tri[0] + 0.3 * (tri[1] - tri[0]) + 0.3 * (tri[2] - tri[0]) + 1e-3 * size * n;
            let (dist, dir) = ((light - p).length(), (light - p) / (light - p).length());
            (Ray::new(p, dir), dist)
        })
        .collect();
    let others = rays(&mesh, 3000, 5);
    let sets = [(&from_eye, "rays from the eye"), (&to_light, "shadow rays"), (&others, "other rays")];
    for (rays, what) in sets {
        fma_against_scalar_on(&tris, exact, eye_form, tracer::simd::Fma(Avx2), rays, &format!("eye avx2, {what}"));
        if SimdIsa::Avx512.available() {
            let isa = tracer::simd::Fma(Avx512);
            fma_against_scalar_on(&tris, exact, eye_form, isa, rays, &format!("eye avx512, {what}"));
        }
    }
    // Every ray from the eye takes the eye's table and every shadow ray the light's; the
    // counters count the forms' decisions.
    let b = SimdBrute::new(&tris, eye_form, MollerTrumbore, tracer::simd::Fma(Avx2)).unwrap();
    let a = BruteForce { tris: &tris, pred: exact, test: MollerTrumbore };
    for (set, table) in [(&from_eye, 0), (&to_light, 1)] {
        let (mut ca, mut cb) = (Counters::default(), Counters::default());
        for (r, t) in set.iter() {
            assert_eq!(eye_form.eye_of(r.origin, r.dir, *t), Some(table));
            if table == 0 {
                a.intersect(r, 1e-4, *t, &mut ca);
                b.intersect(r, 1e-4, *t, &mut cb);
            } else {
                a.occluded(r, 1e-4, *t, &mut ca);
                b.occluded(r, 1e-4, *t, &mut cb);
            }
        }
        let what = format!("table {table}");
        assert_eq!(ca.cull_tests, cb.cull_tests, "{what}");
        assert!(cb.triangle_tests >= ca.triangle_tests, "{what}: {} < {}", cb.triangle_tests, ca.triangle_tests);
        let most = ca.triangle_tests + ca.triangle_tests / 100;
        assert!(cb.triangle_tests <= most, "{what}: {} against {}", cb.triangle_tests, ca.triangle_tests);
    }
    for (r, t) in &others {
        assert_eq!(eye_form.eye_of(r.origin, r.dir, *t), None, "a ray from {} along {}", r.origin, r.dir);
    }
}

fn fma_against_scalar<P: SimdPredicate + Copy, I: Isa>(mesh: &Mesh, tris: &TriangleSoA, pred: P, isa: I, what: &str) {
    fma_against_scalar_on(tris, pred, pred, isa, &rays(mesh, 3000, 5), what);
}

/// The scalar kernel with predicate `pa` against the SIMD kernel `isa` with `pb` on `rays`.
fn fma_against_scalar_on<P: SimdPredicate + Copy, Q: SimdPredicate + Copy, I: Isa>(
    tris: &TriangleSoA,
    pa: P,
    pb: Q,
    isa: I,
    rays: &[(Ray, f32)],
    what: &str,
) {
    let a = BruteForce { tris, pred: pa, test: MollerTrumbore };
    let b = SimdBrute::new(tris, pb, MollerTrumbore, isa).expect("the instruction set was checked");
    // Half the rays start on a triangle: at t = 0 the two roundings can disagree about
    // hitting it (the renderer lifts its origins off the surface), so both start a little out.
    const T_MIN: f32 = 1e-4;
    let (mut differ, mut hits) = (0, 0);
    for (k, (r, t_max)) in rays.iter().enumerate() {
        let (ha, hb) =
            (a.intersect(r, T_MIN, *t_max, &mut Counters::default()), b.intersect(r, T_MIN, *t_max, &mut NoStats));
        match (ha, hb) {
            (Some(x), Some(y)) => {
                hits += 1;
                assert!((x.0 - y.0).abs() <= 1e-4 * x.0.abs().max(1.0), "{what}: ray {k}: t {} against {}", x.0, y.0);
            }
            (None, None) => {}
            _ => differ += 1,
        }
        let occ = a.occluded(r, T_MIN, *t_max, &mut Counters::default()) != b.occluded(r, T_MIN, *t_max, &mut NoStats);
        differ += occ as usize;
    }
    assert!(hits > 300, "{what}: only {hits} hits");
    assert!(differ <= rays.len() / 200, "{what}: {differ} of {} rays disagree", rays.len());
    let (rs, tm): (Vec<Ray>, Vec<f32>) = rays.iter().copied().unzip();
    let mut out = vec![None; rs.len()];
    b.intersect_many(&rs, 0.0, &tm, &mut out);
    let mut blocked = vec![true; rs.len()];
    b.occluded_many(&rs, 0.0, &tm, &mut blocked);
    for (k, (r, t)) in rs.iter().zip(&tm).enumerate() {
        assert_eq!(hit_bits(out[k]), hit_bits(b.intersect(r, 0.0, *t, &mut NoStats)), "{what}: intersect_many {k}");
        assert_eq!(blocked[k], b.occluded(r, 0.0, *t, &mut NoStats), "{what}: occluded_many {k}");
    }
}
