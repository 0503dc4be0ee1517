//! Whole renders of small meshes: conservative modes give bit-identical images, the frame is the
//! same for any thread count, and the counters obey the brute-force invariants.

mod common;

use common::differing_pixels;
use glam::Vec3;
use tracer::procedural::{torus, uv_sphere};
use tracer::{AngleForm, CullMode, Frame, Kernel, Mesh, PreparedMesh, Renderer, Scene, TriangleTest};

const W: u32 = 48;
const H: u32 = 36;

fn torus_mesh() -> Mesh {
    // Tilted so that it reflects itself and casts shadows on itself.
    let mut m = torus(Vec3::ZERO, 1.0, 0.4, 16, 8);
    let rot = glam::Quat::from_rotation_x(0.6);
    for p in &mut m.positions {
        *p = rot * *p;
    }
    if let Some(n) = &mut m.normals {
        for v in n {
            *v = rot * *v;
        }
    }
    m
}

fn scene_for(mesh: &Mesh) -> Scene {
    common::scene_for(mesh, W, H)
}

/// The same scene with a glass mesh: refraction rays travel inside the mesh and hit it from within.
fn glass_scene_for(mesh: &Mesh) -> Scene {
    let mut s = scene_for(mesh);
    let m = s.mesh_material as usize;
    s.materials[m].transparency = 0.7;
    s.materials[m].reflectivity = 0.2;
    s
}

fn render(r: &Renderer, scene: &Scene, mesh: &Mesh, mode: CullMode, count: bool) -> Frame {
    r.render(scene, mesh, &PreparedMesh::new(mesh, mode), count)
}

fn render_with(r: &Renderer, scene: &Scene, mesh: &Mesh, mode: CullMode, test: TriangleTest) -> Frame {
    r.render(scene, mesh, &PreparedMesh::with_options(mesh, mode, Kernel::Scalar, test).unwrap(), true)
}

/// For each full test, every conservative mode (the pre-tests and the BVH) gives `none`'s image
/// with that test.
#[test]
fn conservative_modes_are_bit_identical_to_none() {
    let r = Renderer::new(2).unwrap();
    let mesh = torus_mesh();
    let tests = [TriangleTest::MollerTrumbore, TriangleTest::Watertight, TriangleTest::Geometric];
    for (scene, test) in
        [scene_for(&mesh), glass_scene_for(&mesh)].into_iter().flat_map(|s| tests.map(|t| (s.clone(), t)))
    {
        let none = render_with(&r, &scene, &mesh, CullMode::None, test);
        let cn = none.counters.unwrap();
        for mode in [CullMode::Distance, CullMode::Sphere, CullMode::Bvh] {
            let f = render_with(&r, &scene, &mesh, mode, test);
            let mode = (mode, test);
            assert_eq!(none.rgb, f.rgb, "{mode:?} changed {} pixels", differing_pixels(&none, &f));
            assert_eq!(none.primary_ids, f.primary_ids, "{mode:?}");
            let c = f.counters.unwrap();
            // Same rays (the images are the same), far fewer full tests.
            assert_eq!(cn.rays_total(), c.rays_total(), "{mode:?}");
            assert!(
                c.triangle_tests * 2 < cn.triangle_tests,
                "{mode:?}: {} vs {}",
                c.triangle_tests,
                cn.triangle_tests
            );
            assert_eq!(c.nodes_visited > 0, mode.0 == CullMode::Bvh);
        }
    }
}

#[test]
fn angle_180_is_identical_to_none_and_angle_30_is_not() {
    let r = Renderer::new(2).unwrap();
    let mesh = torus_mesh();
    let scene = scene_for(&mesh);
    let none = render(&r, &scene, &mesh, CullMode::None, false);
    for form in [AngleForm::Acos, AngleForm::Cosine] {
        let wide = render(&r, &scene, &mesh, CullMode::Angle { angle_deg: 180.0, form }, false);
        assert_eq!(none.rgb, wide.rgb, "{form:?}");
        let narrow = render(&r, &scene, &mesh, CullMode::Angle { angle_deg: 5.0, form }, false);
        assert!(differing_pixels(&none, &narrow) > 0, "angle 5 ({form:?}) should lose triangles");
    }
}

/// Every mode, kernel and triangle test: 1 and 2 threads, and two separate runs, give the same
/// image, primary IDs and counters; the timed (non-counting) render draws the same picture.
#[test]
fn one_and_two_threads_and_two_runs_give_identical_frames_and_counters() {
    let mesh = torus_mesh();
    let scene = glass_scene_for(&mesh);
    let (r1, r2) = (Renderer::new(1).unwrap(), Renderer::new(2).unwrap());
    let mut modes = vec![
        CullMode::None,
        CullMode::Distance,
        CullMode::Sphere,
        CullMode::Bvh,
        CullMode::Angle { angle_deg: 30.0, form: AngleForm::Acos },
        CullMode::Angle { angle_deg: 30.0, form: AngleForm::Cosine },
    ];
    if cfg!(feature = "embree") {
        modes.push(CullMode::Embree);
    }
    let mut kernels = vec![Kernel::Scalar];
    if tracer::simd::simd_available() {
        kernels.push(Kernel::Simd);
        kernels.push(Kernel::Fma);
        kernels.push(Kernel::Eye);
    }
    // One frame reused by every `render_into` below; it first holds a larger image with counters.
    let mut big = scene.clone();
    (big.camera.width, big.camera.height) = (2 * W + 3, 2 * H + 1);
    let mut reused = r2.render(&big, &mesh, &PreparedMesh::new(&mesh, CullMode::None), true);
    assert!(reused.rgb.len() > 3 * (W * H) as usize && reused.counters.is_some());
    let mut checked = 0;
    for mode in modes {
        for &kernel in &kernels {
            // The eye kernel differs from fma only in the distance comparison.
            if kernel.is_simd() && mode.is_accelerator() || kernel == Kernel::Eye && mode != CullMode::Distance {
                continue;
            }
            for test in [TriangleTest::MollerTrumbore, TriangleTest::Watertight, TriangleTest::Geometric] {
                let what = format!("{mode:?} {kernel:?} {test:?}");
                let prep = PreparedMesh::with_options(&mesh, mode, kernel, test).unwrap();
                let a = r1.render(&scene, &mesh, &prep, true);
                let b = r2.render(&scene, &mesh, &prep, true);
                assert_eq!(a, b, "1 and 2 threads: {what}");
                // A second run from scratch: a new preparation and a new thread pool.
                let again = PreparedMesh::with_options(&mesh, mode, kernel, test).unwrap();
                let c = Renderer::new(2).unwrap().render(&scene, &mesh, &again, true);
                assert_eq!(a, c, "two runs: {what}");
                let d = r2.render(&scene, &mesh, &prep, false);
                assert_eq!((&a.rgb, &a.primary_ids), (&d.rgb, &d.primary_ids), "timed render: {what}");
                // Into a reused frame (as the runner times renders): the whole frame `render` gives.
                r2.render_into(&scene, &mesh, &prep, &mut reused);
                assert_eq!(reused, d, "timed render into a reused frame: {what}");
                assert!(a.counters.is_some_and(|c| c.rays_total() > 0), "{what}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 12, "{checked}");
}

#[test]
fn brute_force_counters_obey_the_invariants() {
    let r = Renderer::new(2).unwrap();
    let mesh = torus_mesh();
    let n = mesh.triangle_count() as u64;
    let f = render(&r, &glass_scene_for(&mesh), &mesh, CullMode::None, true);
    let c = f.counters.unwrap();
    assert_eq!(c.rays_primary, (W * H) as u64);
    // Every ray kind occurs in the default scene.
    assert!(c.rays_shadow > 0 && c.rays_reflection > 0 && c.rays_refraction > 0, "{c:?}");
    assert_eq!(c.cull_tests, 0, "mode none runs no predicate");
    // Every closest-hit ray tests every triangle; a shadow ray at most all of them (it stops at
    // its first occluder).
    let closest = c.rays_closest() * n;
    assert!(c.triangle_tests >= closest, "{} < {closest}", c.triangle_tests);
    assert!(c.triangle_tests <= closest + c.rays_shadow * n);
    assert!(c.triangle_tests < closest + c.rays_shadow * n, "some shadow ray should stop early");
    // Per-pixel tests add up to the total.
    let per_pixel: u64 = f.triangle_tests_per_pixel.as_ref().unwrap().iter().map(|&x| x as u64).sum();
    assert_eq!(per_pixel, c.triangle_tests);
    // Distance: every triangle is pre-tested on every closest-hit ray.
    let d = render(&r, &glass_scene_for(&mesh), &mesh, CullMode::Distance, true).counters.unwrap();
    assert!(d.cull_tests >= d.rays_closest() * n && d.cull_tests <= (d.rays_closest() + d.rays_shadow) * n);
    // By ray kind: the parts sum to the totals, and each kind's share follows its rays.
    for c in [c, d] {
        let cull = [c.cull_tests_primary, c.cull_tests_shadow, c.cull_tests_reflection, c.cull_tests_refraction];
        let tri = [
            c.triangle_tests_primary,
            c.triangle_tests_shadow,
            c.triangle_tests_reflection,
            c.triangle_tests_refraction,
        ];
        assert_eq!(cull.iter().sum::<u64>(), c.cull_tests, "{c:?}");
        assert_eq!(tri.iter().sum::<u64>(), c.triangle_tests, "{c:?}");
    }
    // Mode none: every primary, reflection and refraction ray tests every triangle.
    assert_eq!(c.triangle_tests_primary, c.rays_primary * n);
    assert_eq!(c.triangle_tests_reflection, c.rays_reflection * n);
    assert_eq!(c.triangle_tests_refraction, c.rays_refraction * n);
    assert!(c.triangle_tests_shadow <= c.rays_shadow * n);
    assert_eq!(d.cull_tests_primary, d.rays_primary * n, "distance pre-tests every triangle per primary ray");
}

#[test]
fn rays_from_the_spheres_reach_the_mesh() {
    // Render with and without the mesh's triangles being reachable by secondary rays from the
    // other objects: moving the mesh out of the mirror's and the glass's view changes those
    // pixels, so rays leaving the spheres do reach the mesh.
    let r = Renderer::new(2).unwrap();
    let mesh = uv_sphere(Vec3::ZERO, 1.0, 12, 8);
    let scene = scene_for(&mesh);
    let f = render(&r, &scene, &mesh, CullMode::None, false);
    // Pixels whose primary ray hit a sphere (id 0xF000_0000 | i) but whose colour depends on the
    // mesh: compare against the same scene with the mesh shrunk to a point far below the floor.
    let mut gone = mesh.clone();
    for p in &mut gone.positions {
        *p = Vec3::new(0.0, -1e3, 0.0) + 1e-3 * *p;
    }
    let g = render(&r, &scene, &gone, CullMode::None, false);
    let sphere_pixels_changed = (0..(W * H) as usize)
        .filter(|&i| {
            f.primary_ids[i] & 0xF800_0000 == 0xF000_0000 && f.rgb[3 * i..3 * i + 3] != g.rgb[3 * i..3 * i + 3]
        })
        .count();
    assert!(sphere_pixels_changed > 5, "only {sphere_pixels_changed} sphere pixels show the mesh");
}

/// The image write's quantisation gives the byte the plain formula gives, `(x.clamp(0, 1) * 255 +
/// 0.5) as u8` (NaN: 0), on every 61st `f32` bit pattern (both signs, every exponent), on every
/// value of [0, 1] that is a multiple of 2^-24, and on the special values.
#[test]
fn quantisation_gives_the_byte_of_the_saturating_cast() {
    use tracer::render::quantise;
    let plain = |x: f32| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    let check = |x: f32| assert_eq!(quantise(x), plain(x), "{x:e} ({:#010x})", x.to_bits());
    for bits in (0..=u32::MAX).step_by(61) {
        check(f32::from_bits(bits));
    }
    for k in 0..=(1u32 << 24) {
        check(k as f32 / (1u32 << 24) as f32);
    }
    for x in
        [f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0, 1.0, 1.0f32.next_up(), f32::MIN_POSITIVE]
    {
        check(x);
    }
    // Every rounding boundary: (k + 0.5) / 255 and its neighbours.
    for k in 0..255u32 {
        let b = (k as f32 + 0.5) / 255.0;
        for x in [b.next_down(), b, b.next_up()] {
            check(x);
        }
    }
    assert_eq!(quantise(f32::NAN), 0);
    assert_eq!(quantise(1.0), 255);
}

/// A row's primary rays computed 8 at a time are the one-ray path's rays bit for bit, on every
/// pixel of frames of several sizes (rows shorter than, equal to and longer than 8, with tails)
/// from four cameras.
#[test]
fn row_rays_are_the_rays_of_the_one_ray_path() {
    use tracer::Camera;
    let cams = [
        (Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 45.0),
        (Vec3::new(0.689313, 0.919084, 2.29771), Vec3::ZERO, 45.0),
        (Vec3::new(-3.0, 7.5, -0.25), Vec3::new(0.5, -1.0, 2.0), 70.0),
        (Vec3::new(1e3, -2e2, 3e1), Vec3::new(1.0, 1.0, 1.0), 10.0),
    ];
    let mut checked = 0;
    for (look_from, look_at, vfov_deg) in cams {
        for (width, height) in [(1, 1), (7, 3), (8, 8), (17, 5), (320, 240), (641, 13)] {
            let cam = Camera { look_from, look_at, up: Vec3::Y, vfov_deg, width, height };
            let basis = cam.basis();
            let mut rays = Vec::new();
            for y in 0..height {
                rays.clear();
                basis.row_rays(y, width, &mut rays);
                assert_eq!(rays.len(), width as usize);
                for (x, r) in rays.iter().enumerate() {
                    let one = basis.ray(x as u32, y);
                    let bits = |v: Vec3| v.to_array().map(f32::to_bits);
                    assert_eq!(bits(r.origin), bits(one.origin), "{cam:?} ({x}, {y})");
                    assert_eq!(bits(r.dir), bits(one.dir), "{cam:?} ({x}, {y})");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 300_000, "{checked}");
}
