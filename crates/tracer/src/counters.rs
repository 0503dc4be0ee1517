//! Exact counters of rays and tests. The kernels are generic over [`Stats`]: timed renders use
//! [`NoStats`], whose methods are empty and compile away; a separate counting pass uses
//! [`Counters`], one per image row, summed in row order at the end (integer sums, so the totals are
//! the same for any thread count).

use crate::ray::RayKind;
use std::ops::AddAssign;

/// What a render did. Every field is an exact count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub rays_primary: u64,
    pub rays_shadow: u64,
    pub rays_reflection: u64,
    pub rays_refraction: u64,
    /// Culling predicate evaluations (0 for mode `none`).
    pub cull_tests: u64,
    /// Full ray/triangle tests run (those the predicate let through).
    pub triangle_tests: u64,
    /// Full tests that found a hit inside the ray's current interval.
    pub triangle_hits: u64,
    /// Intersection tests against the other objects (spheres and planes).
    pub object_tests: u64,
    /// BVH nodes visited (mode `bvh` only).
    pub nodes_visited: u64,
    /// `cull_tests` and `triangle_tests` split by the kind of ray that made them (they sum to
    /// the totals): where the work goes, and what each ray kind keeps.
    pub cull_tests_primary: u64,
    pub cull_tests_shadow: u64,
    pub cull_tests_reflection: u64,
    pub cull_tests_refraction: u64,
    pub triangle_tests_primary: u64,
    pub triangle_tests_shadow: u64,
    pub triangle_tests_reflection: u64,
    pub triangle_tests_refraction: u64,
    /// The kind of the ray being traced (the last one counted): the kernels count a ray before
    /// they test it, and test it before the next ray is counted. Not a count: equal in every
    /// comparison and not summed.
    pub current: CurrentKind,
}

/// The ray kind [`Counters`] attributes tests to; compares equal to any other, so that counters
/// compare by their counts alone.
#[derive(Clone, Copy, Debug, Default)]
pub struct CurrentKind(pub RayKind);

impl PartialEq for CurrentKind {
    fn eq(&self, _: &CurrentKind) -> bool {
        true
    }
}

impl Eq for CurrentKind {}

impl Counters {
    pub fn rays_total(&self) -> u64 {
        self.rays_primary + self.rays_shadow + self.rays_reflection + self.rays_refraction
    }

    /// Rays that look for the closest hit (every kind but shadow rays).
    pub fn rays_closest(&self) -> u64 {
        self.rays_primary + self.rays_reflection + self.rays_refraction
    }
}

impl AddAssign for Counters {
    fn add_assign(&mut self, o: Counters) {
        self.rays_primary += o.rays_primary;
        self.rays_shadow += o.rays_shadow;
        self.rays_reflection += o.rays_reflection;
        self.rays_refraction += o.rays_refraction;
        self.cull_tests += o.cull_tests;
        self.triangle_tests += o.triangle_tests;
        self.triangle_hits += o.triangle_hits;
        self.object_tests += o.object_tests;
        self.nodes_visited += o.nodes_visited;
        self.cull_tests_primary += o.cull_tests_primary;
        self.cull_tests_shadow += o.cull_tests_shadow;
        self.cull_tests_reflection += o.cull_tests_reflection;
        self.cull_tests_refraction += o.cull_tests_refraction;
        self.triangle_tests_primary += o.triangle_tests_primary;
        self.triangle_tests_shadow += o.triangle_tests_shadow;
        self.triangle_tests_reflection += o.triangle_tests_reflection;
        self.triangle_tests_refraction += o.triangle_tests_refraction;
    }
}

impl Counters {
    /// The current ray kind's (cull tests, triangle tests) counters.
    #[inline(always)]
    fn by_kind(&mut self) -> (&mut u64, &mut u64) {
        match self.current.0 {
            RayKind::Primary => (&mut self.cull_tests_primary, &mut self.triangle_tests_primary),
            RayKind::Shadow => (&mut self.cull_tests_shadow, &mut self.triangle_tests_shadow),
            RayKind::Reflection => (&mut self.cull_tests_reflection, &mut self.triangle_tests_reflection),
            RayKind::Refraction => (&mut self.cull_tests_refraction, &mut self.triangle_tests_refraction),
        }
    }
}

/// Where the kernels report what they do. Implemented by [`Counters`] and by the no-op [`NoStats`].
pub trait Stats {
    fn ray(&mut self, kind: RayKind);
    fn cull_tests(&mut self, n: u64);
    fn triangle_test(&mut self);
    fn triangle_tests_add(&mut self, n: u64);
    fn triangle_hit(&mut self);
    fn object_test(&mut self);
    fn node_visit(&mut self);
    /// Full triangle tests so far (for per-pixel heatmaps); 0 for [`NoStats`].
    fn triangle_tests_so_far(&self) -> u64;
    /// The counts gathered (all zero for [`NoStats`]).
    fn into_counters(self) -> Counters;
}

impl Stats for Counters {
    #[inline(always)]
    fn ray(&mut self, kind: RayKind) {
        match kind {
            RayKind::Primary => self.rays_primary += 1,
            RayKind::Shadow => self.rays_shadow += 1,
            RayKind::Reflection => self.rays_reflection += 1,
            RayKind::Refraction => self.rays_refraction += 1,
        }
        self.current = CurrentKind(kind);
    }
    #[inline(always)]
    fn cull_tests(&mut self, n: u64) {
        self.cull_tests += n;
        *self.by_kind().0 += n;
    }
    #[inline(always)]
    fn triangle_test(&mut self) {
        self.triangle_tests += 1;
        *self.by_kind().1 += 1;
    }
    #[inline(always)]
    fn triangle_tests_add(&mut self, n: u64) {
        self.triangle_tests += n;
        *self.by_kind().1 += n;
    }
    #[inline(always)]
    fn triangle_hit(&mut self) {
        self.triangle_hits += 1;
    }
    #[inline(always)]
    fn object_test(&mut self) {
        self.object_tests += 1;
    }
    #[inline(always)]
    fn node_visit(&mut self) {
        self.nodes_visited += 1;
    }
    #[inline(always)]
    fn triangle_tests_so_far(&self) -> u64 {
        self.triangle_tests
    }
    fn into_counters(self) -> Counters {
        self
    }
}

/// Counting compiled out, for timed renders.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoStats;

impl Stats for NoStats {
    #[inline(always)]
    fn ray(&mut self, _kind: RayKind) {}
    #[inline(always)]
    fn cull_tests(&mut self, _n: u64) {}
    #[inline(always)]
    fn triangle_test(&mut self) {}
    #[inline(always)]
    fn triangle_tests_add(&mut self, _n: u64) {}
    #[inline(always)]
    fn triangle_hit(&mut self) {}
    #[inline(always)]
    fn object_test(&mut self) {}
    #[inline(always)]
    fn node_visit(&mut self) {}
    #[inline(always)]
    fn triangle_tests_so_far(&self) -> u64 {
        0
    }
    fn into_counters(self) -> Counters {
        Counters::default()
    }
}
