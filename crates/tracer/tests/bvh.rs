//! The BVH against brute force on seeded rays: the same closest hit (t, barycentrics, triangle)
//! bit for bit, and the same any-hit answer, for rays from outside, from the surface (as secondary
//! rays start) and aimed exactly at vertices and edges.

mod common;

use common::{centre_and_size, hit_bits, random_triangle, ray_from_outside};
use glam::Vec3;
use tracer::brute::{BruteForce, MeshAccel};
use tracer::bvh::Bvh;
use tracer::bvh::traverse::BvhWith;
use tracer::bvh::wide::{WIDTH, WideNode};
use tracer::bvh::wide_traverse::{Avx2x8, Scalar8, WideBvhWith, WideIsa};
use tracer::counters::{Counters, NoStats};
use tracer::cull::NoCull;
use tracer::procedural::{torus, uv_sphere};
use tracer::rng::SplitMix64;
use tracer::triangle::BLOCK;
use tracer::triangle::{Geometric, MollerTrumbore, TriTest, TriangleSoA, Watertight};
use tracer::{Mesh, Ray};

fn soup(n: usize, seed: u64) -> Mesh {
    let mut rng = SplitMix64::new(seed);
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for i in 0..n {
        let c = Vec3::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
        let s = rng.range(0.05, 1.5);
        for _ in 0..3 {
            positions.push(c + s * rng.unit_vec3());
        }
        let b = 3 * i as u32;
        indices.push([b, b + 1, b + 2]);
    }
    Mesh::from_parts("soup", positions, None, indices).unwrap()
}

/// The wide traversal must give the binary traversal's answers bit for bit (both visit every
/// triangle that can win; the tie rule makes the order irrelevant), on each instruction set.
fn check_wide(bvh: &Bvh, ray: &Ray, t_max: f32, hit: Option<(f32, f32, f32, u32)>, occ: bool, k: usize) {
    let scalar = WideBvhWith::new(bvh, MollerTrumbore, Scalar8).unwrap();
    let (mut cs, mut ca) = (Counters::default(), Counters::default());
    assert_eq!(hit_bits(hit), hit_bits(scalar.intersect(ray, 0.0, t_max, &mut cs)), "wide scalar, ray {k}");
    assert_eq!(occ, scalar.occluded(ray, 0.0, t_max, &mut cs), "wide scalar occluded, ray {k}");
    if Avx2x8::available() {
        let avx = WideBvhWith::new(bvh, MollerTrumbore, Avx2x8).unwrap();
        assert_eq!(hit_bits(hit), hit_bits(avx.intersect(ray, 0.0, t_max, &mut ca)), "wide avx2, ray {k}");
        assert_eq!(occ, avx.occluded(ray, 0.0, t_max, &mut ca), "wide avx2 occluded, ray {k}");
        // The leaf blocks' AVX2 lanes decide as the scalar lanes do, triangle for triangle.
        assert_eq!(cs, ca, "wide scalar and avx2 counters, ray {k}");
    }
    // The other full tests read the leaf-order records (through `block_first`), not the blocks:
    // the wide traversal gives the binary one's answer with them too.
    fn other<T: TriTest + Copy>(bvh: &Bvh, test: T, ray: &Ray, t_max: f32, k: usize) {
        let binary = BvhWith { bvh, test };
        let (h, o) = (binary.intersect(ray, 0.0, t_max, &mut NoStats), binary.occluded(ray, 0.0, t_max, &mut NoStats));
        let scalar = WideBvhWith::new(bvh, test, Scalar8).unwrap();
        assert_eq!(hit_bits(h), hit_bits(scalar.intersect(ray, 0.0, t_max, &mut NoStats)), "{} wide, ray {k}", T::NAME);
        assert_eq!(o, scalar.occluded(ray, 0.0, t_max, &mut NoStats), "{} wide occluded, ray {k}", T::NAME);
        if let Some(avx) = WideBvhWith::new(bvh, test, Avx2x8) {
            assert_eq!(
                hit_bits(h),
                hit_bits(avx.intersect(ray, 0.0, t_max, &mut NoStats)),
                "{} avx2, ray {k}",
                T::NAME
            );
            assert_eq!(o, avx.occluded(ray, 0.0, t_max, &mut NoStats), "{} avx2 occluded, ray {k}", T::NAME);
        }
    }
    if k.is_multiple_of(4) {
        other(bvh, Watertight, ray, t_max, k);
        other(bvh, Geometric, ray, t_max, k);
    }
}

/// The blocked queries of the wide traversal (one entry point per block, as timed renders call
/// them) must give each ray's one-ray answer, on each instruction set.
fn check_wide_many(bvh: &Bvh, rays: &[Ray], t_max: &[f32], hits: &[Option<(f32, f32, f32, u32)>], occ: &[bool]) {
    fn blocked<A: MeshAccel>(
        a: &A,
        rays: &[Ray],
        t_max: &[f32],
        hits: &[Option<(f32, f32, f32, u32)>],
        occ: &[bool],
        isa: &str,
    ) {
        let (mut h, mut o) = (vec![None; rays.len()], vec![false; rays.len()]);
        a.intersect_many(rays, 0.0, t_max, &mut h);
        a.occluded_many(rays, 0.0, t_max, &mut o);
        for k in 0..rays.len() {
            assert_eq!(hit_bits(hits[k]), hit_bits(h[k]), "wide {isa} intersect_many, ray {k}");
            assert_eq!(occ[k], o[k], "wide {isa} occluded_many, ray {k}");
        }
    }
    blocked(&WideBvhWith::new(bvh, MollerTrumbore, Scalar8).unwrap(), rays, t_max, hits, occ, "scalar");
    if Avx2x8::available() {
        blocked(&WideBvhWith::new(bvh, MollerTrumbore, Avx2x8).unwrap(), rays, t_max, hits, occ, "avx2");
    }
}

/// Compares every ray; returns (hits, occluded). Exact agreement is required except on grazing
/// rays (see src/bvh/traverse.rs), where a different triangle at nearly the same distance may win;
/// those are counted and must stay rare.
fn check(mesh: &Mesh, rays: usize, seed: u64) -> (usize, usize) {
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let brute = BruteForce::new(&tris, NoCull);
    let bvh = Bvh::build(&mesh.positions, &mesh.indices);
    assert!(bvh.depth() <= tracer::bvh::MAX_DEPTH);
    let (centre, size) = centre_and_size(mesh);
    let mut rng = SplitMix64::new(seed);
    let (mut hits, mut occluded, mut grazing_mismatches) = (0, 0, 0);
    let (mut all_rays, mut all_t_max, mut all_hits, mut all_occ) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in 0..rays {
        let tri = mesh.triangle(random_triangle(&mut rng, mesh));
        let ray = match k % 4 {
            // From outside towards the mesh.
            0 => ray_from_outside(&mut rng, centre, size, 0.5),
            // From a point on a triangle, in a random direction.
            1 => {
                let (a, b) = (rng.next_f32() * 0.5, rng.next_f32() * 0.5);
                let p = tri[0] + a * (tri[1] - tri[0]) + b * (tri[2] - tri[0]);
                Ray::new(p, rng.unit_vec3())
            }
            // Exactly at a vertex.
            2 => {
                let o = centre + size * rng.unit_vec3();
                Ray::new(o, (tri[(k / 4) % 3] - o).normalize())
            }
            // Exactly at an edge midpoint, along an axis (zero direction components).
            _ => {
                let m = 0.5 * (tri[0] + tri[1]);
                let axis = [Vec3::X, Vec3::Y, Vec3::Z][(k / 4) % 3];
                Ray::new(m - size * axis, axis)
            }
        };
        let t_max = if k % 3 == 0 { size * rng.range(0.1, 2.0) } else { f32::INFINITY };
        let a = brute.intersect(&ray, 0.0, t_max, &mut NoStats);
        let b = bvh.intersect(&ray, 0.0, t_max, &mut NoStats);
        if hit_bits(a) != hit_bits(b) {
            let (ha, hb) = (a.expect("brute hit"), b.expect("bvh hit"));
            let n = mesh.geometric_normal(ha.3 as usize);
            let grazing = n.dot(ray.dir).abs() < 0.05;
            assert!(grazing, "ray {k} is not grazing but BVH {hb:?} != brute {ha:?}: {ray:?}");
            assert!((ha.0 - hb.0).abs() <= 1e-4 * ha.0, "ray {k}: {ha:?} vs {hb:?}");
            grazing_mismatches += 1;
        }
        let oa = brute.occluded(&ray, 0.0, t_max, &mut NoStats);
        assert_eq!(oa, bvh.occluded(&ray, 0.0, t_max, &mut NoStats), "occluded, ray {k}");
        check_wide(&bvh, &ray, t_max, b, oa, k);
        all_rays.push(ray);
        all_t_max.push(t_max);
        all_hits.push(b);
        all_occ.push(oa);
        hits += a.is_some() as usize;
        occluded += oa as usize;
    }
    check_wide_many(&bvh, &all_rays, &all_t_max, &all_hits, &all_occ);
    eprintln!("{}: {grazing_mismatches} grazing mismatches in {rays} rays", mesh.name);
    assert!(grazing_mismatches * 10_000 <= rays, "{grazing_mismatches} grazing mismatches in {rays} rays");
    (hits, occluded)
}

#[test]
fn bvh_matches_brute_force_on_a_torus() {
    let (hits, occ) = check(&torus(Vec3::ZERO, 1.0, 0.35, 48, 24), 40_000, 1);
    assert!(hits > 10_000 && occ > 10_000, "{hits} {occ}");
}

#[test]
fn bvh_matches_brute_force_on_a_sphere() {
    let (hits, _) = check(&uv_sphere(Vec3::new(3.0, -1.0, 2.0), 2.0, 40, 20), 40_000, 2);
    assert!(hits > 10_000);
}

#[test]
fn bvh_matches_brute_force_on_overlapping_triangles() {
    let (hits, _) = check(&soup(3000, 3), 40_000, 3);
    assert!(hits > 5_000);
}

#[test]
fn bvh_of_one_triangle_and_of_coincident_triangles() {
    let one = Mesh::from_parts("one", vec![Vec3::ZERO, Vec3::X, Vec3::Y], None, vec![[0, 1, 2]]).unwrap();
    check(&one, 2000, 4);
    // Many copies of the same triangle: the lowest index must win every tie.
    let same = Mesh::from_parts("same", vec![Vec3::ZERO, Vec3::X, Vec3::Y], None, vec![[0, 1, 2]; 50]).unwrap();
    let tris = TriangleSoA::new(&same.positions, &same.indices);
    let bvh = Bvh::build(&same.positions, &same.indices);
    let r = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
    assert_eq!(bvh.intersect(&r, 0.0, f32::INFINITY, &mut NoStats).unwrap().3, 0);
    assert_eq!(BruteForce::new(&tris, NoCull).intersect(&r, 0.0, f32::INFINITY, &mut NoStats).unwrap().3, 0);
}

/// Large meshes build their top levels in parallel (`PAR_MIN` triangles and up): the tree must be
/// the same on any thread count, hold every triangle once, and nest its boxes.
#[test]
fn parallel_build_is_deterministic_and_well_formed() {
    let mesh = soup(40_000, 5);
    let build = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| Bvh::build(&mesh.positions, &mesh.indices))
    };
    let (a, b, c) = (build(1), build(2), build(4));
    assert_eq!(a.nodes, b.nodes);
    assert_eq!(a.nodes, c.nodes);
    assert_eq!(a.tri_ids, b.tri_ids);
    assert_eq!(a.tri_ids, c.tri_ids);
    let mut seen = vec![0u32; mesh.triangle_count()];
    let mut stack = vec![(0usize, 0usize)];
    let mut leaves = 0;
    while let Some((i, depth)) = stack.pop() {
        let n = a.nodes[i];
        assert!(depth < tracer::bvh::MAX_DEPTH);
        if n.count > 0 {
            leaves += 1;
            for k in n.first..n.first + n.count {
                seen[a.tri_ids[k as usize] as usize] += 1;
                let t = mesh.triangle(a.tri_ids[k as usize] as usize);
                for p in t {
                    for ax in 0..3 {
                        assert!(n.bmin[ax] <= p[ax] && p[ax] <= n.bmax[ax], "leaf {i} does not hold its triangle");
                    }
                }
            }
        } else {
            for child in [n.first as usize, n.first as usize + 1] {
                let cn = a.nodes[child];
                for ax in 0..3 {
                    assert!(n.bmin[ax] <= cn.bmin[ax] && cn.bmax[ax] <= n.bmax[ax], "node {child} outside its parent");
                }
                stack.push((child, depth + 1));
            }
        }
    }
    assert!(seen.iter().all(|&s| s == 1), "every triangle in exactly one leaf");
    assert!(leaves > 1000);
    check(&mesh, 4_000, 6);
}

/// The collapse keeps every triangle in exactly one wide leaf, every used slot's box inside the
/// binary root's, each wide node and each leaf block reached once, and every block lane equal to
/// its leaf-order record.
#[test]
fn wide_collapse_keeps_every_triangle_once() {
    for mesh in [soup(40_000, 7), soup(3000, 8), torus(Vec3::ZERO, 1.0, 0.35, 48, 24)] {
        let bvh = Bvh::build(&mesh.positions, &mesh.indices);
        let mut seen = vec![0u32; mesh.triangle_count()];
        let mut reached = vec![0u32; bvh.wide.len()];
        let mut blocks_reached = vec![0u32; bvh.blocks.len()];
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            reached[i] += 1;
            let n: &WideNode = &bvh.wide[i];
            for k in 0..WIDTH {
                if !n.used(k) {
                    assert_eq!(n.count[k], 0);
                    continue;
                }
                if n.count[k] == 0 {
                    stack.push(n.child[k] as usize);
                } else {
                    // A leaf: `child` is its first block, whose first triangle is `block_first`.
                    let (b0, first) = (n.child[k] as usize, bvh.block_first[n.child[k] as usize]);
                    for t in first..first + n.count[k] {
                        let j = (t - first) as usize;
                        let (b, l) = (b0 + j / BLOCK, j % BLOCK);
                        let (blk, m) = (&bvh.blocks[b], &bvh.recs.mt[t as usize]);
                        if l == 0 {
                            blocks_reached[b] += 1;
                            assert_eq!(bvh.block_first[b], t, "a block's first triangle");
                        }
                        assert_eq!(blk.id[l], bvh.tri_ids[t as usize], "a block lane's file index");
                        for ax in 0..3 {
                            let lane = [blk.v0[ax][l], blk.e1[ax][l], blk.e2[ax][l]];
                            assert_eq!(lane, [m.v0[ax], m.e1[ax], m.e2[ax]], "a block lane's record");
                        }
                        seen[bvh.tri_ids[t as usize] as usize] += 1;
                        let tri = mesh.triangle(bvh.tri_ids[t as usize] as usize);
                        for p in tri {
                            for ax in 0..3 {
                                assert!(n.b[ax][k] <= p[ax] && p[ax] <= n.b[3 + ax][k], "leaf box misses a vertex");
                            }
                        }
                    }
                }
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "every triangle in exactly one wide leaf");
        assert!(reached.iter().all(|&r| r == 1), "every wide node reached once");
        assert!(blocks_reached.iter().all(|&r| r == 1), "every leaf block reached once");
        assert_eq!(bvh.block_first.len(), bvh.blocks.len());
        assert!(bvh.wide.len() * 4 < bvh.nodes.len(), "{} wide nodes for {} binary", bvh.wide.len(), bvh.nodes.len());
    }
}

/// The leaves' record layout gives each full test's answer on the structure-of-arrays layout bit
/// for bit (`TriTest::test_at` against `TriTest::test`), on random triangles and rays, from
/// outside and from the surface, aimed at vertices and edges.
#[test]
fn record_layout_gives_the_soa_answers_for_every_full_test() {
    use tracer::triangle::TriangleAoS;
    fn all<T: TriTest>(soa: &TriangleSoA, aos: &TriangleAoS, rays: &[Ray]) -> usize {
        let mut hits = 0;
        for ray in rays {
            let r = T::prepare(ray.origin, ray.dir);
            for i in 0..soa.len() {
                let a = T::test(&r, ray.origin, ray.dir, soa, i, soa.v0(i), 0.0, f32::INFINITY);
                let b = T::test_at(&r, ray.origin, ray.dir, aos, i, 0.0, f32::INFINITY);
                let bits = |h: Option<(f32, f32, f32)>| h.map(|(t, u, v)| (t.to_bits(), u.to_bits(), v.to_bits()));
                assert_eq!(bits(a), bits(b), "{} triangle {i} ray {ray:?}", T::NAME);
                hits += a.is_some() as usize;
            }
        }
        hits
    }
    let mesh = soup(300, 91);
    let soa = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let aos = TriangleAoS::new(&mesh.positions, &mesh.indices);
    assert_eq!(aos.len(), soa.len());
    let (c, size) = centre_and_size(&mesh);
    let mut rng = SplitMix64::new(5);
    let mut rays: Vec<Ray> = (0..200).map(|_| ray_from_outside(&mut rng, c, size, 0.5)).collect();
    for _ in 0..100 {
        let i = random_triangle(&mut rng, &mesh);
        let [a, b, _] = mesh.triangle(i);
        let o = c + 3.0 * size * rng.unit_vec3();
        rays.push(Ray::new(o, (a - o).normalize()));
        rays.push(Ray::new(o, (0.5 * (a + b) - o).normalize()));
    }
    for name in ["mt", "watertight", "geometric"] {
        let hits = match name {
            "mt" => all::<MollerTrumbore>(&soa, &aos, &rays),
            "watertight" => all::<Watertight>(&soa, &aos, &rays),
            _ => all::<Geometric>(&soa, &aos, &rays),
        };
        // The rays were aimed at the soup: the comparison covered hits, not only misses.
        assert!(hits > 200, "{name}: {hits} hits");
    }
}

/// A ray of NaNs or infinities (a refraction by an absurd index, an overflowed offset) hits
/// nothing in any traversal, as brute force says of it; it overflowed the wide traversal's
/// fixed stack.
#[test]
fn non_finite_rays_hit_nothing_in_every_traversal() {
    let mesh = soup(2000, 7);
    let tris = TriangleSoA::new(&mesh.positions, &mesh.indices);
    let brute = BruteForce::new(&tris, NoCull);
    let bvh = Bvh::build(&mesh.positions, &mesh.indices);
    let (n, i) = (f32::NAN, f32::INFINITY);
    let rays = [
        Ray { origin: Vec3::new(n, n, n), dir: Vec3::new(n, n, n) },
        Ray { origin: Vec3::ZERO, dir: Vec3::new(n, 0.0, 1.0) },
        Ray { origin: Vec3::new(i, 0.0, 0.0), dir: Vec3::Z },
    ];
    for (k, ray) in rays.iter().enumerate() {
        for t_max in [f32::INFINITY, f32::NAN, 10.0] {
            assert!(brute.intersect(ray, 0.0, t_max, &mut NoStats).is_none(), "brute force, ray {k}");
            let binary = BvhWith { bvh: &bvh, test: MollerTrumbore };
            assert!(binary.intersect(ray, 0.0, t_max, &mut NoStats).is_none(), "binary, ray {k}");
            assert!(!binary.occluded(ray, 0.0, t_max, &mut NoStats), "binary occluded, ray {k}");
            let scalar = WideBvhWith::new(&bvh, MollerTrumbore, Scalar8).unwrap();
            assert!(scalar.intersect(ray, 0.0, t_max, &mut NoStats).is_none(), "wide, ray {k}");
            assert!(!scalar.occluded(ray, 0.0, t_max, &mut NoStats), "wide occluded, ray {k}");
            if let Some(avx) = WideBvhWith::new(&bvh, MollerTrumbore, Avx2x8) {
                assert!(avx.intersect(ray, 0.0, t_max, &mut NoStats).is_none(), "wide avx2, ray {k}");
                assert!(!avx.occluded(ray, 0.0, t_max, &mut NoStats), "wide avx2 occluded, ray {k}");
            }
        }
    }
}
