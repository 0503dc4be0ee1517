//! The full ray/triangle test (Möller–Trumbore 1997) and the per-triangle data it reads.
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking in
//! anything called per ray. Per-triangle data is precomputed once per render (`TriangleSoA::new`,
//! cold) in structure-of-arrays layout.
//!
//! Two full tests, chosen once per render through the [`TriTest`] type parameter:
//! - [`MollerTrumbore`] (the default): without back-face culling, the test the paper's brute-force
//!   tracer and the C anchors use. It is not watertight: of rays aimed exactly at shared edges and
//!   vertices of closed meshes, 1.2 to 4 % pass between the triangles (tests/watertight.rs). That is
//!   identical for every culling mode (the pre-tests only decide *whether* this test runs), so it
//!   cannot make two modes' images differ, only let a ray through a closed mesh.
//! - [`Watertight`]: Woop, Benthin and Wald, "Watertight Ray/Triangle Intersection" (JCGT 2013):
//!   the ray is sheared so that it runs along +z and the three edge functions are evaluated on the
//!   triangle's own vertices, so two triangles sharing an edge compute the same edge function with
//!   opposite signs and no ray passes between them; an edge function of exactly 0 is recomputed in
//!   double precision, as in the paper. It reads the vertices themselves (not `v0 + e1`, which
//!   would round differently in each triangle), hence the `v1`/`v2` arrays.
//! - [`Geometric`]: the textbook test of the paper's time (Glassner's *An Introduction to Ray
//!   Tracing*, 1989; Shirley's *Fundamentals of Computer Graphics*): intersect the triangle's
//!   plane (its normal stored with the triangle), then three inside-outside tests of the hit point
//!   against the edges. It takes a division, the hit point and three cross products on every ray
//!   that meets the plane in range, where Möller–Trumbore stops after `u` for most triangles: the
//!   dearer full test a pre-test of that time was meant to skip.

use glam::Vec3;

/// Triangles as first vertex and two edges, one array per coordinate, plus the squared "reach"
/// used by the distance comparison (filled only when a mode needs it; see [`crate::cull`]).
#[derive(Clone, Debug, Default)]
pub struct TriangleSoA {
    pub v0x: Vec<f32>,
    pub v0y: Vec<f32>,
    pub v0z: Vec<f32>,
    pub e1x: Vec<f32>,
    pub e1y: Vec<f32>,
    pub e1z: Vec<f32>,
    pub e2x: Vec<f32>,
    pub e2y: Vec<f32>,
    pub e2z: Vec<f32>,
    /// The second and third vertices themselves, per coordinate (`[x, y, z]`), for [`Watertight`].
    pub v1: [Vec<f32>; 3],
    pub v2: [Vec<f32>; 3],
    /// The plane normal `e1 x e2` (not normalised), per coordinate, for [`Geometric`].
    pub nrm: [Vec<f32>; 3],
}

impl TriangleSoA {
    /// Cold: builds the arrays from vertex positions and index triples.
    pub fn new(positions: &[Vec3], indices: &[[u32; 3]]) -> Self {
        let n = indices.len();
        let mut s = TriangleSoA {
            v0x: Vec::with_capacity(n),
            v0y: Vec::with_capacity(n),
            v0z: Vec::with_capacity(n),
            e1x: Vec::with_capacity(n),
            e1y: Vec::with_capacity(n),
            e1z: Vec::with_capacity(n),
            e2x: Vec::with_capacity(n),
            e2y: Vec::with_capacity(n),
            e2z: Vec::with_capacity(n),
            v1: [Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n)],
            v2: [Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n)],
            nrm: [Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n)],
        };
        for tri in indices {
            let a = positions[tri[0] as usize];
            let b = positions[tri[1] as usize];
            let c = positions[tri[2] as usize];
            let (e1, e2, nrm) = edges_and_normal(a, b, c);
            s.v0x.push(a.x);
            s.v0y.push(a.y);
            s.v0z.push(a.z);
            s.e1x.push(e1.x);
            s.e1y.push(e1.y);
            s.e1z.push(e1.z);
            s.e2x.push(e2.x);
            s.e2y.push(e2.y);
            s.e2z.push(e2.z);
            for k in 0..3 {
                s.v1[k].push(b[k]);
                s.v2[k].push(c[k]);
                s.nrm[k].push(nrm[k]);
            }
        }
        s
    }

    #[inline(always)]
    pub fn len(&self) -> usize {
        self.v0x.len()
    }

    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.v0x.is_empty()
    }

    #[inline(always)]
    pub fn v0(&self, i: usize) -> Vec3 {
        Vec3::new(self.v0x[i], self.v0y[i], self.v0z[i])
    }

    /// The second vertex itself (not `v0 + e1`).
    #[inline(always)]
    pub fn v1(&self, i: usize) -> Vec3 {
        Vec3::new(self.v1[0][i], self.v1[1][i], self.v1[2][i])
    }

    /// The third vertex itself (not `v0 + e2`).
    #[inline(always)]
    pub fn v2(&self, i: usize) -> Vec3 {
        Vec3::new(self.v2[0][i], self.v2[1][i], self.v2[2][i])
    }

    /// The plane normal `e1 x e2` (not normalised).
    #[inline(always)]
    pub fn nrm(&self, i: usize) -> Vec3 {
        Vec3::new(self.nrm[0][i], self.nrm[1][i], self.nrm[2][i])
    }

    #[inline(always)]
    pub fn e1(&self, i: usize) -> Vec3 {
        Vec3::new(self.e1x[i], self.e1y[i], self.e1z[i])
    }

    #[inline(always)]
    pub fn e2(&self, i: usize) -> Vec3 {
        Vec3::new(self.e2x[i], self.e2y[i], self.e2z[i])
    }

    /// The first vertex's coordinates as an array (`[x, y, z]` slices), as [`Watertight`] reads them.
    #[inline(always)]
    pub fn v0_arrays(&self) -> [&[f32]; 3] {
        [&self.v0x, &self.v0y, &self.v0z]
    }
}

/// The per-triangle values both layouts store besides the vertices: `e1 = b - a`, `e2 = c - a`
/// and the plane normal `e1 x e2` (not normalised). One function, so that the two layouts hold the
/// same values bit for bit.
#[inline]
fn edges_and_normal(a: Vec3, b: Vec3, c: Vec3) -> (Vec3, Vec3, Vec3) {
    let (e1, e2) = (b - a, c - a);
    (e1, e2, e1.cross(e2))
}

/// A triangle as Möller–Trumbore reads it: first vertex and two edges, 36 contiguous bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct MtRecord {
    pub v0: [f32; 3],
    pub e1: [f32; 3],
    pub e2: [f32; 3],
}

/// Triangles per [`MtBlock`].
pub const BLOCK: usize = 8;

/// Up to [`BLOCK`] triangles as Möller–Trumbore reads them, in lanes (a BVH leaf's, see
/// `bvh::wide`): first vertex and the two edges (the values of [`MtRecord`]), and the file index
/// of each. Lanes past the last triangle are zero and never tested (the leaf's count masks them).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct MtBlock {
    pub v0: [[f32; BLOCK]; 3],
    pub e1: [[f32; BLOCK]; 3],
    pub e2: [[f32; BLOCK]; 3],
    pub id: [u32; BLOCK],
}

impl MtBlock {
    pub const EMPTY: MtBlock =
        MtBlock { v0: [[0.0; BLOCK]; 3], e1: [[0.0; BLOCK]; 3], e2: [[0.0; BLOCK]; 3], id: [0; BLOCK] };
}

/// What the other full tests read besides [`MtRecord`]: the second and third vertices
/// themselves ([`Watertight`], [`Geometric`]) and the plane normal ([`Geometric`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct ExtRecord {
    pub v1: [f32; 3],
    pub v2: [f32; 3],
    pub nrm: [f32; 3],
}

/// The triangles of [`TriangleSoA`] as records (array of structures), with the same values: the
/// layout of the BVH's leaves. A leaf holds a few triangles in a row and a ray tests each whole,
/// so one record is one or two cache lines where the nine coordinate arrays of the SoA layout
/// are nine (measured on `bvh` renders of the anchors' workload: see docs/performance.md).
#[derive(Clone, Debug, Default)]
pub struct TriangleAoS {
    pub mt: Vec<MtRecord>,
    pub ext: Vec<ExtRecord>,
}

impl TriangleAoS {
    /// Cold: the records of `indices` over `positions`, in their order, with the values
    /// [`TriangleSoA::new`] computes (the same operations), built on rayon tasks.
    pub fn new(positions: &[Vec3], indices: &[[u32; 3]]) -> Self {
        Self::reordered(positions, indices, &(0..indices.len() as u32).collect::<Vec<_>>())
    }

    /// Cold: the records of triangles `order[0], order[1], ...` of `indices`, as [`TriangleAoS::new`]
    /// makes them (the BVH's leaf order, without a reordered copy of the indices).
    pub fn reordered(positions: &[Vec3], indices: &[[u32; 3]], order: &[u32]) -> Self {
        use rayon::prelude::*;
        let (mt, ext) = order
            .par_iter()
            .map(|&t| {
                let [a, b, c] = indices[t as usize].map(|k| positions[k as usize]);
                let (e1, e2, nrm) = edges_and_normal(a, b, c);
                let m = MtRecord { v0: a.to_array(), e1: e1.to_array(), e2: e2.to_array() };
                (m, ExtRecord { v1: b.to_array(), v2: c.to_array(), nrm: nrm.to_array() })
            })
            .unzip();
        TriangleAoS { mt, ext }
    }

    #[inline(always)]
    pub fn len(&self) -> usize {
        self.mt.len()
    }

    #[inline(always)]
    pub fn is_empty(&self) -> bool {
        self.mt.is_empty()
    }
}

/// A full ray/triangle test, chosen once per render as a type parameter of the kernels.
pub trait TriTest: Copy + Default + Send + Sync + 'static {
    /// Per-ray values computed once before the triangle loop.
    type Ray: Copy;
    /// Whether this is [`Watertight`] (the SIMD kernel branches on it at compile time).
    const WATERTIGHT: bool;
    /// Whether this is [`Geometric`] (likewise).
    const GEOMETRIC: bool;
    const NAME: &'static str;
    fn prepare(origin: Vec3, dir: Vec3) -> Self::Ray;
    /// Triangle `i` of `tris` (whose first vertex `v0` the caller has loaded already).
    #[allow(clippy::too_many_arguments)]
    fn test(
        r: &Self::Ray,
        origin: Vec3,
        dir: Vec3,
        tris: &TriangleSoA,
        i: usize,
        v0: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)>;
    /// Triangle `i` of `tris` in record layout: the answer [`TriTest::test`] gives on the
    /// [`TriangleSoA`] the records were made from (the same values, the same operations).
    fn test_at(
        r: &Self::Ray,
        origin: Vec3,
        dir: Vec3,
        tris: &TriangleAoS,
        i: usize,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)>;
}

/// Möller–Trumbore ([`intersect_triangle`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct MollerTrumbore;

impl TriTest for MollerTrumbore {
    type Ray = ();
    const WATERTIGHT: bool = false;
    const GEOMETRIC: bool = false;
    const NAME: &'static str = "mt";
    #[inline(always)]
    fn prepare(_: Vec3, _: Vec3) {}
    #[inline(always)]
    fn test(
        _: &(),
        origin: Vec3,
        dir: Vec3,
        tris: &TriangleSoA,
        i: usize,
        v0: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        intersect_triangle(origin, dir, v0, tris.e1(i), tris.e2(i), t_min, t_max)
    }
    #[inline(always)]
    fn test_at(
        _: &(),
        origin: Vec3,
        dir: Vec3,
        tris: &TriangleAoS,
        i: usize,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let m = &tris.mt[i];
        intersect_triangle(origin, dir, m.v0.into(), m.e1.into(), m.e2.into(), t_min, t_max)
    }
}

/// Woop, Benthin and Wald's watertight test ([`intersect_watertight`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Watertight;

impl TriTest for Watertight {
    type Ray = WatertightRay;
    const WATERTIGHT: bool = true;
    const GEOMETRIC: bool = false;
    const NAME: &'static str = "watertight";
    #[inline(always)]
    fn prepare(origin: Vec3, dir: Vec3) -> WatertightRay {
        WatertightRay::new(origin, dir)
    }
    #[inline(always)]
    fn test(
        r: &WatertightRay,
        _: Vec3,
        _: Vec3,
        tris: &TriangleSoA,
        i: usize,
        v0: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        intersect_watertight(r, v0, tris.v1(i), tris.v2(i), t_min, t_max)
    }
    #[inline(always)]
    fn test_at(
        r: &WatertightRay,
        _: Vec3,
        _: Vec3,
        tris: &TriangleAoS,
        i: usize,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let x = &tris.ext[i];
        intersect_watertight(r, tris.mt[i].v0.into(), x.v1.into(), x.v2.into(), t_min, t_max)
    }
}

/// The plane-then-edges test ([`intersect_geometric`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Geometric;

impl TriTest for Geometric {
    type Ray = ();
    const WATERTIGHT: bool = false;
    const GEOMETRIC: bool = true;
    const NAME: &'static str = "geometric";
    #[inline(always)]
    fn prepare(_: Vec3, _: Vec3) {}
    #[inline(always)]
    fn test(
        _: &(),
        origin: Vec3,
        dir: Vec3,
        tris: &TriangleSoA,
        i: usize,
        v0: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        intersect_geometric(origin, dir, v0, tris.v1(i), tris.v2(i), tris.e1(i), tris.nrm(i), t_min, t_max)
    }
    #[inline(always)]
    fn test_at(
        _: &(),
        origin: Vec3,
        dir: Vec3,
        tris: &TriangleAoS,
        i: usize,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let (m, x) = (&tris.mt[i], &tris.ext[i]);
        let (v1, v2, e1, n) = (x.v1.into(), x.v2.into(), m.e1.into(), x.nrm.into());
        intersect_geometric(origin, dir, m.v0.into(), v1, v2, e1, n, t_min, t_max)
    }
}

/// The textbook plane-then-edges test: `t` where the ray meets the plane of normal `n = e1 x e2`
/// through `v0`, then the hit point `p` must lie on the inner side of each edge (`n . (edge x
/// (p - start)) >= 0`, inclusive). Two-sided. Returns `(t, u, v)` with `p = v0 + u e1 + v e2`
/// (`u`, `v` from the edge functions over `n . n`). A ray parallel to the plane (`n . dir == 0`)
/// misses; NaNs from degenerate triangles fail every comparison and miss too. The SIMD kernel
/// repeats these operations in this order (`simd::tritest`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn intersect_geometric(
    origin: Vec3,
    dir: Vec3,
    v0: Vec3,
    v1: Vec3,
    v2: Vec3,
    e1: Vec3,
    n: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let denom = n.dot(dir);
    if denom == 0.0 {
        return None;
    }
    let t = n.dot(v0 - origin) / denom;
    if !(t > t_min && t < t_max) {
        return None;
    }
    let p = origin + dir * t;
    let w2 = n.dot(e1.cross(p - v0));
    let w0 = n.dot((v2 - v1).cross(p - v1));
    let w1 = n.dot((v0 - v2).cross(p - v2));
    if !(w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0) {
        return None;
    }
    let nn = n.dot(n);
    Some((t, w1 / nn, w2 / nn))
}

/// The per-ray part of the watertight test: the axis the ray runs most along (`kz`), the other two
/// (`kx`, `ky`, swapped when the ray runs along -kz so that winding is kept), and the shear.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    pub origin: Vec3,
    pub k: [usize; 3],
    /// `(dir[kx] / dir[kz], dir[ky] / dir[kz], 1 / dir[kz])`.
    pub shear: [f32; 3],
}

impl WatertightRay {
    #[inline(always)]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / dir[kz];
        WatertightRay { origin, k: [kx, ky, kz], shear: [dir[kx] / dir[kz], dir[ky] / dir[kz], sz] }
    }
}

/// The watertight test: `(t, u, v)` with `u`, `v` the weights of the second and third vertices
/// (as [`intersect_triangle`] gives them) when `t_min < t < t_max`. Two-sided; a ray through an
/// edge or vertex hits at least one of the triangles that share it.
#[inline(always)]
pub fn intersect_watertight(
    r: &WatertightRay,
    v0: Vec3,
    v1: Vec3,
    v2: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let [kx, ky, kz] = r.k;
    let [sx, sy, sz] = r.shear;
    let a = v0 - r.origin;
    let b = v1 - r.origin;
    let c = v2 - r.origin;
    let ax = a[kx] - sx * a[kz];
    let ay = a[ky] - sy * a[kz];
    let bx = b[kx] - sx * b[kz];
    let by = b[ky] - sy * b[kz];
    let cx = c[kx] - sx * c[kz];
    let cy = c[ky] - sy * c[kz];
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        let (ax, ay, bx, by, cx, cy) = (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
        u = (cx * by - cy * bx) as f32;
        v = (ax * cy - ay * cx) as f32;
        w = (bx * ay - by * ax) as f32;
    }
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let t_scaled = u * (sz * a[kz]) + v * (sz * b[kz]) + w * (sz * c[kz]);
    let inv = 1.0 / det;
    let t = t_scaled * inv;
    if t > t_min && t < t_max { Some((t, v * inv, w * inv)) } else { None }
}

/// Möller–Trumbore: the hit `(t, u, v)` of the ray `origin + t dir` with the triangle
/// `(v0, v0 + e1, v0 + e2)` when `t_min < t < t_max`, else `None`. Two-sided; edges and vertices
/// count as inside (inclusive barycentric bounds).
///
/// Early exits after `u` and `v`: most triangles are far from the ray and fail the `u` test, so
/// the branch predicts well and skips the second cross product. A branch-free variant (all of
/// `u`, `v`, `t`, one combined condition) measured 1.5x slower here (`cullbench render`,
/// 10,000-triangle torus, 320x240, mode none: 31.8 s against 20.9 s).
///
/// A ray parallel to the triangle's plane (`det == 0`) misses; NaNs from degenerate triangles fail
/// every comparison and miss too.
#[inline(always)]
pub fn intersect_triangle(
    origin: Vec3,
    dir: Vec3,
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, f32, f32)> {
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = origin - v0;
    let u = s.dot(p) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv_det;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    if t > t_min && t < t_max { Some((t, u, v)) } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> (Vec3, Vec3, Vec3) {
        // The triangle (0,0,0), (1,0,0), (0,1,0) in the z = 0 plane.
        (Vec3::ZERO, Vec3::X, Vec3::Y)
    }

    #[test]
    fn hit_in_the_middle() {
        let (v0, e1, e2) = tri();
        let h = intersect_triangle(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z, v0, e1, e2, 0.0, 10.0);
        let (t, u, v) = h.expect("hit");
        assert!((t - 1.0).abs() < 1e-6);
        assert!((u - 0.25).abs() < 1e-6 && (v - 0.25).abs() < 1e-6);
    }

    #[test]
    fn back_face_is_hit_too() {
        let (v0, e1, e2) = tri();
        let h = intersect_triangle(Vec3::new(0.25, 0.25, -1.0), Vec3::Z, v0, e1, e2, 0.0, 10.0);
        assert!(h.is_some());
    }

    #[test]
    fn miss_outside() {
        let (v0, e1, e2) = tri();
        for p in [Vec3::new(0.8, 0.8, 1.0), Vec3::new(-0.1, 0.5, 1.0), Vec3::new(0.5, -0.1, 1.0)] {
            assert!(intersect_triangle(p, -Vec3::Z, v0, e1, e2, 0.0, 10.0).is_none(), "{p}");
        }
    }

    #[test]
    fn grazing_edge_and_vertex_are_inside() {
        let (v0, e1, e2) = tri();
        // Exactly on the edge v = 0 and on the vertex v0: inclusive bounds count them as hits.
        assert!(intersect_triangle(Vec3::new(0.5, 0.0, 1.0), -Vec3::Z, v0, e1, e2, 0.0, 10.0).is_some());
        assert!(intersect_triangle(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z, v0, e1, e2, 0.0, 10.0).is_some());
        // On the hypotenuse u + v = 1.
        assert!(intersect_triangle(Vec3::new(0.5, 0.5, 1.0), -Vec3::Z, v0, e1, e2, 0.0, 10.0).is_some());
        // Just outside it.
        assert!(intersect_triangle(Vec3::new(0.5, 0.5001, 1.0), -Vec3::Z, v0, e1, e2, 0.0, 10.0).is_none());
    }

    #[test]
    fn parallel_ray_misses() {
        let (v0, e1, e2) = tri();
        // In the plane of the triangle, through its interior.
        assert!(intersect_triangle(Vec3::new(-1.0, 0.25, 0.0), Vec3::X, v0, e1, e2, 0.0, 10.0).is_none());
        // Parallel above it.
        assert!(intersect_triangle(Vec3::new(-1.0, 0.25, 0.5), Vec3::X, v0, e1, e2, 0.0, 10.0).is_none());
    }

    #[test]
    fn origin_behind_or_out_of_range() {
        let (v0, e1, e2) = tri();
        // The triangle is behind the origin.
        assert!(intersect_triangle(Vec3::new(0.25, 0.25, 1.0), Vec3::Z, v0, e1, e2, 0.0, 10.0).is_none());
        // Beyond t_max, and at t exactly t_max (exclusive).
        assert!(intersect_triangle(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z, v0, e1, e2, 0.0, 0.5).is_none());
        assert!(intersect_triangle(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z, v0, e1, e2, 0.0, 1.0).is_none());
    }

    #[test]
    fn geometric_agrees_with_moller_trumbore_inside_and_outside() {
        let (a, b, c) = tri();
        let (e1, e2) = (b - a, c - a);
        let n = e1.cross(e2);
        let geo = |o: Vec3, d: Vec3| intersect_geometric(o, d, a, b, c, e1, n, 0.0, f32::INFINITY);
        let mt = |o: Vec3, d: Vec3| intersect_triangle(o, d, a, e1, e2, 0.0, f32::INFINITY);
        let mut rng = crate::rng::SplitMix64::new(7);
        let mut hits = 0;
        for _ in 0..20_000 {
            let o = Vec3::new(rng.next_f32() * 4.0 - 2.0, rng.next_f32() * 4.0 - 2.0, rng.next_f32() * 4.0 - 2.0);
            let target = a + e1 * (rng.next_f32() * 1.6 - 0.3) + e2 * (rng.next_f32() * 1.6 - 0.3);
            let d = (target - o).normalize();
            match (geo(o, d), mt(o, d)) {
                (Some((t, u, v)), Some((t2, u2, v2))) => {
                    hits += 1;
                    assert!((t - t2).abs() < 1e-4 && (u - u2).abs() < 1e-4 && (v - v2).abs() < 1e-4);
                }
                (None, None) => {}
                (g, m) => {
                    // They may disagree only on the edge itself.
                    let (_, u, v) = g.or(m).unwrap();
                    assert!(u.abs() < 1e-4 || v.abs() < 1e-4 || (u + v - 1.0).abs() < 1e-4, "{g:?} {m:?}");
                }
            }
        }
        assert!(hits > 3_000, "{hits}");
        // Parallel and behind miss.
        assert_eq!(geo(Vec3::new(0.2, 0.2, 1.0), Vec3::X), None);
        assert_eq!(intersect_geometric(Vec3::new(0.2, 0.2, 1.0), Vec3::Z, a, b, c, e1, n, 0.0, 10.0), None);
    }

    #[test]
    fn degenerate_triangle_misses() {
        let v0 = Vec3::ZERO;
        let h = intersect_triangle(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z, v0, Vec3::X, 2.0 * Vec3::X, 0.0, 10.0);
        assert!(h.is_none());
    }
}
