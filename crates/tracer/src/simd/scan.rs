//! The loops of the SIMD kernel: one ray over the triangles ([`intersect`], [`occluded`]) and a
//! block of rays over chunks of triangles ([`intersect_many`], [`occluded_many`]; the chunk is
//! [`super::chunk_of`] the full test), generic over the lanes, the predicate, the full test and
//! the statistics sink.
//!
//! Hot-kernel rules for this file: `#[inline(always)]`, no allocation, no `dyn`, `Result`, logging
//! or locking. Passing lanes are taken in triangle order with the scalar kernel's strict
//! `t < t_best`, and the counters count the scalar kernel's events (an any-hit scan counts up to
//! its first hit, as the scalar one stops there).

use super::chunk_of;
use super::lanes::{Lanes, V3, load3, splat3, valid_bits};
use super::predicate::SimdPredicate;
use super::tritest::{full_test, watertight_ray};
use crate::brute::TriHit;
use crate::counters::{NoStats, Stats};
use crate::ray::Ray;
use crate::triangle::{TriTest, TriangleSoA, WatertightRay};
use glam::Vec3;

/// Step `i..i+W` of a scan: the lanes that hold triangles, their first vertices, and the lanes among
/// them that pass the predicate.
#[inline(always)]
unsafe fn step_bits<L: Lanes, P: SimdPredicate, const TAIL: bool>(
    pred: &P,
    tr: &TriangleSoA,
    rd: &P::RayData,
    (ov, dv): (&V3<L>, &V3<L>),
    i: usize,
) -> (u32, V3<L>, u32) {
    let valid = if TAIL { valid_bits::<L>(tr.len(), i) } else { L::FULL };
    let v0 = unsafe { load3::<L, TAIL>(&tr.v0x, &tr.v0y, &tr.v0z, i) };
    let pass = unsafe { pred.bits::<L, TAIL>(rd, ov, dv, &v0, tr, i) } & valid;
    (valid, v0, pass)
}

/// The full test of step `i..i+W` on its `pass` lanes, keeping the closest hit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn test_passes<L: Lanes, T: TriTest, S: Stats, const TAIL: bool>(
    tr: &TriangleSoA,
    (ov, dv, wr): (&V3<L>, &V3<L>, &WatertightRay),
    v0: &V3<L>,
    i: usize,
    pass: u32,
    t_min: f32,
    t_best: &mut f32,
    best: &mut Option<TriHit>,
    stats: &mut S,
) {
    stats.triangle_tests_add(pass.count_ones() as u64);
    let (u, v, t, hit) = unsafe { full_test::<L, T, TAIL>(wr, ov, dv, tr, i, pass, v0, t_min, *t_best) };
    let mut m = hit & pass;
    if m != 0 {
        let (mut ua, mut va, mut ta) = ([0f32; 16], [0f32; 16], [0f32; 16]);
        unsafe {
            L::store(ua.as_mut_ptr(), u);
            L::store(va.as_mut_ptr(), v);
            L::store(ta.as_mut_ptr(), t);
        }
        // In triangle order with the scalar kernel's strict `<`.
        while m != 0 {
            let l = m.trailing_zeros() as usize;
            m &= m - 1;
            if ta[l] < *t_best {
                stats.triangle_hit();
                *t_best = ta[l];
                *best = Some((ta[l], ua[l], va[l], (i + l) as u32));
            }
        }
    }
}

/// One step of [`scan`]: triangles `i..i+W`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn scan_step<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats, const TAIL: bool>(
    pred: &P,
    tr: &TriangleSoA,
    rd: &P::RayData,
    rv: (&V3<L>, &V3<L>, &WatertightRay),
    i: usize,
    t_min: f32,
    t_best: &mut f32,
    best: &mut Option<TriHit>,
    stats: &mut S,
) {
    let (_, v0, pass) = unsafe { step_bits::<L, P, TAIL>(pred, tr, rd, (rv.0, rv.1), i) };
    if pass != 0 {
        unsafe { test_passes::<L, T, S, TAIL>(tr, rv, &v0, i, pass, t_min, t_best, best, stats) };
    }
}

/// The first full step `i..i+W` at or after `i` (stepping by `W`, below `end`) with a lane that
/// passes the predicate, and its pass bits; `(end, 0)` when there is none. The culling scans run
/// their predicate in this loop, which splats the ray's vectors itself, and run the full test
/// outside it. With the predicate and the full test in one loop, the full test's registers pushed
/// the predicate's per-ray vectors onto the stack, reloaded at every step; in a loop of its own
/// (inlined like the rest) the compiler keeps them in registers.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn next_pass<L: Lanes, P: SimdPredicate>(
    pred: &P,
    tr: &TriangleSoA,
    rd: &P::RayData,
    o: Vec3,
    d: Vec3,
    mut i: usize,
    end: usize,
) -> (usize, u32) {
    let (ov, dv) = unsafe { (splat3::<L>(o), splat3::<L>(d)) };
    while i < end {
        let (_, _, pass) = unsafe { step_bits::<L, P, false>(pred, tr, rd, (&ov, &dv), i) };
        if pass != 0 {
            return (i, pass);
        }
        i += L::W;
    }
    (end, 0)
}

/// [`next_pass`] in the predicate's shared-point form ([`SimdPredicate::eye_bits`]) of table
/// `table`.
#[inline(always)]
unsafe fn next_pass_eye<L: Lanes, P: SimdPredicate>(
    pred: &P,
    rd: &P::RayData,
    table: usize,
    mut i: usize,
    end: usize,
) -> (usize, u32) {
    let du = unsafe { splat3::<L>(pred.eye_dir(rd)) };
    while i < end {
        let pass = unsafe { pred.eye_bits::<L>(table, &du, i) };
        if pass != 0 {
            return (i, pass);
        }
        i += L::W;
    }
    (end, 0)
}

/// The next step with a pass, in the form the ray takes (`eye`: its table, chosen once per scan).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn next_pass_any<L: Lanes, P: SimdPredicate>(
    pred: &P,
    tr: &TriangleSoA,
    rd: &P::RayData,
    eye: Option<usize>,
    o: Vec3,
    d: Vec3,
    i: usize,
    end: usize,
) -> (usize, u32) {
    match eye {
        Some(t) => unsafe { next_pass_eye::<L, P>(pred, rd, t, i, end) },
        None => unsafe { next_pass::<L, P>(pred, tr, rd, o, d, i, end) },
    }
}

/// One ray over triangles `i0..i1` (`i0` a multiple of `W`, `i1 <= n`), carrying its closest
/// hit so far: full steps with unchecked loads, then at most one padded step at the end.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn scan<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats>(
    pred: &P,
    tr: &TriangleSoA,
    ray: &Ray,
    i0: usize,
    i1: usize,
    t_min: f32,
    t_best: &mut f32,
    best: &mut Option<TriHit>,
    stats: &mut S,
) {
    let (o, d) = (ray.origin, ray.dir);
    let rd = pred.ray_data(ray);
    let (ov, dv) = unsafe { (splat3::<L>(o), splat3::<L>(d)) };
    let wr = watertight_ray::<T>(o, d);
    let full_end = i0 + (i1 - i0) / L::W * L::W;
    let mut i = i0;
    if P::CULLS {
        // The segment's end is the best hit so far (or the query's limit): a table the ray takes
        // holds for any point of its line.
        let eye = pred.eye_of(o, d, *t_best);
        while i < full_end {
            let (j, pass) = unsafe { next_pass_any::<L, P>(pred, tr, &rd, eye, o, d, i, full_end) };
            i = j; // `full_end` when no step passes
            if pass == 0 {
                break;
            }
            let v0 = unsafe { load3::<L, false>(&tr.v0x, &tr.v0y, &tr.v0z, j) };
            let rv = (&ov, &dv, &wr);
            unsafe { test_passes::<L, T, S, false>(tr, rv, &v0, j, pass, t_min, t_best, best, stats) };
            i = j + L::W;
        }
    }
    while i < full_end {
        unsafe { scan_step::<L, P, T, S, false>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_best, best, stats) };
        i += L::W;
    }
    if i < i1 {
        unsafe { scan_step::<L, P, T, S, true>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_best, best, stats) };
    }
}

#[inline(always)]
pub(super) unsafe fn intersect<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats>(
    pred: &P,
    tr: &TriangleSoA,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> Option<TriHit> {
    let (mut t_best, mut best) = (t_max, None);
    unsafe { scan::<L, P, T, S>(pred, tr, ray, 0, tr.len(), t_min, &mut t_best, &mut best, stats) };
    if P::CULLS {
        stats.cull_tests(tr.len() as u64);
    }
    best
}

/// Rays × triangles in chunks of [`super::chunk_of`] triangles: every ray runs over one chunk
/// before the next chunk is touched.
#[inline(always)]
pub(super) unsafe fn intersect_many<L: Lanes, P: SimdPredicate, T: TriTest>(
    pred: &P,
    tr: &TriangleSoA,
    rays: &[Ray],
    t_min: f32,
    t_max: &[f32],
    out: &mut [Option<TriHit>],
) {
    out.fill(None);
    let n = tr.len();
    let mut c0 = 0;
    while c0 < n {
        let c1 = (c0 + chunk_of::<T>()).min(n);
        for ((ray, &tm), best) in rays.iter().zip(t_max).zip(out.iter_mut()) {
            let mut t_best = best.map_or(tm, |h| h.0);
            unsafe { scan::<L, P, T, NoStats>(pred, tr, ray, c0, c1, t_min, &mut t_best, best, &mut NoStats) };
        }
        c0 = c1;
    }
}

/// The full test of step `i..i+W` on its `pass` lanes for an any-hit scan: whether one blocks the
/// ray, counting as the scalar kernel does (it stops at the first hit; `valid` are the step's
/// lanes that hold triangles).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn occluded_passes<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats, const TAIL: bool>(
    tr: &TriangleSoA,
    (ov, dv, wr): (&V3<L>, &V3<L>, &WatertightRay),
    v0: &V3<L>,
    i: usize,
    valid: u32,
    pass: u32,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> bool {
    let mut hit = 0;
    if pass != 0 {
        hit = unsafe { full_test::<L, T, TAIL>(wr, ov, dv, tr, i, pass, v0, t_min, t_max) }.3 & pass;
    }
    if hit != 0 {
        let first = hit.trailing_zeros();
        let upto = (2u32 << first) - 1;
        if P::CULLS {
            stats.cull_tests(upto.count_ones() as u64);
        }
        stats.triangle_tests_add((pass & upto).count_ones() as u64);
        stats.triangle_hit();
        return true;
    }
    if P::CULLS {
        stats.cull_tests(valid.count_ones() as u64);
    }
    stats.triangle_tests_add(pass.count_ones() as u64);
    false
}

/// One step of [`occluded`]: whether a triangle of `i..i+W` blocks the ray.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn occluded_step<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats, const TAIL: bool>(
    pred: &P,
    tr: &TriangleSoA,
    rd: &P::RayData,
    rv: (&V3<L>, &V3<L>, &WatertightRay),
    i: usize,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> bool {
    let (valid, v0, pass) = unsafe { step_bits::<L, P, TAIL>(pred, tr, rd, (rv.0, rv.1), i) };
    unsafe { occluded_passes::<L, P, T, S, TAIL>(tr, rv, &v0, i, valid, pass, t_min, t_max, stats) }
}

/// Whether a triangle of `i0..i1` blocks the ray (`i0` a multiple of `W`, `i1 <= n`): full
/// steps with unchecked loads, then at most one padded step at the end; stops at the first hit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn occluded_scan<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats>(
    pred: &P,
    tr: &TriangleSoA,
    ray: &Ray,
    i0: usize,
    i1: usize,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> bool {
    let (o, d) = (ray.origin, ray.dir);
    let rd = pred.ray_data(ray);
    let (ov, dv) = unsafe { (splat3::<L>(o), splat3::<L>(d)) };
    let wr = watertight_ray::<T>(o, d);
    let full_end = i0 + (i1 - i0) / L::W * L::W;
    let mut i = i0;
    if P::CULLS {
        let eye = pred.eye_of(o, d, t_max);
        while i < full_end {
            let (j, pass) = unsafe { next_pass_any::<L, P>(pred, tr, &rd, eye, o, d, i, full_end) };
            // Steps `i..j` had no pass: every lane was tested.
            stats.cull_tests((j - i) as u64);
            i = j; // `full_end` when no step passes
            if pass == 0 {
                break;
            }
            let v0 = unsafe { load3::<L, false>(&tr.v0x, &tr.v0y, &tr.v0z, j) };
            let rv = (&ov, &dv, &wr);
            if unsafe { occluded_passes::<L, P, T, S, false>(tr, rv, &v0, j, L::FULL, pass, t_min, t_max, stats) } {
                return true;
            }
            i = j + L::W;
        }
    }
    while i < full_end {
        if unsafe { occluded_step::<L, P, T, S, false>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_max, stats) } {
            return true;
        }
        i += L::W;
    }
    i < i1 && unsafe { occluded_step::<L, P, T, S, true>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_max, stats) }
}

#[inline(always)]
pub(super) unsafe fn occluded<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats>(
    pred: &P,
    tr: &TriangleSoA,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> bool {
    unsafe { occluded_scan::<L, P, T, S>(pred, tr, ray, 0, tr.len(), t_min, t_max, stats) }
}

/// Any-hit answers for a block of rays in chunks of [`super::chunk_of`] triangles, as
/// [`intersect_many`] does for closest hits: every ray still unblocked runs over one chunk
/// before the next. Whether a ray is blocked does not depend on the order the triangles are
/// met in, so each answer is [`occluded`]'s.
#[inline(always)]
pub(super) unsafe fn occluded_many<L: Lanes, P: SimdPredicate, T: TriTest>(
    pred: &P,
    tr: &TriangleSoA,
    rays: &[Ray],
    t_min: f32,
    t_max: &[f32],
    out: &mut [bool],
) {
    out.fill(false);
    let n = tr.len();
    let mut c0 = 0;
    while c0 < n {
        let c1 = (c0 + chunk_of::<T>()).min(n);
        for ((ray, &tm), blocked) in rays.iter().zip(t_max).zip(out.iter_mut()) {
            if !*blocked {
                *blocked = unsafe { occluded_scan::<L, P, T, NoStats>(pred, tr, ray, c0, c1, t_min, tm, &mut NoStats) };
            }
        }
        c0 = c1;
    }
}
