//! BVH traversal: closest hit and any hit, fixed stack, near child first.
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking per
//! ray; the stack is a fixed array of [`MAX_DEPTH`] entries.
//!
//! Same answers as brute force: the slab test is conservative (boxes are padded at build time and
//! the exit distance is scaled by `1 + 2 gamma(3)` as in pbrt), and among triangles hit at exactly
//! the same distance the one with the lowest file index wins, as it does when brute force tests
//! triangles in file order with a strict `<`.
//!
//! One limit, measured by `tests/bvh.rs`: for a ray nearly parallel to a triangle's plane,
//! Möller–Trumbore's `t` can put the reported hit point outside the triangle's own bounding box
//! (seen: 1e-4 off on a unit-sized mesh). Brute force accepts such a hit; the BVH can prune the
//! box when a nearer hit is already known. Pruning therefore allows a relative slack of
//! [`PRUNE_SLACK`] beyond the best distance; with it, 0 of the 122,000 seeded rays of the test
//! (a third of them aimed exactly at vertices and edges) disagree with brute force. The test still
//! tolerates a rare grazing-ray disagreement (ray-plane cosine under 0.05, same distance within
//! 1e-4), since the slack is not a proof; whole renders are checked pixel for pixel by the runner.

use super::{Bvh, MAX_DEPTH, Node};
use crate::brute::{MeshAccel, TriHit};
use crate::counters::Stats;
use crate::ray::Ray;
use crate::triangle::{MollerTrumbore, TriTest};
use glam::Vec3A;

/// The BVH with a chosen full test `T` (`Bvh` itself is the BVH with Möller–Trumbore).
pub struct BvhWith<'a, T> {
    pub bvh: &'a Bvh,
    pub test: T,
}

/// Relative slack on the best-distance bound when pruning boxes (see the header).
pub const PRUNE_SLACK: f32 = 1.0 + 1e-4;

/// `1 + 2 gamma(3)` with `gamma(n) = n eps / (1 - n eps)`, `eps = 2^-24` (pbrt-v4, 6.8.2).
pub const EXIT_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Entry distance of the ray into the node's box, if it enters within `(t_min, t_max)`.
///
/// SSE lanes (`Vec3A`): `min`/`max` take the second operand when one is NaN. A NaN appears only
/// when the origin lies exactly on a box plane of an axis the ray is parallel to (`0 * inf`); the
/// build pads every box, so that needs an origin exactly on a padded plane, and the tests aim rays
/// along axes through edges without meeting it.
#[inline(always)]
fn slab(node: &Node, o: Vec3A, inv: Vec3A, t_min: f32, t_max: f32) -> Option<f32> {
    let t0 = (Vec3A::from_array(node.bmin) - o) * inv;
    let t1 = (Vec3A::from_array(node.bmax) - o) * inv;
    let near = t0.min(t1);
    let far = t0.max(t1);
    let enter = near.max_element().max(t_min);
    let exit = far.min_element().min(t_max) * EXIT_SCALE;
    (enter <= exit).then_some(enter)
}

/// The leaf-order triangles `leaf` against the ray, updating the closest hit: the tie rule of the
/// header (inclusive at the best distance, so an equal `t` can go to the lower file index). One
/// copy for the binary and the wide traversal.
#[inline(always)]
pub(super) fn leaf_closest<T: TriTest, S: Stats>(
    bvh: &Bvh,
    tr: &T::Ray,
    (o, d): (glam::Vec3, glam::Vec3),
    leaf: std::ops::Range<usize>,
    t_min: f32,
    (t_best, best): (&mut f32, &mut Option<TriHit>),
    stats: &mut S,
) {
    for k in leaf {
        stats.triangle_test();
        let id = bvh.tri_ids[k];
        let limit = if best.is_some() { t_best.next_up() } else { *t_best };
        if let Some((t, u, v)) = T::test_at(tr, o, d, &bvh.recs, k, t_min, limit) {
            offer((t, u, v, id), (t_best, best), stats);
        }
    }
}

/// Keeps `hit` if it is nearer than the best so far, or as near with a lower file index (the tie
/// rule of the header), and counts it as a hit then. One copy for every leaf loop.
#[inline(always)]
pub(super) fn offer<S: Stats>(hit: TriHit, (t_best, best): (&mut f32, &mut Option<TriHit>), stats: &mut S) {
    let (t, _, _, id) = hit;
    let better = match *best {
        None => true,
        Some((bt, _, _, bid)) => t < bt || (t == bt && id < bid),
    };
    if better {
        stats.triangle_hit();
        *t_best = t;
        *best = Some(hit);
    }
}

impl MeshAccel for Bvh {
    #[inline]
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit> {
        BvhWith { bvh: self, test: MollerTrumbore }.intersect(ray, t_min, t_max, stats)
    }
    #[inline]
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool {
        BvhWith { bvh: self, test: MollerTrumbore }.occluded(ray, t_min, t_max, stats)
    }
}

impl<T: TriTest> MeshAccel for BvhWith<'_, T> {
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit> {
        if !super::traceable(ray, t_min, t_max) {
            return None;
        }
        let bvh = self.bvh;
        let tr = T::prepare(ray.origin, ray.dir);
        let o = ray.origin;
        let (oa, inv) = (Vec3A::from(o), Vec3A::from(ray.dir.recip()));
        // Far children waiting, with the distance at which the ray enters them.
        let mut stack = [(0u32, 0f32); MAX_DEPTH + 2];
        let mut sp = 0usize;
        let mut node = 0usize;
        let mut best: Option<TriHit> = None;
        let mut t_best = t_max;
        if slab(&bvh.nodes[0], oa, inv, t_min, t_best).is_none() {
            stats.node_visit();
            return None;
        }
        loop {
            stats.node_visit();
            let n = &bvh.nodes[node];
            if n.count > 0 {
                let leaf = n.first as usize..(n.first + n.count) as usize;
                leaf_closest::<T, S>(bvh, &tr, (o, ray.dir), leaf, t_min, (&mut t_best, &mut best), stats);
            } else {
                let (a, b) = (n.first as usize, n.first as usize + 1);
                let ta = slab(&bvh.nodes[a], oa, inv, t_min, t_best * PRUNE_SLACK);
                let tb = slab(&bvh.nodes[b], oa, inv, t_min, t_best * PRUNE_SLACK);
                match (ta, tb) {
                    (Some(x), Some(y)) => {
                        let (near, far, t_far) = if x <= y { (a, b, y) } else { (b, a, x) };
                        stack[sp] = (far as u32, t_far);
                        sp += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node that the ray still reaches within the best distance.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                let (c, t_enter) = stack[sp];
                // Entered before the best hit so far (the box's exit cannot have moved: it was
                // clipped to an earlier, larger best distance).
                if t_enter <= t_best * PRUNE_SLACK * EXIT_SCALE {
                    node = c as usize;
                    break;
                }
            }
        }
    }

    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool {
        if !super::traceable(ray, t_min, t_max) {
            return false;
        }
        let bvh = self.bvh;
        let tr = T::prepare(ray.origin, ray.dir);
        let o = ray.origin;
        let (oa, inv) = (Vec3A::from(o), Vec3A::from(ray.dir.recip()));
        let mut stack = [0u32; MAX_DEPTH + 2];
        let mut sp = 0usize;
        stack[sp] = 0;
        sp += 1;
        while sp > 0 {
            sp -= 1;
            let n = &bvh.nodes[stack[sp] as usize];
            stats.node_visit();
            if slab(n, oa, inv, t_min, t_max * PRUNE_SLACK).is_none() {
                continue;
            }
            if n.count > 0 {
                for k in n.first as usize..(n.first + n.count) as usize {
                    stats.triangle_test();
                    if T::test_at(&tr, o, ray.dir, &bvh.recs, k, t_min, t_max).is_some() {
                        stats.triangle_hit();
                        return true;
                    }
                }
            } else {
                stack[sp] = n.first;
                stack[sp + 1] = n.first + 1;
                sp += 2;
            }
        }
        false
    }
}
