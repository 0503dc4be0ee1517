//! The brute-force mesh kernel: every triangle, in file order, gets the mode's pre-test and, when it
//! passes, the full Möller–Trumbore test. This is the paper's algorithm.
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking per
//! ray. The predicate `P` and the statistics sink `S` are type parameters, fixed once per render.

use crate::counters::Stats;
use crate::cull::Predicate;
use crate::ray::Ray;
use crate::triangle::{TriangleSoA, intersect_triangle};
use glam::Vec3;

/// Closest hit on the mesh: `(t, u, v, triangle index)`.
pub type TriHit = (f32, f32, f32, u32);

/// The mesh as the renderer sees it: paired closest-hit and any-hit queries. Implemented by the
/// brute-force kernel for each culling predicate; later accelerators implement it too.
pub trait MeshAccel: Sync {
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit>;
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool;
}

/// Brute force over all triangles with predicate `P`.
pub struct BruteForce<'a, P> {
    pub tris: &'a TriangleSoA,
    pub pred: P,
}

impl<P: Predicate> MeshAccel for BruteForce<'_, P> {
    #[inline]
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit> {
        let t = self.tris;
        let n = t.len();
        let (v0x, v0y, v0z) = (&t.v0x[..n], &t.v0y[..n], &t.v0z[..n]);
        let (e1x, e1y, e1z) = (&t.e1x[..n], &t.e1y[..n], &t.e1z[..n]);
        let (e2x, e2y, e2z) = (&t.e2x[..n], &t.e2y[..n], &t.e2z[..n]);
        let rd = self.pred.ray_data(ray);
        let mut best: Option<TriHit> = None;
        let mut t_best = t_max;
        for i in 0..n {
            let v0 = Vec3::new(v0x[i], v0y[i], v0z[i]);
            if !self.pred.pass(&rd, i, v0) {
                continue;
            }
            stats.triangle_test();
            let e1 = Vec3::new(e1x[i], e1y[i], e1z[i]);
            let e2 = Vec3::new(e2x[i], e2y[i], e2z[i]);
            if let Some((th, u, v)) = intersect_triangle(ray.origin, ray.dir, v0, e1, e2, t_min, t_best) {
                stats.triangle_hit();
                t_best = th;
                best = Some((th, u, v, i as u32));
            }
        }
        if P::CULLS {
            stats.cull_tests(n as u64);
        }
        best
    }

    #[inline]
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool {
        let t = self.tris;
        let n = t.len();
        let (v0x, v0y, v0z) = (&t.v0x[..n], &t.v0y[..n], &t.v0z[..n]);
        let (e1x, e1y, e1z) = (&t.e1x[..n], &t.e1y[..n], &t.e1z[..n]);
        let (e2x, e2y, e2z) = (&t.e2x[..n], &t.e2y[..n], &t.e2z[..n]);
        let rd = self.pred.ray_data(ray);
        for i in 0..n {
            let v0 = Vec3::new(v0x[i], v0y[i], v0z[i]);
            if P::CULLS {
                stats.cull_tests(1);
            }
            if !self.pred.pass(&rd, i, v0) {
                continue;
            }
            stats.triangle_test();
            let e1 = Vec3::new(e1x[i], e1y[i], e1z[i]);
            let e2 = Vec3::new(e2x[i], e2y[i], e2z[i]);
            if intersect_triangle(ray.origin, ray.dir, v0, e1, e2, t_min, t_max).is_some() {
                stats.triangle_hit();
                return true;
            }
        }
        false
    }
}
