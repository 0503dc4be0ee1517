//! The brute-force mesh kernel: every triangle, in file order, gets the mode's pre-test and, when it
//! passes, the full test (Möller–Trumbore by default, or the watertight one; see
//! [`crate::triangle`]). This is the paper's algorithm.
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking per
//! ray. The predicate `P` and the statistics sink `S` are type parameters, fixed once per render.

use crate::counters::{NoStats, Stats};
use crate::cull::Predicate;
use crate::ray::Ray;
use crate::triangle::{MollerTrumbore, TriTest, TriangleSoA};
use glam::Vec3;

/// Closest hit on the mesh: `(t, u, v, triangle index)`.
pub type TriHit = (f32, f32, f32, u32);

/// The mesh as the renderer sees it: paired closest-hit and any-hit queries. Implemented by the
/// brute-force kernel for each culling predicate; later accelerators implement it too.
pub trait MeshAccel: Sync {
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit>;
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool;

    /// Closest hits of a block of rays, `out[k]` for `rays[k]` in `(t_min, t_max[k])`, each the
    /// hit [`MeshAccel::intersect`] gives; nothing is counted. Kernels that gain from blocking
    /// (the SIMD brute force) override it; the renderer calls it for the primary rays of a row in
    /// timed renders. The slices have one length.
    fn intersect_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [Option<TriHit>]) {
        for ((ray, &tm), o) in rays.iter().zip(t_max).zip(out.iter_mut()) {
            *o = self.intersect(ray, t_min, tm, &mut NoStats);
        }
    }

    /// Any-hit answers of a block of rays, `out[k]` for `rays[k]` in `(t_min, t_max[k])`, each
    /// what [`MeshAccel::occluded`] answers; nothing is counted. The renderer calls it for the
    /// shadow rays of a row in timed renders; kernels that gain from blocking override it. The
    /// slices have one length.
    fn occluded_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
        for ((ray, &tm), o) in rays.iter().zip(t_max).zip(out.iter_mut()) {
            *o = self.occluded(ray, t_min, tm, &mut NoStats);
        }
    }
}

/// Brute force over all triangles with predicate `P` and full test `T`.
pub struct BruteForce<'a, P, T = MollerTrumbore> {
    pub tris: &'a TriangleSoA,
    pub pred: P,
    pub test: T,
}

impl<'a, P> BruteForce<'a, P, MollerTrumbore> {
    /// With the default full test (Möller–Trumbore).
    pub fn new(tris: &'a TriangleSoA, pred: P) -> Self {
        BruteForce { tris, pred, test: MollerTrumbore }
    }
}

impl<P: Predicate, T: TriTest> MeshAccel for BruteForce<'_, P, T> {
    #[inline]
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit> {
        let t = self.tris;
        let n = t.len();
        let (v0x, v0y, v0z) = (&t.v0x[..n], &t.v0y[..n], &t.v0z[..n]);
        let rd = self.pred.ray_data(ray);
        let tr = T::prepare(ray.origin, ray.dir);
        let mut best: Option<TriHit> = None;
        let mut t_best = t_max;
        for i in 0..n {
            let v0 = Vec3::new(v0x[i], v0y[i], v0z[i]);
            if !self.pred.pass(&rd, i, v0) {
                continue;
            }
            stats.triangle_test();
            if let Some((th, u, v)) = T::test(&tr, ray.origin, ray.dir, t, i, v0, t_min, t_best) {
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
        let rd = self.pred.ray_data(ray);
        let tr = T::prepare(ray.origin, ray.dir);
        for i in 0..n {
            let v0 = Vec3::new(v0x[i], v0y[i], v0z[i]);
            if P::CULLS {
                stats.cull_tests(1);
            }
            if !self.pred.pass(&rd, i, v0) {
                continue;
            }
            stats.triangle_test();
            if T::test(&tr, ray.origin, ray.dir, t, i, v0, t_min, t_max).is_some() {
                stats.triangle_hit();
                return true;
            }
        }
        false
    }
}
