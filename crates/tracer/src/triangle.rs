//! The full ray/triangle test (Möller–Trumbore 1997) and the per-triangle data it reads.
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking in
//! anything called per ray. Per-triangle data is precomputed once per render (`TriangleSoA::new`,
//! cold) in structure-of-arrays layout.
//!
//! Choice of test: Möller–Trumbore without back-face culling, the test the paper's brute-force
//! tracer and the C anchors use. It is not watertight: a ray through a shared edge can, in rare
//! rounding cases, miss both triangles. That is identical for every culling mode (the pre-tests
//! only decide *whether* this test runs), so it cannot make two modes' images differ.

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
        };
        for tri in indices {
            let a = positions[tri[0] as usize];
            let b = positions[tri[1] as usize];
            let c = positions[tri[2] as usize];
            let e1 = b - a;
            let e2 = c - a;
            s.v0x.push(a.x);
            s.v0y.push(a.y);
            s.v0z.push(a.z);
            s.e1x.push(e1.x);
            s.e1y.push(e1.y);
            s.e1z.push(e1.z);
            s.e2x.push(e2.x);
            s.e2y.push(e2.y);
            s.e2z.push(e2.z);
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

    #[inline(always)]
    pub fn e1(&self, i: usize) -> Vec3 {
        Vec3::new(self.e1x[i], self.e1y[i], self.e1z[i])
    }

    #[inline(always)]
    pub fn e2(&self, i: usize) -> Vec3 {
        Vec3::new(self.e2x[i], self.e2y[i], self.e2z[i])
    }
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
    fn degenerate_triangle_misses() {
        let v0 = Vec3::ZERO;
        let h = intersect_triangle(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z, v0, Vec3::X, 2.0 * Vec3::X, 0.0, 10.0);
        assert!(h.is_none());
    }
}
