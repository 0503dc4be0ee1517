//! Watertightness: rays aimed exactly at the shared edges and vertices of closed meshes must not
//! slip through between the triangles that share them, for every conservative mode and kernel.
//!
//! Meshes: a subdivided cube, a UV sphere and the dolphin stand-in (closed: each of its 2,538
//! edges is shared by exactly two triangles). Rays start on a sphere around the mesh and aim at
//! an edge point `a + s (b - a)` (s uniform in [0.01, 0.99]) or a vertex; a quarter of the edge rays run along a
//! coordinate axis, so that direction components are exactly zero. Only rays that cross the
//! surface there are kept: every triangle sharing the point faces the ray the same way (a ray that
//! grazes a silhouette edge may rightly touch nothing). A ray slips through when its closest hit
//! is farther than the aimed point (or there is none), or when the any-hit query up to just past
//! the point finds nothing. 3 x 340,000 = 1,020,000 rays per mode.
//!
//! With the watertight test (Woop, Benthin and Wald 2013) no ray may slip through, for any
//! conservative mode and kernel. Möller–Trumbore, the paper's test and our default, does leak on
//! these rays: 1.2 %, 4.0 % and 3.9 % of them on the cube, the sphere and the dolphin (4,774,
//! 15,810 and 15,497 of 400,000 when measured; the same rays for every mode and kernel). The
//! ignored test `moller_trumbore_leak_counts` prints them; nothing asserts them.
//!
//! Embree (with `--features embree`) is reported, not asserted: it has its own triangle test. As
//! Debian builds it, 5.0, 4.9 and 5.2 % of these rays slip through by default; with the watertight
//! choice, which sets its `RTC_SCENE_FLAG_ROBUST`, 3, 491 and 625 of 340,000 (measured
//! 2026-12-15).

mod common;

use common::{centre_and_size, random_triangle};
use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;
use tracer::brute::MeshAccel;
use tracer::counters::NoStats;
use tracer::procedural::uv_sphere;
use tracer::rng::SplitMix64;
use tracer::{AccelVisitor, CullMode, Kernel, Mesh, PreparedMesh, Ray, TriangleTest};

const RAYS_PER_MESH: usize = 340_000;

/// A cube of side 2 with each face an n x n grid of quads (two triangles each), vertices shared.
fn cube(n: u32) -> Mesh {
    let mut positions = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut indices = Vec::new();
    let mut vid = |p: Vec3, positions: &mut Vec<Vec3>| -> u32 {
        *index.entry(p.to_array().map(f32::to_bits)).or_insert_with(|| {
            positions.push(p);
            positions.len() as u32 - 1
        })
    };
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let point = |i: u32, j: u32| {
                let mut p = [0.0f32; 3];
                p[axis] = side;
                p[u] = -1.0 + 2.0 * i as f32 / n as f32;
                p[v] = -1.0 + 2.0 * j as f32 / n as f32;
                Vec3::from_array(p)
            };
            for i in 0..n {
                for j in 0..n {
                    let a = vid(point(i, j), &mut positions);
                    let b = vid(point(i + 1, j), &mut positions);
                    let c = vid(point(i + 1, j + 1), &mut positions);
                    let d = vid(point(i, j + 1), &mut positions);
                    // Counter-clockwise seen from outside (u x v points along +axis).
                    if side > 0.0 {
                        indices.push([a, b, c]);
                        indices.push([a, c, d]);
                    } else {
                        indices.push([a, c, b]);
                        indices.push([a, d, c]);
                    }
                }
            }
        }
    }
    Mesh::from_parts("cube", positions, None, indices).unwrap()
}

fn dolphin() -> Mesh {
    Mesh::load_obj(concat!(env!("CARGO_MANIFEST_DIR"), "/../../meshes/dolphin.obj")).unwrap()
}

/// A closed, consistently oriented mesh with what aiming needs: for each directed edge (by vertex
/// positions) the triangle that has it, and for each vertex position the triangles around it.
struct Target<'a> {
    mesh: &'a Mesh,
    normals: Vec<Vec3>,
    edges: HashMap<([u32; 3], [u32; 3]), usize>,
    fans: HashMap<[u32; 3], Vec<usize>>,
}

fn key(p: Vec3) -> [u32; 3] {
    p.to_array().map(f32::to_bits)
}

impl<'a> Target<'a> {
    fn new(mesh: &'a Mesh) -> Self {
        let mut edges = HashMap::new();
        let mut fans: HashMap<[u32; 3], Vec<usize>> = HashMap::new();
        for i in 0..mesh.triangle_count() {
            let t = mesh.triangle(i);
            for e in 0..3 {
                let prev = edges.insert((key(t[e]), key(t[(e + 1) % 3])), i);
                assert!(prev.is_none(), "{}: edge used twice in one direction (not oriented)", mesh.name);
                fans.entry(key(t[e])).or_default().push(i);
            }
        }
        for &(a, b) in edges.keys() {
            assert!(edges.contains_key(&(b, a)), "{}: an edge with one triangle (not closed)", mesh.name);
        }
        let normals = (0..mesh.triangle_count()).map(|i| mesh.geometric_normal(i)).collect();
        Target { mesh, normals, edges, fans }
    }

    /// Whether a ray along `dir` crosses the surface at a point shared by `tris` (rather than
    /// grazing a silhouette edge or vertex, where touching without a hit is correct): every one
    /// of them faces the ray the same way, not nearly edge-on.
    fn crosses(&self, dir: Vec3, tris: &[usize]) -> bool {
        let c: Vec<f32> = tris.iter().map(|&i| self.normals[i].dot(dir)).collect();
        c.iter().all(|&x| x < -0.05) || c.iter().all(|&x| x > 0.05)
    }

    /// Ray `k` of this mesh's set and the distance to the point it aims at.
    fn ray(&self, k: usize, seed: u64) -> (Ray, f32) {
        let mesh = self.mesh;
        let mut rng = SplitMix64::new(seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let (centre, size) = centre_and_size(mesh);
        loop {
            let i = random_triangle(&mut rng, mesh);
            let tri = mesh.triangle(i);
            let e = (rng.next_u64() % 3) as usize;
            let (a, b) = (tri[e], tri[(e + 1) % 3]);
            let (target, around) = match k % 4 {
                0 => (a, self.fans[&key(a)].clone()),
                // Not within 1 % of an end: the ray passes the aimed point at a rounding distance
                // (normalising its direction), which near a vertex can fall in a third triangle
                // of the vertex's fan; vertices get rays of their own, checked against the fan.
                _ => (a + (0.01 + 0.98 * rng.next_f32()) * (b - a), vec![i, self.edges[&(key(b), key(a))]]),
            };
            let origin = if k % 4 == 3 {
                // Along an axis: the two other direction components are exactly zero.
                let axis = [Vec3::X, Vec3::Y, Vec3::Z][(rng.next_u64() % 3) as usize];
                let sign = if rng.next_u64() & 1 == 0 { 1.0 } else { -1.0 };
                target - sign * 2.0 * size * axis
            } else {
                centre + 2.0 * size * rng.unit_vec3()
            };
            let to = target - origin;
            let dist = to.length();
            let dir = to / dist;
            if self.crosses(dir, &around) {
                return (Ray::new(origin, dir), dist);
            }
        }
    }
}

/// Counts the rays that slip through: (closest-hit misses, any-hit misses).
struct Leaks<'a> {
    target: &'a Target<'a>,
    seed: u64,
}

impl AccelVisitor for Leaks<'_> {
    type Output = (usize, usize);
    fn visit<A: MeshAccel>(self, accel: &A) -> (usize, usize) {
        (0..RAYS_PER_MESH)
            .into_par_iter()
            .map(|k| {
                let (ray, dist) = self.target.ray(k, self.seed);
                // The aimed point is on the surface; allow for rounding in where the ray meets it.
                let slack = 1e-4 * dist;
                let closest = match accel.intersect(&ray, 0.0, f32::INFINITY, &mut NoStats) {
                    Some((t, ..)) => t > dist + slack,
                    None => true,
                };
                let any = !accel.occluded(&ray, 0.0, dist + slack, &mut NoStats);
                (closest as usize, any as usize)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
    }
}

fn conservative_cells() -> Vec<(CullMode, Kernel)> {
    let mut cells = vec![
        (CullMode::None, Kernel::Scalar),
        (CullMode::Distance, Kernel::Scalar),
        (CullMode::Sphere, Kernel::Scalar),
        (CullMode::Bvh, Kernel::Scalar),
    ];
    if tracer::simd::simd_available() {
        for m in [CullMode::None, CullMode::Distance, CullMode::Sphere] {
            cells.push((m, Kernel::Simd));
        }
    }
    if cfg!(feature = "embree") {
        cells.push((CullMode::Embree, Kernel::Scalar));
    }
    cells
}

fn leaks(test: TriangleTest) -> (String, usize) {
    let meshes = [cube(8), uv_sphere(Vec3::new(0.3, -0.2, 0.1), 1.7, 40, 20), dolphin()];
    let targets: Vec<Target> = meshes.iter().map(Target::new).collect();
    let mut report = Vec::new();
    let mut total = 0;
    for (mode, kernel) in conservative_cells() {
        for (i, (mesh, target)) in meshes.iter().zip(&targets).enumerate() {
            let prep = PreparedMesh::with_options(mesh, mode, kernel, test).unwrap();
            let (closest, any) = prep.with_accel(mesh, Leaks { target, seed: 0xED6E + i as u64 });
            report.push(format!(
                "{:>10} {:>8} {:>6} {:>15}: {closest} closest-hit and {any} any-hit leaks in {RAYS_PER_MESH} rays",
                test.name(),
                format!("{mode:?}").split(' ').next().unwrap(),
                kernel.name(),
                mesh.name.rsplit('/').next().unwrap()
            ));
            // Embree is not ours: its own triangle test, whatever `test` says.
            if mode != CullMode::Embree {
                total += closest + any;
            }
        }
    }
    (report.join("\n"), total)
}

#[test]
fn no_ray_slips_through_shared_edges_and_vertices() {
    let (report, total) = leaks(TriangleTest::Watertight);
    eprintln!("{report}");
    assert_eq!(total, 0, "rays slipped through:\n{report}");
}

/// Not an assertion about Möller–Trumbore (its leaks are a fact of its arithmetic, not our
/// behaviour); run with `--ignored --nocapture` to see them.
#[test]
#[ignore]
fn moller_trumbore_leak_counts() {
    eprintln!("{}", leaks(TriangleTest::MollerTrumbore).0);
    eprintln!("{}", leaks(TriangleTest::Geometric).0);
}
