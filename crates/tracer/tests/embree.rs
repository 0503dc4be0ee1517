//! Embree (cargo feature `embree`) against brute force on seeded rays and on a whole render. Its
//! triangle test is not Möller–Trumbore, so it is held to "the same surfaces": the same triangle
//! on nearly every ray, distances within 1e-4, and a render within 0.5 % of the reference pixels.
#![cfg(feature = "embree")]

mod common;

use common::{differing_pixels, scene_for};
use glam::Vec3;
use tracer::brute::{BruteForce, MeshAccel};
use tracer::counters::NoStats;
use tracer::cull::NoCull;
use tracer::embree::EmbreeMesh;
use tracer::procedural::torus;
use tracer::rng::SplitMix64;
use tracer::triangle::TriangleSoA;
use tracer::{CullMode, Kernel, PreparedMesh, Ray, Renderer};

#[test]
fn embree_finds_the_same_surfaces_as_brute_force() {
    let mesh = torus(Vec3::ZERO, 1.0, 0.35, 48, 24);
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let brute = BruteForce::new(&tris, NoCull);
    let e = EmbreeMesh::build(&mesh.positions, &mesh.indices).unwrap();
    let mut rng = SplitMix64::new(21);
    let (mut n, mut other_triangle, mut occ_disagree, mut hits) = (0, 0, 0, 0);
    for _ in 0..20_000 {
        let o = 3.0 * rng.unit_vec3();
        let t = 0.8 * rng.range(0.0, 1.0) * rng.unit_vec3();
        let r = Ray::new(o, (t - o).normalize());
        let a = brute.intersect(&r, 0.0, f32::INFINITY, &mut NoStats);
        let b = e.intersect(&r, 0.0, f32::INFINITY, &mut NoStats);
        n += 1;
        match (a, b) {
            (Some(x), Some(y)) => {
                hits += 1;
                assert!((x.0 - y.0).abs() <= 1e-4 * x.0, "distance {} vs {}", x.0, y.0);
                other_triangle += (x.3 != y.3) as usize;
            }
            (None, None) => {}
            _ => other_triangle += 1,
        }
        occ_disagree += (brute.occluded(&r, 0.0, 2.0, &mut NoStats) != e.occluded(&r, 0.0, 2.0, &mut NoStats)) as usize;
    }
    eprintln!(
        "embree: {other_triangle} of {n} rays on another triangle (edges), {occ_disagree} occlusion disagreements"
    );
    assert!(hits > 5_000);
    assert!(other_triangle * 1000 <= n, "{other_triangle} of {n}");
    assert!(occ_disagree * 1000 <= n, "{occ_disagree} of {n}");
}

#[test]
fn embree_render_is_within_half_a_percent_of_the_reference() {
    let mesh = torus(Vec3::ZERO, 1.0, 0.4, 32, 16);
    let scene = scene_for(&mesh, 64, 48);
    let r = Renderer::new(2).unwrap();
    let a = r.render(&scene, &mesh, &PreparedMesh::new(&mesh, CullMode::None), false);
    let b =
        r.render(&scene, &mesh, &PreparedMesh::with_kernel(&mesh, CullMode::Embree, Kernel::Scalar).unwrap(), false);
    let differing = differing_pixels(&a, &b);
    eprintln!("embree render: {differing} of {} pixels differ from none", 64 * 48);
    assert!(differing * 200 <= 64 * 48, "{differing} pixels differ");
}
