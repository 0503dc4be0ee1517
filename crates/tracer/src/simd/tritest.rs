//! The full ray/triangle tests on lanes: Möller–Trumbore, the watertight test (Woop, Benthin and
//! Wald 2013) and the plane-then-edges test, and [`full_test`], which picks one at compile time
//! from `T::WATERTIGHT` and `T::GEOMETRIC`.
//!
//! Hot-kernel rules for this file: `#[inline(always)]`, no allocation (lane buffers are on the
//! stack), no `dyn`, `Result`, logging or locking. Each test repeats `crate::triangle`'s scalar
//! operations in the same order; an early out may only skip work whose lanes are masked off, and
//! the watertight lanes the scalar test decides in double precision are redone by it.

use super::lanes::{Lanes, V3, cross, cross_fma, dot, dot_fma, load3, sub3};
use crate::triangle::{BLOCK, MtBlock, TriTest, TriangleSoA, WatertightRay, intersect_watertight};
use glam::Vec3;

/// Möller–Trumbore on `W` lanes: `(u, v, t, hit bits)` with `t_min < t < t_max`.
#[inline(always)]
unsafe fn mt<L: Lanes>(
    ov: &V3<L>,
    dv: &V3<L>,
    v0: &V3<L>,
    e1: &V3<L>,
    e2: &V3<L>,
    t_min: f32,
    t_max: f32,
) -> (L::F, L::F, L::F, u32) {
    unsafe {
        let p = cross(dv, e2);
        let det = dot(e1, &p);
        let inv = L::div(L::splat(1.0), det);
        let s = sub3(ov, v0);
        let u = L::mul(dot(&s, &p), inv);
        let zero = L::zero();
        let one = L::splat(1.0);
        let mut m = L::ne(det, zero);
        m = L::and(m, L::ge(u, zero));
        m = L::and(m, L::le(u, one));
        // Early out: when no lane's `u` is in range, no lane can hit, and the second half of the
        // test (`q`, `v`, `t`) is skipped. Only work whose result would be masked off is skipped,
        // so the decisions stay the scalar ones. Measured on the anchors' workload (640x480,
        // spheres of 3,966 and 11,002 triangles, AVX-512, 2 threads): `none-simd` from 2.38 and
        // 2.43 to 2.90 and 3.33 G tests/s. (On the criterion workload, rays at random points
        // inside a sphere, AVX-512 gained nothing measurable.)
        if L::bits(m) == 0 {
            return (zero, zero, zero, 0);
        }
        let q = cross(&s, e1);
        let v = L::mul(dot(dv, &q), inv);
        let t = L::mul(dot(e2, &q), inv);
        m = L::and(m, L::ge(v, zero));
        m = L::and(m, L::le(L::add(u, v), one));
        m = L::and(m, L::gt(t, L::splat(t_min)));
        m = L::and(m, L::lt(t, L::splat(t_max)));
        (u, v, t, L::bits(m))
    }
}

/// Möller–Trumbore on the lanes of a BVH leaf block ([`MtBlock`]; `L` has [`BLOCK`] lanes): the
/// scalar test's operations on the block's records, as [`mt`] on the brute-force chunks.
/// `(u, v, t, hit bits)` with `t_min < t < t_max`; lanes past the leaf's end are the caller's to
/// mask off.
#[inline(always)]
pub(crate) unsafe fn mt_block<L: Lanes>(
    ov: &V3<L>,
    dv: &V3<L>,
    b: &MtBlock,
    t_min: f32,
    t_max: f32,
) -> (L::F, L::F, L::F, u32) {
    debug_assert_eq!(L::W, BLOCK);
    unsafe {
        let ld = |a: &[[f32; BLOCK]; 3]| V3::<L> {
            x: L::load(a[0].as_ptr()),
            y: L::load(a[1].as_ptr()),
            z: L::load(a[2].as_ptr()),
        };
        mt(ov, dv, &ld(&b.v0), &ld(&b.e1), &ld(&b.e2), t_min, t_max)
    }
}

/// Möller–Trumbore for the `fma` kernel ([`Lanes::FMA`]): fused multiply-adds and no division
/// until a lane hits. `u`, `v` and `t` are compared unnormalised, against `|det|` (with `det`'s
/// sign moved onto them): `u >= 0`, `v >= 0`, `u + v <= |det|`, `t_min |det| < t < t_max |det|`;
/// the hit lanes are then divided by `|det|`. The same test as [`mt`] in exact arithmetic; its
/// roundings differ, so a ray through an edge or a vertex can go to the neighbouring triangle.
#[inline(always)]
unsafe fn mt_fma<L: Lanes>(
    ov: &V3<L>,
    dv: &V3<L>,
    v0: &V3<L>,
    e1: &V3<L>,
    e2: &V3<L>,
    t_min: f32,
    t_max: f32,
) -> (L::F, L::F, L::F, u32) {
    unsafe {
        let p = cross_fma(dv, e2);
        let det = dot_fma(e1, &p);
        let ad = L::abs(det);
        let s = sub3(ov, v0);
        let u = L::flip_sign(dot_fma(&s, &p), det);
        let zero = L::zero();
        let mut m = L::gt(ad, zero);
        m = L::and(m, L::ge(u, zero));
        m = L::and(m, L::le(u, ad));
        // Early out as in `mt` (no lane's `u` in range: none can hit).
        if L::bits(m) == 0 {
            return (zero, zero, zero, 0);
        }
        let q = cross_fma(&s, e1);
        let v = L::flip_sign(dot_fma(dv, &q), det);
        let t = L::flip_sign(dot_fma(e2, &q), det);
        m = L::and(m, L::ge(v, zero));
        m = L::and(m, L::le(L::add(u, v), ad));
        m = L::and(m, L::gt(t, L::mul(L::splat(t_min), ad)));
        m = L::and(m, L::lt(t, L::mul(L::splat(t_max), ad)));
        let bits = L::bits(m);
        if bits == 0 {
            return (zero, zero, zero, 0);
        }
        let inv = L::div(L::splat(1.0), ad);
        (L::mul(u, inv), L::mul(v, inv), L::mul(t, inv), bits)
    }
}

/// The watertight test on `W` lanes, in the same operations and order as
/// `triangle::intersect_watertight`: `(u, v, t, hit bits)` with `t_min < t < t_max`. Lanes of
/// `pass` with an edge function of exactly 0 (the scalar test's double-precision fallback) are
/// redone by the scalar test, so every lane equals it. `ov` is `wr.origin` in every lane.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn woop<L: Lanes, const TAIL: bool>(
    wr: &WatertightRay,
    ov: &V3<L>,
    tr: &TriangleSoA,
    i: usize,
    pass: u32,
    v0: &V3<L>,
    t_min: f32,
    t_max: f32,
) -> (L::F, L::F, L::F, u32) {
    unsafe {
        let v1 = load3::<L, TAIL>(&tr.v1[0], &tr.v1[1], &tr.v1[2], i);
        let v2 = load3::<L, TAIL>(&tr.v2[0], &tr.v2[1], &tr.v2[2], i);
        let (a, b, c) = (sub3(v0, ov), sub3(&v1, ov), sub3(&v2, ov));
        let comp = |v: &V3<L>, k: usize| match k {
            0 => v.x,
            1 => v.y,
            _ => v.z,
        };
        let [kx, ky, kz] = wr.k;
        let (sx, sy, sz) = (L::splat(wr.shear[0]), L::splat(wr.shear[1]), L::splat(wr.shear[2]));
        let shear = |v: &V3<L>, k: usize, s: L::F| L::sub(comp(v, k), L::mul(s, comp(v, kz)));
        let (ax, ay) = (shear(&a, kx, sx), shear(&a, ky, sy));
        let (bx, by) = (shear(&b, kx, sx), shear(&b, ky, sy));
        let (cx, cy) = (shear(&c, kx, sx), shear(&c, ky, sy));
        let u = L::sub(L::mul(cx, by), L::mul(cy, bx));
        let v = L::sub(L::mul(ax, cy), L::mul(ay, cx));
        let w = L::sub(L::mul(bx, ay), L::mul(by, ax));
        let zero = L::zero();
        let any_zero = L::or(L::or(L::eq(u, zero), L::eq(v, zero)), L::eq(w, zero));
        let neg = L::or(L::or(L::lt(u, zero), L::lt(v, zero)), L::lt(w, zero));
        let pos = L::or(L::or(L::gt(u, zero), L::gt(v, zero)), L::gt(w, zero));
        let det = L::add(L::add(u, v), w);
        let (az, bz, cz) = (L::mul(sz, comp(&a, kz)), L::mul(sz, comp(&b, kz)), L::mul(sz, comp(&c, kz)));
        let t_scaled = L::add(L::add(L::mul(u, az), L::mul(v, bz)), L::mul(w, cz));
        let inv = L::div(L::splat(1.0), det);
        let t = L::mul(t_scaled, inv);
        let (bu, bv) = (L::mul(v, inv), L::mul(w, inv));
        let mut m = L::andnot(L::and(neg, pos), L::ne(det, zero));
        m = L::and(m, L::gt(t, L::splat(t_min)));
        m = L::and(m, L::lt(t, L::splat(t_max)));
        let mut hit = L::bits(m);
        let mut redo = L::bits(any_zero) & pass;
        if redo == 0 {
            return (bu, bv, t, hit);
        }
        let (mut ua, mut va, mut ta) = ([0f32; 16], [0f32; 16], [0f32; 16]);
        L::store(ua.as_mut_ptr(), bu);
        L::store(va.as_mut_ptr(), bv);
        L::store(ta.as_mut_ptr(), t);
        while redo != 0 {
            let l = redo.trailing_zeros() as usize;
            redo &= redo - 1;
            let j = i + l;
            match intersect_watertight(wr, tr.v0(j), tr.v1(j), tr.v2(j), t_min, t_max) {
                Some((tt, uu, vv)) => {
                    hit |= 1 << l;
                    (ta[l], ua[l], va[l]) = (tt, uu, vv);
                }
                None => hit &= !(1 << l),
            }
        }
        (L::load(ua.as_ptr()), L::load(va.as_ptr()), L::load(ta.as_ptr()), hit)
    }
}

/// The plane-then-edges test on `W` lanes, in the operations and order of
/// `triangle::intersect_geometric`: `(u, v, t, hit bits)` with `t_min < t < t_max`.
#[inline(always)]
unsafe fn geometric<L: Lanes, const TAIL: bool>(
    ov: &V3<L>,
    dv: &V3<L>,
    tr: &TriangleSoA,
    i: usize,
    v0: &V3<L>,
    t_min: f32,
    t_max: f32,
) -> (L::F, L::F, L::F, u32) {
    unsafe {
        let n = load3::<L, TAIL>(&tr.nrm[0], &tr.nrm[1], &tr.nrm[2], i);
        let zero = L::zero();
        let denom = dot(&n, dv);
        let t = L::div(dot(&n, &sub3(v0, ov)), denom);
        let mut m = L::ne(denom, zero);
        m = L::and(m, L::gt(t, L::splat(t_min)));
        m = L::and(m, L::lt(t, L::splat(t_max)));
        // Early out as in `mt`: no lane meets the plane in range, so none can hit.
        if L::bits(m) == 0 {
            return (zero, zero, zero, 0);
        }
        let p = V3::<L> {
            x: L::add(ov.x, L::mul(dv.x, t)),
            y: L::add(ov.y, L::mul(dv.y, t)),
            z: L::add(ov.z, L::mul(dv.z, t)),
        };
        let v1 = load3::<L, TAIL>(&tr.v1[0], &tr.v1[1], &tr.v1[2], i);
        let v2 = load3::<L, TAIL>(&tr.v2[0], &tr.v2[1], &tr.v2[2], i);
        let e1 = load3::<L, TAIL>(&tr.e1x, &tr.e1y, &tr.e1z, i);
        let w2 = dot(&n, &cross(&e1, &sub3(&p, v0)));
        let w0 = dot(&n, &cross(&sub3(&v2, &v1), &sub3(&p, &v1)));
        let w1 = dot(&n, &cross(&sub3(v0, &v2), &sub3(&p, &v2)));
        m = L::and(m, L::ge(w0, zero));
        m = L::and(m, L::ge(w1, zero));
        m = L::and(m, L::ge(w2, zero));
        let nn = dot(&n, &n);
        (L::div(w1, nn), L::div(w2, nn), t, L::bits(m))
    }
}

/// The watertight test's per-ray set-up, computed only when `T` is that test (for
/// Möller–Trumbore the value is never read, and the branch folds away at compile time).
#[inline(always)]
pub(super) fn watertight_ray<T: TriTest>(o: Vec3, d: Vec3) -> WatertightRay {
    if T::WATERTIGHT { WatertightRay::new(o, d) } else { WatertightRay { origin: o, k: [0, 1, 2], shear: [0.0; 3] } }
}

/// The full test `T` on lanes `i..i+W` (chosen at compile time: `T::WATERTIGHT` is a const).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn full_test<L: Lanes, T: TriTest, const TAIL: bool>(
    wr: &WatertightRay,
    ov: &V3<L>,
    dv: &V3<L>,
    tr: &TriangleSoA,
    i: usize,
    pass: u32,
    v0: &V3<L>,
    t_min: f32,
    t_max: f32,
) -> (L::F, L::F, L::F, u32) {
    unsafe {
        if T::WATERTIGHT {
            woop::<L, TAIL>(wr, ov, tr, i, pass, v0, t_min, t_max)
        } else if T::GEOMETRIC {
            geometric::<L, TAIL>(ov, dv, tr, i, v0, t_min, t_max)
        } else {
            let e1 = load3::<L, TAIL>(&tr.e1x, &tr.e1y, &tr.e1z, i);
            let e2 = load3::<L, TAIL>(&tr.e2x, &tr.e2y, &tr.e2z, i);
            if L::FMA {
                mt_fma::<L>(ov, dv, v0, &e1, &e2, t_min, t_max)
            } else {
                mt::<L>(ov, dv, v0, &e1, &e2, t_min, t_max)
            }
        }
    }
}
