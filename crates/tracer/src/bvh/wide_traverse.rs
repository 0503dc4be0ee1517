//! Wide BVH traversal: closest hit and any hit over the 8-wide nodes of [`super::wide`], all 8
//! child boxes of a node tested in one step (AVX2, or a scalar loop where the CPU lacks it).
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking per
//! ray; the stack is a fixed array of [`STACK`] entries. The instruction set is a type parameter
//! ([`WideIsa`]), chosen once when the accelerator is made ([`WideBvhWith::new`] checks the CPU);
//! the whole traversal is `#[inline(always)]` into one `#[target_feature]` entry point per query, or
//! per block of rays for the blocked queries of timed renders.
//!
//! Same answers as brute force, by the binary traversal's rules ([`super::traverse`]): the slab
//! test is the same conservative one (padded boxes, exit distance times `EXIT_SCALE`, best distance
//! times `PRUNE_SLACK` when pruning), leaves run the same full test with the same inclusive limit
//! (Möller–Trumbore on a leaf's blocks, 8 lanes per step with the scalar test's operations; the
//! other tests `T::test_at` on the leaf records), and among equal distances the lowest file
//! index wins, so the
//! order in which leaves are visited (near child first here, by entry distance) cannot change the
//! closest hit. The slab test picks
//! each axis's near and far plane by the sign of the ray direction (equal to `min`/`max` of the
//! two plane distances whenever neither is NaN), so an empty slot's box (min `+inf`, max `-inf`)
//! is never entered; a NaN plane distance (origin exactly on a plane the ray is parallel to) is
//! ignored by `max`/`min` (the running bound is the second operand), which only keeps more boxes.

use super::traverse::{EXIT_SCALE, PRUNE_SLACK, leaf_closest, offer};
use super::wide::{WIDTH, WideNode};
use super::{Bvh, MAX_DEPTH};
use crate::brute::{MeshAccel, TriHit};
use crate::counters::{NoStats, Stats};
use crate::ray::Ray;
use crate::triangle::{BLOCK, MtBlock, TriTest, intersect_triangle};
use glam::Vec3;
use std::mem::MaybeUninit;

/// Stack entries: a node pushes at most `WIDTH` children and the tree is at most [`MAX_DEPTH`]
/// wide nodes deep (each wide level descends at least one binary level).
pub const STACK: usize = WIDTH * MAX_DEPTH + WIDTH;

/// A child waiting on the stack: node index or leaf start, leaf count (0: interior), entry distance.
#[derive(Clone, Copy)]
struct Entry {
    r: u32,
    n: u32,
    t: f32,
}

/// An instruction set for the 8-box test, and the query entry points compiled for it.
///
/// # Safety
/// `available` must say whether the CPU runs the entry points.
pub unsafe trait WideIsa: Copy + Default + Send + Sync + 'static {
    /// Per-ray data of the box test.
    type R: Copy;
    fn available() -> bool;
    /// # Safety
    /// The CPU must have the instruction set.
    unsafe fn prepare(ray: &Ray) -> Self::R;
    /// Entry distances of the 8 child boxes into `enter` and the mask of boxes the ray enters in
    /// `(t_min, t_max)` (conservatively).
    /// # Safety
    /// As [`WideIsa::prepare`].
    unsafe fn boxes(n: &WideNode, r: &Self::R, t_min: f32, t_max: f32, enter: &mut [f32; WIDTH]) -> u32;
    /// Möller–Trumbore on the [`BLOCK`] lanes of leaf block `b` (the scalar test's operations):
    /// the hit bits with `t_min < t < t_max`, and each hit lane's `t`, `u`, `v` in `tuv`.
    /// # Safety
    /// As [`WideIsa::prepare`].
    unsafe fn block_mt(b: &MtBlock, r: &Self::R, t_min: f32, t_max: f32, tuv: &mut [[f32; BLOCK]; 3]) -> u32;
    /// # Safety
    /// As [`WideIsa::prepare`].
    unsafe fn intersect<T: TriTest, S: Stats>(b: &Bvh, ray: &Ray, t_min: f32, t_max: f32, s: &mut S) -> Option<TriHit>;
    /// # Safety
    /// As [`WideIsa::prepare`].
    unsafe fn occluded<T: TriTest, S: Stats>(b: &Bvh, ray: &Ray, t_min: f32, t_max: f32, s: &mut S) -> bool;
    /// [`WideIsa::intersect`] for each ray of a block, uncounted, in one entry point (no call and
    /// no return through memory per ray).
    /// # Safety
    /// As [`WideIsa::prepare`].
    unsafe fn intersect_many<T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [Option<TriHit>]);
    /// [`WideIsa::occluded`] for each ray of a block, uncounted, in one entry point.
    /// # Safety
    /// As [`WideIsa::prepare`].
    unsafe fn occluded_many<T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]);
}

/// Closest hits of a block of rays, one after another, inlined into the caller's entry point.
#[inline(always)]
unsafe fn closest_many<I: WideIsa, T: TriTest>(
    b: &Bvh,
    rays: &[Ray],
    t_min: f32,
    t_max: &[f32],
    out: &mut [Option<TriHit>],
) {
    for ((ray, &tm), o) in rays.iter().zip(t_max).zip(out.iter_mut()) {
        *o = unsafe { closest::<I, T, NoStats>(b, ray, t_min, tm, &mut NoStats) };
    }
}

/// Any-hit answers of a block of rays, one after another, inlined into the caller's entry point.
#[inline(always)]
unsafe fn any_many<I: WideIsa, T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
    for ((ray, &tm), o) in rays.iter().zip(t_max).zip(out.iter_mut()) {
        *o = unsafe { any::<I, T, NoStats>(b, ray, t_min, tm, &mut NoStats) };
    }
}

/// The 8 boxes one at a time (any CPU).
#[derive(Clone, Copy, Debug, Default)]
pub struct Scalar8;

/// Per-ray slab data: origin, reciprocal direction, and per axis the index in [`WideNode::b`] of
/// the near and the far plane.
#[derive(Clone, Copy)]
pub struct SlabRay {
    o: [f32; 3],
    d: [f32; 3],
    inv: [f32; 3],
    near: [usize; 3],
    far: [usize; 3],
}

#[inline(always)]
fn slab_ray(ray: &Ray) -> SlabRay {
    let inv = ray.dir.recip().to_array();
    let neg = inv.map(|x| x.is_sign_negative() as usize);
    SlabRay {
        o: ray.origin.to_array(),
        d: ray.dir.to_array(),
        inv,
        near: [3 * neg[0], 1 + 3 * neg[1], 2 + 3 * neg[2]],
        far: [3 - 3 * neg[0], 4 - 3 * neg[1], 5 - 3 * neg[2]],
    }
}

unsafe impl WideIsa for Scalar8 {
    type R = SlabRay;
    fn available() -> bool {
        true
    }
    #[inline(always)]
    unsafe fn prepare(ray: &Ray) -> SlabRay {
        slab_ray(ray)
    }
    #[inline(always)]
    unsafe fn boxes(n: &WideNode, r: &SlabRay, t_min: f32, t_max: f32, enter: &mut [f32; WIDTH]) -> u32 {
        let mut mask = 0;
        for (k, enter_k) in enter.iter_mut().enumerate() {
            let (mut e, mut x) = (t_min, t_max);
            for a in 0..3 {
                e = ((n.b[r.near[a]][k] - r.o[a]) * r.inv[a]).max(e);
                x = ((n.b[r.far[a]][k] - r.o[a]) * r.inv[a]).min(x);
            }
            *enter_k = e;
            mask |= ((e <= x * EXIT_SCALE) as u32) << k;
        }
        mask
    }
    #[inline(always)]
    unsafe fn block_mt(b: &MtBlock, r: &SlabRay, t_min: f32, t_max: f32, tuv: &mut [[f32; BLOCK]; 3]) -> u32 {
        let (o, d) = (Vec3::from_array(r.o), Vec3::from_array(r.d));
        let mut bits = 0;
        for l in 0..BLOCK {
            let v = |a: &[[f32; BLOCK]; 3]| Vec3::new(a[0][l], a[1][l], a[2][l]);
            if let Some((t, u, w)) = intersect_triangle(o, d, v(&b.v0), v(&b.e1), v(&b.e2), t_min, t_max) {
                (tuv[0][l], tuv[1][l], tuv[2][l]) = (t, u, w);
                bits |= 1 << l;
            }
        }
        bits
    }
    unsafe fn intersect<T: TriTest, S: Stats>(b: &Bvh, ray: &Ray, t_min: f32, t_max: f32, s: &mut S) -> Option<TriHit> {
        unsafe { closest::<Self, T, S>(b, ray, t_min, t_max, s) }
    }
    unsafe fn occluded<T: TriTest, S: Stats>(b: &Bvh, ray: &Ray, t_min: f32, t_max: f32, s: &mut S) -> bool {
        unsafe { any::<Self, T, S>(b, ray, t_min, t_max, s) }
    }
    unsafe fn intersect_many<T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [Option<TriHit>]) {
        unsafe { closest_many::<Self, T>(b, rays, t_min, t_max, out) }
    }
    unsafe fn occluded_many<T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
        unsafe { any_many::<Self, T>(b, rays, t_min, t_max, out) }
    }
}

/// The 8 boxes in one AVX2 step.
#[derive(Clone, Copy, Debug, Default)]
pub struct Avx2x8;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use crate::simd::{Avx2, V3, mt_block};
    use std::arch::x86_64::*;

    /// Per-ray AVX2 data: origin and reciprocal direction splatted, near and far plane indices.
    #[derive(Clone, Copy)]
    pub struct Avx2Ray {
        o: [__m256; 3],
        d: [__m256; 3],
        inv: [__m256; 3],
        near: [usize; 3],
        far: [usize; 3],
    }

    unsafe impl WideIsa for Avx2x8 {
        type R = Avx2Ray;
        fn available() -> bool {
            std::arch::is_x86_feature_detected!("avx2")
        }
        #[inline(always)]
        unsafe fn prepare(ray: &Ray) -> Avx2Ray {
            let s = slab_ray(ray);
            unsafe {
                Avx2Ray {
                    o: s.o.map(|x| _mm256_set1_ps(x)),
                    d: s.d.map(|x| _mm256_set1_ps(x)),
                    inv: s.inv.map(|x| _mm256_set1_ps(x)),
                    near: s.near,
                    far: s.far,
                }
            }
        }
        #[inline(always)]
        unsafe fn boxes(n: &WideNode, r: &Avx2Ray, t_min: f32, t_max: f32, enter: &mut [f32; WIDTH]) -> u32 {
            unsafe {
                let (mut e, mut x) = (_mm256_set1_ps(t_min), _mm256_set1_ps(t_max));
                for a in 0..3 {
                    let lo = _mm256_load_ps(n.b[r.near[a]].as_ptr());
                    let hi = _mm256_load_ps(n.b[r.far[a]].as_ptr());
                    // `max`/`min` return the second operand when one is NaN: the running bound.
                    e = _mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(lo, r.o[a]), r.inv[a]), e);
                    x = _mm256_min_ps(_mm256_mul_ps(_mm256_sub_ps(hi, r.o[a]), r.inv[a]), x);
                }
                x = _mm256_mul_ps(x, _mm256_set1_ps(EXIT_SCALE));
                _mm256_storeu_ps(enter.as_mut_ptr(), e);
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(e, x)) as u32
            }
        }
        #[inline(always)]
        unsafe fn block_mt(b: &MtBlock, r: &Avx2Ray, t_min: f32, t_max: f32, tuv: &mut [[f32; BLOCK]; 3]) -> u32 {
            unsafe {
                let v3 = |a: &[__m256; 3]| V3::<Avx2> { x: a[0], y: a[1], z: a[2] };
                let (u, v, t, bits) = mt_block::<Avx2>(&v3(&r.o), &v3(&r.d), b, t_min, t_max);
                if bits != 0 {
                    _mm256_storeu_ps(tuv[0].as_mut_ptr(), t);
                    _mm256_storeu_ps(tuv[1].as_mut_ptr(), u);
                    _mm256_storeu_ps(tuv[2].as_mut_ptr(), v);
                }
                bits
            }
        }
        unsafe fn intersect<T: TriTest, S: Stats>(
            b: &Bvh,
            ray: &Ray,
            t_min: f32,
            t_max: f32,
            s: &mut S,
        ) -> Option<TriHit> {
            #[target_feature(enable = "avx2")]
            unsafe fn entry<T: TriTest, S: Stats>(
                b: &Bvh,
                ray: &Ray,
                t_min: f32,
                t_max: f32,
                s: &mut S,
            ) -> Option<TriHit> {
                unsafe { closest::<Avx2x8, T, S>(b, ray, t_min, t_max, s) }
            }
            unsafe { entry::<T, S>(b, ray, t_min, t_max, s) }
        }
        unsafe fn occluded<T: TriTest, S: Stats>(b: &Bvh, ray: &Ray, t_min: f32, t_max: f32, s: &mut S) -> bool {
            #[target_feature(enable = "avx2")]
            unsafe fn entry<T: TriTest, S: Stats>(b: &Bvh, ray: &Ray, t_min: f32, t_max: f32, s: &mut S) -> bool {
                unsafe { any::<Avx2x8, T, S>(b, ray, t_min, t_max, s) }
            }
            unsafe { entry::<T, S>(b, ray, t_min, t_max, s) }
        }
        unsafe fn intersect_many<T: TriTest>(
            b: &Bvh,
            rays: &[Ray],
            t_min: f32,
            t_max: &[f32],
            out: &mut [Option<TriHit>],
        ) {
            #[target_feature(enable = "avx2")]
            unsafe fn entry<T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [Option<TriHit>]) {
                unsafe { closest_many::<Avx2x8, T>(b, rays, t_min, t_max, out) }
            }
            unsafe { entry::<T>(b, rays, t_min, t_max, out) }
        }
        unsafe fn occluded_many<T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
            #[target_feature(enable = "avx2")]
            unsafe fn entry<T: TriTest>(b: &Bvh, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
                unsafe { any_many::<Avx2x8, T>(b, rays, t_min, t_max, out) }
            }
            unsafe { entry::<T>(b, rays, t_min, t_max, out) }
        }
    }
}

/// The wide BVH with full test `T`, its boxes tested on instruction set `I`.
pub struct WideBvhWith<'a, T, I> {
    pub bvh: &'a Bvh,
    pub test: T,
    isa: I,
}

impl<'a, T: TriTest, I: WideIsa> WideBvhWith<'a, T, I> {
    /// `None` when this CPU lacks `I`.
    pub fn new(bvh: &'a Bvh, test: T, isa: I) -> Option<Self> {
        I::available().then_some(WideBvhWith { bvh, test, isa })
    }
}

impl<T: TriTest, I: WideIsa> MeshAccel for WideBvhWith<'_, T, I> {
    #[inline]
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit> {
        let _ = self.isa;
        // SAFETY: `new` checked that the CPU has the instruction set.
        unsafe { I::intersect::<T, S>(self.bvh, ray, t_min, t_max, stats) }
    }
    #[inline]
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool {
        // SAFETY: as above.
        unsafe { I::occluded::<T, S>(self.bvh, ray, t_min, t_max, stats) }
    }
    fn intersect_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [Option<TriHit>]) {
        assert!(rays.len() == t_max.len() && rays.len() == out.len(), "intersect_many: slices of different lengths");
        // SAFETY: as above.
        unsafe { I::intersect_many::<T>(self.bvh, rays, t_min, t_max, out) }
    }
    fn occluded_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
        assert!(rays.len() == t_max.len() && rays.len() == out.len(), "occluded_many: slices of different lengths");
        // SAFETY: as above.
        unsafe { I::occluded_many::<T>(self.bvh, rays, t_min, t_max, out) }
    }
}

/// Asks the cache for what a pushed child will read when it is popped: an interior child's node
/// (its 4 lines), a leaf's first block (its 5). Only a hint: no fault, no effect on any answer.
/// At 100,000 triangles and more the traversal's time is its cache misses (`perf`, 1,000,000
/// triangles: a node's first box load and a leaf's first record load were a third of the
/// primary rays' samples), and a child pushed behind a nearer one has that one's work to hide
/// its latency under.
#[inline(always)]
fn prefetch_child(bvh: &Bvh, r: u32, count: u32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let (p, lines) = if count == 0 {
            (bvh.wide.as_ptr().wrapping_add(r as usize) as *const i8, 4)
        } else {
            (bvh.blocks.as_ptr().wrapping_add(r as usize) as *const i8, 5)
        };
        for line in 0..lines {
            // SAFETY: a prefetch never faults, whatever the address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (bvh, r, count);
}

/// Whether full test `T` is Möller–Trumbore, whose leaves are tested a block at a time; the
/// other tests read the leaf-order records ([`Bvh::recs`]) from [`Bvh::block_first`].
#[inline(always)]
fn blocked<T: TriTest>() -> bool {
    !T::WATERTIGHT && !T::GEOMETRIC
}

/// The closest hit among a leaf's `n` triangles from block `first`, by the tie rule of
/// [`leaf_closest`]: one limit per block (the best distance when the block starts, inclusive
/// once there is a hit), then the block's hits in lane order, which is leaf order. A lane the
/// scalar loop would reject by a limit tightened within the block is farther than the best hit
/// and loses the comparison, so the answer and the counters are the scalar loop's.
#[inline(always)]
unsafe fn leaf_blocks_closest<I: WideIsa, S: Stats>(
    bvh: &Bvh,
    rb: &I::R,
    first: usize,
    n: usize,
    t_min: f32,
    (t_best, best): (&mut f32, &mut Option<TriHit>),
    stats: &mut S,
) {
    let mut tuv = [[0f32; BLOCK]; 3];
    for (bi, start) in (first..).zip((0..n).step_by(BLOCK)) {
        let k = (n - start).min(BLOCK);
        stats.triangle_tests_add(k as u64);
        let blk = &bvh.blocks[bi];
        let limit = if best.is_some() { t_best.next_up() } else { *t_best };
        let mut hits = unsafe { I::block_mt(blk, rb, t_min, limit, &mut tuv) } & (u32::MAX >> (32 - k));
        while hits != 0 {
            let l = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            offer((tuv[0][l], tuv[1][l], tuv[2][l], blk.id[l]), (&mut *t_best, &mut *best), stats);
        }
    }
}

/// Whether a leaf's `n` triangles from block `first` block the ray; counts the triangles the
/// scalar loop tests (up to the first hit, in leaf order).
#[inline(always)]
unsafe fn leaf_blocks_any<I: WideIsa, S: Stats>(
    bvh: &Bvh,
    rb: &I::R,
    first: usize,
    n: usize,
    (t_min, t_max): (f32, f32),
    stats: &mut S,
) -> bool {
    let mut tuv = [[0f32; BLOCK]; 3];
    for (bi, start) in (first..).zip((0..n).step_by(BLOCK)) {
        let k = (n - start).min(BLOCK);
        let hits = unsafe { I::block_mt(&bvh.blocks[bi], rb, t_min, t_max, &mut tuv) } & (u32::MAX >> (32 - k));
        if hits != 0 {
            stats.triangle_tests_add(hits.trailing_zeros() as u64 + 1);
            stats.triangle_hit();
            return true;
        }
        stats.triangle_tests_add(k as u64);
    }
    false
}

/// Closest hit: children near to far by entry distance, popped ones skipped once the best hit is
/// nearer than their entry.
#[inline(always)]
unsafe fn closest<I: WideIsa, T: TriTest, S: Stats>(
    bvh: &Bvh,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> Option<TriHit> {
    if !super::traceable(ray, t_min, t_max) {
        return None;
    }
    let wide = &bvh.wide[..];
    let tr = T::prepare(ray.origin, ray.dir);
    let (o, d) = (ray.origin, ray.dir);
    let rb = unsafe { I::prepare(ray) };
    // Uninitialised: zeroing 6 KiB per ray was 10 % of a primary-ray profile. Only entries below
    // `sp`, all written, are read.
    let mut stack = [const { MaybeUninit::<Entry>::uninit() }; STACK];
    let mut sp = 0usize;
    let mut node = 0usize;
    let mut best: Option<TriHit> = None;
    let mut t_best = t_max;
    let mut enter = [0f32; WIDTH];
    loop {
        stats.node_visit();
        let n = &wide[node];
        let mut mask = unsafe { I::boxes(n, &rb, t_min, t_best * PRUNE_SLACK, &mut enter) };
        // Push the children entered, the farthest deepest (insertion by entry distance).
        let base = sp;
        while mask != 0 {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            let e = Entry { r: n.child[k], n: n.count[k], t: enter[k] };
            prefetch_child(bvh, e.r, e.n);
            let mut j = sp;
            // SAFETY (the `assume_init`s): `base <= j - 1 < sp`, written.
            while j > base && unsafe { stack[j - 1].assume_init() }.t < e.t {
                stack[j] = stack[j - 1];
                j -= 1;
            }
            stack[j].write(e);
            sp += 1;
        }
        // Pop until an interior node the ray still reaches within the best distance; test leaves.
        loop {
            if sp == 0 {
                return best;
            }
            sp -= 1;
            let e = unsafe { stack[sp].assume_init() };
            // Entered before the best hit so far (its exit was clipped to a larger best distance).
            if !(e.t <= t_best * PRUNE_SLACK * EXIT_SCALE) {
                continue;
            }
            if e.n == 0 {
                node = e.r as usize;
                break;
            }
            stats.node_visit();
            if blocked::<T>() {
                let (tb, b) = (&mut t_best, &mut best);
                unsafe { leaf_blocks_closest::<I, S>(bvh, &rb, e.r as usize, e.n as usize, t_min, (tb, b), stats) };
            } else {
                let first = bvh.block_first[e.r as usize] as usize;
                let leaf = first..first + e.n as usize;
                leaf_closest::<T, S>(bvh, &tr, (o, d), leaf, t_min, (&mut t_best, &mut best), stats);
            }
        }
    }
}

/// Any hit: children in slot order, leaves tested as soon as their box is entered.
#[inline(always)]
unsafe fn any<I: WideIsa, T: TriTest, S: Stats>(bvh: &Bvh, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool {
    if !super::traceable(ray, t_min, t_max) {
        return false;
    }
    let wide = &bvh.wide[..];
    let tr = T::prepare(ray.origin, ray.dir);
    let (o, d) = (ray.origin, ray.dir);
    let rb = unsafe { I::prepare(ray) };
    let mut stack = [const { MaybeUninit::<u32>::uninit() }; STACK];
    stack[0].write(0);
    let mut sp = 1usize;
    let mut enter = [0f32; WIDTH];
    while sp > 0 {
        sp -= 1;
        // SAFETY: entries below the old `sp` are written.
        let n = &wide[unsafe { stack[sp].assume_init() } as usize];
        stats.node_visit();
        let mut mask = unsafe { I::boxes(n, &rb, t_min, t_max * PRUNE_SLACK, &mut enter) };
        while mask != 0 {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if n.count[k] == 0 {
                prefetch_child(bvh, n.child[k], 0);
                stack[sp].write(n.child[k]);
                sp += 1;
                continue;
            }
            stats.node_visit();
            if blocked::<T>() {
                let (first, count) = (n.child[k] as usize, n.count[k] as usize);
                if unsafe { leaf_blocks_any::<I, S>(bvh, &rb, first, count, (t_min, t_max), stats) } {
                    return true;
                }
                continue;
            }
            let first = bvh.block_first[n.child[k] as usize] as usize;
            for i in first..first + n.count[k] as usize {
                stats.triangle_test();
                if T::test_at(&tr, o, d, &bvh.recs, i, t_min, t_max).is_some() {
                    stats.triangle_hit();
                    return true;
                }
            }
        }
    }
    false
}
