//! Micro-benchmarks of the hot kernels: ns per test for each culling predicate and for the full
//! Möller–Trumbore test, brute-force closest hit per mode, and BVH build and traversal. These are
//! the per-test costs behind the runner's ratios (see README, "Where the time goes").
//!
//! `cargo bench -p tracer` (criterion; HTML in target/criterion/).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use std::hint::black_box;
use tracer::brute::{BruteForce, MeshAccel};
use tracer::bvh::Bvh;
use tracer::counters::NoStats;
use tracer::cull::{
    AngleAcos, AngleCosine, DistanceCull, NoCull, Predicate, SphereCull, angle_acos_pass, angle_cos_pass,
    bounding_spheres, bounding_spheres_soa, distance_pass, reach_sq, sphere_pass,
};
use tracer::procedural::uv_sphere;
use tracer::rng::SplitMix64;
use tracer::simd::{Avx2, Avx512, Isa, SimdBrute, SimdPredicate};
use tracer::triangle::{
    MollerTrumbore, TriangleSoA, WatertightRay, intersect_geometric, intersect_triangle, intersect_watertight,
};
use tracer::{Mesh, Ray};

/// A 3,966-triangle sphere (the SunFlower's count) and rays from a camera-like origin at it.
fn workload() -> (Mesh, Vec<Ray>) {
    let mesh = uv_sphere(Vec3::ZERO, 1.0, 61, 33); // 2 * 61 * 32 = 3904 triangles
    let mut rng = SplitMix64::new(7);
    let rays = (0..256)
        .map(|_| {
            let o = Vec3::new(0.3, 0.5, 3.0);
            let target = 0.9 * Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            Ray::new(o, (target - o).normalize())
        })
        .collect();
    (mesh, rays)
}

fn per_test(c: &mut Criterion) {
    let (mesh, rays) = workload();
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let reach = reach_sq(&mesh.positions, &mesh.indices);
    let (centres, radii) = bounding_spheres(&mesh.positions, &mesh.indices);
    let n = tris.len();
    let mut g = c.benchmark_group("per_test");
    g.throughput(Throughput::Elements((n * rays.len()) as u64));
    g.bench_function("moller_trumbore", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for r in &rays {
                for i in 0..n {
                    hits += intersect_triangle(r.origin, r.dir, tris.v0(i), tris.e1(i), tris.e2(i), 0.0, f32::INFINITY)
                        .is_some() as u32;
                }
            }
            black_box(hits)
        })
    });
    g.bench_function("watertight", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for r in &rays {
                let wr = WatertightRay::new(r.origin, r.dir);
                for i in 0..n {
                    hits += intersect_watertight(&wr, tris.v0(i), tris.v1(i), tris.v2(i), 0.0, f32::INFINITY).is_some()
                        as u32;
                }
            }
            black_box(hits)
        })
    });
    g.bench_function("geometric", |b| {
        b.iter(|| {
            let mut hits = 0u32;
            for r in &rays {
                for i in 0..n {
                    let (v0, v1, v2, e1, nrm) = (tris.v0(i), tris.v1(i), tris.v2(i), tris.e1(i), tris.nrm(i));
                    hits +=
                        intersect_geometric(r.origin, r.dir, v0, v1, v2, e1, nrm, 0.0, f32::INFINITY).is_some() as u32;
                }
            }
            black_box(hits)
        })
    });
    let k30 = 30f32.to_radians().cos();
    g.bench_function("angle_acos_30", |b| {
        b.iter(|| {
            let mut pass = 0u32;
            for r in &rays {
                for i in 0..n {
                    pass += angle_acos_pass(r.origin, r.dir, tris.v0(i), black_box(30.0)) as u32;
                }
            }
            black_box(pass)
        })
    });
    g.bench_function("angle_cosine_30", |b| {
        b.iter(|| {
            let mut pass = 0u32;
            for r in &rays {
                let k2 = k30 * k30 * r.dir.length_squared();
                for i in 0..n {
                    pass += angle_cos_pass(r.origin, r.dir, tris.v0(i), k30, k2) as u32;
                }
            }
            black_box(pass)
        })
    });
    g.bench_function("distance", |b| {
        b.iter(|| {
            let mut pass = 0u32;
            for r in &rays {
                let dd = r.dir.length_squared();
                for (i, &reach) in reach.iter().enumerate().take(n) {
                    pass += distance_pass(r.origin, r.dir, dd, tris.v0(i), reach) as u32;
                }
            }
            black_box(pass)
        })
    });
    g.bench_function("sphere", |b| {
        b.iter(|| {
            let mut pass = 0u32;
            for r in &rays {
                let dd = r.dir.length_squared();
                let len = dd.sqrt();
                for i in 0..n {
                    pass += sphere_pass(r.origin, r.dir, dd, len, centres[i], radii[i]) as u32;
                }
            }
            black_box(pass)
        })
    });
    g.finish();
}

fn brute_closest_hit(c: &mut Criterion) {
    let (mesh, rays) = workload();
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let reach = reach_sq(&mesh.positions, &mesh.indices);
    let ([cx, cy, cz], radii) = bounding_spheres_soa(&mesh.positions, &mesh.indices);
    let mut g = c.benchmark_group("brute_closest_hit");
    g.throughput(Throughput::Elements((tris.len() * rays.len()) as u64));
    fn run<P: Predicate>(b: &mut criterion::Bencher, tris: &TriangleSoA, pred: P, rays: &[Ray]) {
        let k = BruteForce::new(tris, pred);
        b.iter(|| {
            let mut hits = 0u32;
            for r in rays {
                hits += k.intersect(r, 0.0, f32::INFINITY, &mut NoStats).is_some() as u32;
            }
            black_box(hits)
        })
    }
    g.bench_function("none", |b| run(b, &tris, NoCull, &rays));
    g.bench_function("angle_acos_30", |b| run(b, &tris, AngleAcos { angle_deg: 30.0 }, &rays));
    g.bench_function("angle_cosine_30", |b| run(b, &tris, AngleCosine::new(30.0), &rays));
    g.bench_function("distance", |b| run(b, &tris, DistanceCull { reach_sq: &reach }, &rays));
    g.bench_function("sphere", |b| run(b, &tris, SphereCull { cx: &cx, cy: &cy, cz: &cz, r: &radii }, &rays));
    // The SIMD kernel on each instruction set this CPU has: one ray at a time (`intersect`, as
    // secondary rays run) and the blocked kernel (`intersect_many`, as timed renders run the
    // primary rays).
    fn simd<P: SimdPredicate + Copy, I: Isa>(
        g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
        name: &str,
        tris: &TriangleSoA,
        pred: P,
        isa: I,
        rays: &[Ray],
    ) {
        let Some(k) = SimdBrute::new(tris, pred, MollerTrumbore, isa) else { return };
        let isa = I::ISA.name();
        g.bench_function(format!("{isa}_{name}"), |b| {
            b.iter(|| {
                let mut hits = 0u32;
                for r in rays {
                    hits += k.intersect(r, 0.0, f32::INFINITY, &mut NoStats).is_some() as u32;
                }
                black_box(hits)
            })
        });
        let t_max = vec![f32::INFINITY; rays.len()];
        let mut out = vec![None; rays.len()];
        g.bench_function(format!("{isa}_{name}_blocked"), |b| {
            b.iter(|| {
                k.intersect_many(rays, 0.0, &t_max, &mut out);
                black_box(out.iter().filter(|h| h.is_some()).count())
            })
        });
    }
    let (dist, sph) = (DistanceCull { reach_sq: &reach }, SphereCull { cx: &cx, cy: &cy, cz: &cz, r: &radii });
    simd(&mut g, "none", &tris, NoCull, Avx2, &rays);
    simd(&mut g, "angle_cosine_30", &tris, AngleCosine::new(30.0), Avx2, &rays);
    simd(&mut g, "distance", &tris, dist, Avx2, &rays);
    simd(&mut g, "sphere", &tris, sph, Avx2, &rays);
    simd(&mut g, "none", &tris, NoCull, Avx512, &rays);
    simd(&mut g, "angle_cosine_30", &tris, AngleCosine::new(30.0), Avx512, &rays);
    simd(&mut g, "distance", &tris, dist, Avx512, &rays);
    simd(&mut g, "sphere", &tris, sph, Avx512, &rays);
    g.finish();
}

fn bvh(c: &mut Criterion) {
    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    for (slices, stacks) in [(61u32, 33u32), (500, 251)] {
        let mesh = uv_sphere(Vec3::ZERO, 1.0, slices, stacks);
        let n = mesh.triangle_count();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("build", n), &mesh, |b, m| {
            b.iter(|| black_box(Bvh::build(&m.positions, &m.indices)))
        });
        let tree = Bvh::build(&mesh.positions, &mesh.indices);
        let mut rng = SplitMix64::new(9);
        let rays: Vec<Ray> = (0..65_536)
            .map(|_| {
                let o = Vec3::new(0.3, 0.5, 3.0);
                let t = 1.1 * Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.0);
                Ray::new(o, (t - o).normalize())
            })
            .collect();
        g.throughput(Throughput::Elements(rays.len() as u64));
        g.bench_with_input(BenchmarkId::new("closest_hit_rays", n), &rays, |b, rays| {
            b.iter(|| {
                let mut hits = 0u32;
                for r in rays {
                    hits += tree.intersect(r, 0.0, f32::INFINITY, &mut NoStats).is_some() as u32;
                }
                black_box(hits)
            })
        });
    }
    g.finish();
}

/// A 640x480 frame's primary rays: one at a time (`CameraBasis::ray`) against a row 8 at a time
/// (`CameraBasis::row_rays`, bit-identical).
fn camera_rays(c: &mut Criterion) {
    let cam = tracer::Camera {
        look_from: glam::Vec3::new(0.689313, 0.919084, 2.29771),
        look_at: glam::Vec3::ZERO,
        up: glam::Vec3::Y,
        vfov_deg: 45.0,
        width: 640,
        height: 480,
    };
    let basis = cam.basis();
    let mut g = c.benchmark_group("camera_rays");
    g.throughput(Throughput::Elements(640 * 480));
    let mut rays = Vec::with_capacity(640);
    g.bench_function("one_at_a_time", |b| {
        b.iter(|| {
            for y in 0..480 {
                rays.clear();
                rays.extend((0..640).map(|x| basis.ray(x, y)));
                std::hint::black_box(&rays);
            }
        })
    });
    g.bench_function("row_rays", |b| {
        b.iter(|| {
            for y in 0..480 {
                rays.clear();
                basis.row_rays(y, 640, &mut rays);
                std::hint::black_box(&rays);
            }
        })
    });
    g.finish();
}

/// The distance kernel (`fma`, AVX2, blocked by rows as timed renders run it) beside a bare loop
/// that only counts the predicate's passes on the same data (the anchors' dist kernel's form,
/// written here; no full test, no closest hit): the share of the predicate's own rate that the
/// kernel keeps. An 11,024-triangle sphere seen from the anchors' camera, 160x120 primary rays.
#[cfg(target_arch = "x86_64")]
fn distance_bare(c: &mut Criterion) {
    use std::arch::x86_64::*;
    use tracer::simd::Fma;
    use tracer::triangle::MollerTrumbore;
    if !tracer::SimdIsa::Avx2.available() {
        return;
    }
    /// Passes of `|d x (v0 - o)|^2 <= reach^2` (d of unit length) over `i0..i1` (a multiple of 8).
    #[target_feature(enable = "avx2,fma")]
    fn count(t: &TriangleSoA, reach: &[f32], rays: &[Ray], i0: usize, i1: usize) -> u64 {
        let mut total = 0;
        for r in rays {
            let (o, d) = (r.origin, r.dir / r.dir.length());
            let (ox, oy, oz) = (_mm256_set1_ps(o.x), _mm256_set1_ps(o.y), _mm256_set1_ps(o.z));
            let (dx, dy, dz) = (_mm256_set1_ps(d.x), _mm256_set1_ps(d.y), _mm256_set1_ps(d.z));
            let mut n = _mm256_setzero_si256();
            for i in (i0..i1).step_by(8) {
                let load = |a: &[f32]| unsafe { _mm256_loadu_ps(a[i..i + 8].as_ptr()) };
                let (wx, wy, wz) =
                    (_mm256_sub_ps(load(&t.v0x), ox), _mm256_sub_ps(load(&t.v0y), oy), _mm256_sub_ps(load(&t.v0z), oz));
                let cx = _mm256_fmsub_ps(dy, wz, _mm256_mul_ps(dz, wy));
                let cy = _mm256_fmsub_ps(dz, wx, _mm256_mul_ps(dx, wz));
                let cz = _mm256_fmsub_ps(dx, wy, _mm256_mul_ps(dy, wx));
                let c2 = _mm256_fmadd_ps(cx, cx, _mm256_fmadd_ps(cy, cy, _mm256_mul_ps(cz, cz)));
                n = _mm256_sub_epi32(n, _mm256_castps_si256(_mm256_cmp_ps::<_CMP_LE_OQ>(c2, load(reach))));
            }
            let mut lanes = [0i32; 8];
            unsafe { _mm256_storeu_si256(lanes.as_mut_ptr().cast(), n) };
            total += lanes.iter().map(|&x| x as u64).sum::<u64>();
        }
        total
    }
    let mesh = uv_sphere(Vec3::ZERO, 1.0, 106, 53); // 2 * 106 * 52 = 11,024 triangles
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let reach = reach_sq(&mesh.positions, &mesh.indices);
    let cam = tracer::Camera {
        look_from: Vec3::new(0.689313, 0.919084, 2.29771),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        vfov_deg: 45.0,
        width: 160,
        height: 120,
    };
    let basis = cam.basis();
    let rows: Vec<Vec<Ray>> = (0..120).map(|y| (0..160).map(|x| basis.ray(x, y)).collect()).collect();
    let k = SimdBrute::new(&tris, DistanceCull { reach_sq: &reach }, MollerTrumbore, Fma(Avx2)).expect("AVX2");
    let mut g = c.benchmark_group("distance_bare");
    g.sample_size(20);
    g.throughput(Throughput::Elements((tris.len() * 160 * 120) as u64));
    let (t_max, mut out) = (vec![f32::INFINITY; 160], vec![None; 160]);
    g.bench_function("kernel_fma_avx2", |b| {
        b.iter(|| {
            let mut hits = 0;
            for row in &rows {
                k.intersect_many(row, 0.0, &t_max, &mut out);
                hits += out.iter().filter(|h| h.is_some()).count();
            }
            black_box(hits)
        })
    });
    let full = tris.len() / 8 * 8;
    g.bench_function("bare_count_avx2", |b| {
        b.iter(|| {
            let mut passes = 0;
            for row in &rows {
                for c0 in (0..full).step_by(1024) {
                    passes += unsafe { count(&tris, &reach, row, c0, (c0 + 1024).min(full)) };
                }
            }
            black_box(passes)
        })
    });
    g.finish();
}
#[cfg(not(target_arch = "x86_64"))]
fn distance_bare(_: &mut Criterion) {}

criterion_group!(benches, per_test, brute_closest_hit, bvh, camera_rays, distance_bare);
criterion_main!(benches);
