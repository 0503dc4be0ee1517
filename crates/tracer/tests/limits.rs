//! The renderer's limits on hostile scenes and meshes: recursion depth and the per-primary ray
//! budget, a camera whose up vector runs along the view, and meshes far from unit scale.

mod common;

use glam::Vec3;
use tracer::procedural::{torus, uv_sphere};
use tracer::ray::NO_HIT_ID;
use tracer::render::MAX_SECONDARY_RAYS;
use tracer::scene::MAX_DEPTH;
use tracer::{CullMode, Mesh, PreparedMesh, Renderer, Scene, TriangleTest};

/// Every material reflects and transmits, so that each hit spawns two rays: the full tree.
fn all_glass(mut s: Scene) -> Scene {
    for m in &mut s.materials {
        m.reflectivity = 0.3;
        m.transparency = 0.6;
        m.ior = 1.5;
    }
    s
}

#[test]
fn max_depth_over_the_limit_is_refused() {
    let mesh = uv_sphere(Vec3::ZERO, 1.0, 12, 6);
    let mut s = common::scene_for(&mesh, 16, 12);
    s.max_depth = 10_000;
    assert_eq!(s.validate().unwrap_err(), "max_depth 10000 is over the limit of 64");
    s.max_depth = MAX_DEPTH;
    s.validate().unwrap();
}

#[test]
fn the_deepest_glass_scene_renders_within_the_ray_budget() {
    let mesh = uv_sphere(Vec3::ZERO, 1.0, 16, 8);
    let r = Renderer::new(2).unwrap();
    // One pixel, through the middle of the glass sphere: its tree is cut at exactly the budget.
    let mut one = all_glass(common::scene_for(&mesh, 1, 1));
    one.max_depth = MAX_DEPTH;
    one.validate().unwrap();
    let c = r.render(&one, &mesh, &PreparedMesh::new(&mesh, CullMode::Bvh), true).counters.unwrap();
    assert_eq!(c.rays_primary, 1);
    assert_eq!(c.rays_reflection + c.rays_refraction, MAX_SECONDARY_RAYS as u64, "{c:?}");

    let mut s = all_glass(common::scene_for(&mesh, 16, 12));
    s.max_depth = MAX_DEPTH;
    for mode in [CullMode::None, CullMode::Bvh] {
        let f = r.render(&s, &mesh, &PreparedMesh::new(&mesh, mode), true);
        let c = f.counters.unwrap();
        let secondary = c.rays_reflection + c.rays_refraction;
        assert!(secondary <= c.rays_primary * MAX_SECONDARY_RAYS as u64, "{mode:?}: {c:?}");
        // The budget bound: depth 10 alone would allow 2,046 per primary, depth 64 far more.
        assert!(secondary > c.rays_primary * 62, "{mode:?}: the tree should go deeper than depth 5: {c:?}");
        assert!(f.rgb.iter().any(|&b| b > 0));
    }
}

/// Timed renders trace breadth first up to depth 10 and recursively beyond it; at both sides of
/// that line they draw the counting render's (recursive) picture.
#[test]
fn timed_renders_of_deep_glass_draw_the_counting_picture() {
    let mesh = uv_sphere(Vec3::ZERO, 1.0, 16, 8);
    let r = Renderer::new(2).unwrap();
    for depth in [10, 11, MAX_DEPTH] {
        let mut s = all_glass(common::scene_for(&mesh, 16, 12));
        s.max_depth = depth;
        for mode in [CullMode::None, CullMode::Bvh] {
            let prep = PreparedMesh::new(&mesh, mode);
            let (counted, timed) = (r.render(&s, &mesh, &prep, true), r.render(&s, &mesh, &prep, false));
            assert_eq!((&counted.rgb, &counted.primary_ids), (&timed.rgb, &timed.primary_ids), "{mode:?} {depth}");
        }
    }
}

#[test]
fn a_camera_up_along_the_view_is_refused() {
    let mesh = uv_sphere(Vec3::ZERO, 1.0, 12, 6);
    let mut s = common::scene_for(&mesh, 16, 12);
    s.camera.look_from = Vec3::new(0.0, 5.0, 0.0);
    s.camera.look_at = Vec3::ZERO;
    for up in [Vec3::Y, -Vec3::Y, Vec3::new(1e-5, 1.0, 0.0)] {
        s.camera.up = up;
        let e = s.validate().unwrap_err();
        assert!(e.starts_with("camera up is parallel to the view direction"), "{up}: {e}");
    }
    s.camera.up = Vec3::ZERO;
    assert_eq!(s.validate().unwrap_err(), "camera up must not be zero");
    s.camera.up = Vec3::Z;
    s.validate().unwrap();
}

fn scaled(mut m: Mesh, scale: f32) -> Mesh {
    let rot = glam::Quat::from_rotation_x(0.6);
    for p in &mut m.positions {
        *p = rot * *p * scale;
    }
    if let Some(n) = &mut m.normals {
        for v in n {
            *v = rot * *v;
        }
    }
    m
}

/// The scale range stated at `tracer::mesh::MIN_RELIABLE_RADIUS`, on a small torus: from radius
/// 2e-13 to 2e12 every primary ray hits what it hits at unit scale and the image is the same but
/// for rounding; at 2e-15 nothing is hit. (A 1,998,000-triangle sphere gave the same, from 1.7e-12,
/// in a longer run.) Before the geometric normal was computed scale-free, 830 of 6,912 pixels
/// changed at 2e-11 and 2e11 (normals of zero length).
#[test]
fn meshes_far_from_unit_scale_render_as_at_unit_scale_within_the_stated_range() {
    let (w, h) = (96, 72);
    let r = Renderer::new(2).unwrap();
    let base = torus(Vec3::ZERO, 1.0, 0.4, 24, 12);
    let render = |m: &Mesh, test| {
        let s = common::scene_for(m, w, h);
        let prep = PreparedMesh::with_options(m, CullMode::Bvh, tracer::Kernel::Scalar, test).unwrap();
        r.render(&s, m, &prep, false)
    };
    let mesh_hits = |ids: &[u32]| ids.iter().filter(|&&i| i != NO_HIT_ID && i < 0xF000_0000).count();
    // The plane-then-edges test multiplies up to four lengths (`n . (e x p)`, with `n = e1 x e2`),
    // so in f32 it underflows below about 1e-9 and overflows above about 1e9: it is checked over
    // 1e-6 to 1e6 only (it is a study of the paper's era, not a default).
    for test in [TriangleTest::MollerTrumbore, TriangleTest::Watertight, TriangleTest::Geometric] {
        let unit = render(&scaled(base.clone(), 1.0), test);
        let scales: &[i32] = if test == TriangleTest::Geometric { &[-6, 6] } else { &[-13, -11, -6, 6, 11, 12] };
        for &k in scales {
            let m = scaled(base.clone(), 10f32.powi(k));
            let f = render(&m, test);
            assert_eq!(f.primary_ids, unit.primary_ids, "{test:?} at 1e{k}");
            let changed = common::differing_pixels(&f, &unit);
            assert!(changed * 100 < (w * h) as usize, "{test:?} at 1e{k}: {changed} pixels changed");
        }
        let gone = render(&scaled(base.clone(), 1e-15), test);
        assert_eq!(mesh_hits(&gone.primary_ids), 0, "{test:?}: below the refused radius nothing is hit");
        assert!(mesh_hits(&unit.primary_ids) > 500);
    }
}

#[test]
fn geometric_normals_are_unit_length_at_any_scale() {
    for k in [-15, -12, -10, 0, 10, 12] {
        let m = scaled(torus(Vec3::ZERO, 1.0, 0.4, 24, 12), 10f32.powi(k));
        for i in 0..m.triangle_count() {
            let n = m.geometric_normal(i);
            assert!((n.length() - 1.0).abs() < 1e-5, "1e{k}, triangle {i}: {n}");
        }
    }
}
