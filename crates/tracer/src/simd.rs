//! The SIMD brute-force kernel: 8 triangles per step (AVX2) over the structure-of-arrays layout,
//! for every brute-force culling mode and both full tests. The predicate gives a lane mask; the
//! full test (Möller–Trumbore or the watertight one) runs only on steps where some lane passed.
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking per
//! ray. The kernel is chosen once per render ([`crate::render::Kernel`]); AVX2 is detected at run
//! time when the renderer is asked for it (`simd_available`), never per ray.
//!
//! Identical to the scalar kernel, bit for bit: every lane computes the same IEEE operations in the
//! same order as `triangle::intersect_triangle` and the `cull` predicates (glam's scalar `cross`
//! and `dot` orders, no fused multiply-add, exact division), so `u`, `v`, `t` and every predicate
//! decision are the same numbers; lanes that pass are then taken in triangle order with the scalar
//! kernel's strict `t < t_best`, so the same triangle wins, and the counters count the same
//! events. The paper's acos angle form has no vector `acos` here: its lanes call the scalar
//! predicate, which keeps the decisions identical. Tests in `tests/simd.rs` check all of it.

use crate::brute::{MeshAccel, TriHit};
use crate::counters::Stats;
use crate::cull::angle_acos_pass;
use crate::ray::Ray;
use crate::triangle::{MollerTrumbore, TriTest, TriangleSoA, WatertightRay, intersect_watertight};
use glam::Vec3;

/// Whether this CPU runs the SIMD kernel (AVX2).
pub fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The instruction set the SIMD kernel uses here, for manifests.
pub fn simd_isa() -> &'static str {
    if simd_available() { "avx2 (8 lanes)" } else { "none" }
}

/// Which brute-force pre-test the SIMD kernel applies (mirrors the scalar `Predicate` types).
#[derive(Clone, Copy, Debug)]
pub enum SimdPred<'a> {
    None,
    AngleAcos { angle_deg: f32 },
    AngleCosine { k: f32 },
    Distance { reach_sq: &'a [f32] },
    Sphere { cx: &'a [f32], cy: &'a [f32], cz: &'a [f32], r: &'a [f32] },
}

/// Brute force, 8 triangles per step, with full test `T`. Construct only when [`simd_available`]
/// is true.
pub struct SimdBrute<'a, T = MollerTrumbore> {
    pub tris: &'a TriangleSoA,
    pub pred: SimdPred<'a>,
    pub test: T,
}

impl<T: TriTest> MeshAccel for SimdBrute<'_, T> {
    #[inline]
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit> {
        // SAFETY: a SimdBrute is only built after `simd_available()` returned true.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            avx2::intersect(self, ray, t_min, t_max, stats)
        }
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("SimdBrute on a CPU without AVX2")
    }

    #[inline]
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool {
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            avx2::occluded(self, ray, t_min, t_max, stats)
        }
        #[cfg(not(target_arch = "x86_64"))]
        unreachable!("SimdBrute on a CPU without AVX2")
    }
}

// The helpers are `#[inline(always)]` without `#[target_feature]`: they are always inlined into
// the two `#[target_feature(enable = "avx2")]` kernels (`intersect`, `occluded`), where the
// intrinsics then compile with AVX2. With `#[inline]` + `#[target_feature]` each, LLVM kept
// `pred_bits` and `load3_tail` as calls, one per 8-triangle step (76 % and 8 % of a
// `distance-simd` profile under `perf record`).
#[cfg(target_arch = "x86_64")]
#[allow(unused_unsafe)]
mod avx2 {
    use super::*;
    use std::arch::x86_64::*;

    const W: usize = 8;

    struct V3 {
        x: __m256,
        y: __m256,
        z: __m256,
    }

    #[inline(always)]
    unsafe fn splat3(v: Vec3) -> V3 {
        unsafe { V3 { x: _mm256_set1_ps(v.x), y: _mm256_set1_ps(v.y), z: _mm256_set1_ps(v.z) } }
    }

    /// Loads lanes `i..i+8` of three arrays; the caller guarantees `i + 8 <= len`.
    #[inline(always)]
    unsafe fn load3(x: &[f32], y: &[f32], z: &[f32], i: usize) -> V3 {
        unsafe {
            V3 {
                x: _mm256_loadu_ps(x.as_ptr().add(i)),
                y: _mm256_loadu_ps(y.as_ptr().add(i)),
                z: _mm256_loadu_ps(z.as_ptr().add(i)),
            }
        }
    }

    /// Lanes `i..i+8`, the missing tail lanes filled with 0 (a degenerate triangle).
    #[inline(always)]
    unsafe fn load3_tail(x: &[f32], y: &[f32], z: &[f32], i: usize) -> V3 {
        let n = x.len();
        if i + W <= n {
            return unsafe { load3(x, y, z, i) };
        }
        let (mut bx, mut by, mut bz) = ([0f32; W], [0f32; W], [0f32; W]);
        bx[..n - i].copy_from_slice(&x[i..]);
        by[..n - i].copy_from_slice(&y[i..]);
        bz[..n - i].copy_from_slice(&z[i..]);
        unsafe {
            V3 { x: _mm256_loadu_ps(bx.as_ptr()), y: _mm256_loadu_ps(by.as_ptr()), z: _mm256_loadu_ps(bz.as_ptr()) }
        }
    }

    #[inline(always)]
    unsafe fn load1_tail(x: &[f32], i: usize) -> __m256 {
        if i + W <= x.len() {
            return unsafe { _mm256_loadu_ps(x.as_ptr().add(i)) };
        }
        let mut b = [0f32; W];
        b[..x.len() - i].copy_from_slice(&x[i..]);
        unsafe { _mm256_loadu_ps(b.as_ptr()) }
    }

    /// `a - b` per component (same as glam's `Vec3 - Vec3`).
    #[inline(always)]
    unsafe fn sub3(a: &V3, b: &V3) -> V3 {
        unsafe { V3 { x: _mm256_sub_ps(a.x, b.x), y: _mm256_sub_ps(a.y, b.y), z: _mm256_sub_ps(a.z, b.z) } }
    }

    /// glam's `cross`: `(a.y b.z - b.y a.z, a.z b.x - b.z a.x, a.x b.y - b.x a.y)`.
    #[inline(always)]
    unsafe fn cross(a: &V3, b: &V3) -> V3 {
        unsafe {
            V3 {
                x: _mm256_sub_ps(_mm256_mul_ps(a.y, b.z), _mm256_mul_ps(b.y, a.z)),
                y: _mm256_sub_ps(_mm256_mul_ps(a.z, b.x), _mm256_mul_ps(b.z, a.x)),
                z: _mm256_sub_ps(_mm256_mul_ps(a.x, b.y), _mm256_mul_ps(b.x, a.y)),
            }
        }
    }

    /// glam's `dot`: `(a.x b.x + a.y b.y) + a.z b.z`.
    #[inline(always)]
    unsafe fn dot(a: &V3, b: &V3) -> __m256 {
        unsafe {
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a.x, b.x), _mm256_mul_ps(a.y, b.y)), _mm256_mul_ps(a.z, b.z))
        }
    }

    /// Mask of lanes below `n - i` (1 bit per lane).
    #[inline(always)]
    fn valid_bits(n: usize, i: usize) -> u32 {
        if i + W <= n { 0xFF } else { (1u32 << (n - i)) - 1 }
    }

    #[inline(always)]
    unsafe fn bits(m: __m256) -> u32 {
        unsafe { _mm256_movemask_ps(m) as u32 }
    }

    /// The predicate's pass mask for lanes `i..i+8` (bit per lane), before the valid-lane mask.
    #[inline(always)]
    unsafe fn pred_bits<T>(k: &SimdBrute<'_, T>, o: Vec3, d: Vec3, ov: &V3, dv: &V3, v0: &V3, i: usize) -> u32 {
        unsafe {
            match k.pred {
                SimdPred::None => 0xFF,
                SimdPred::AngleAcos { angle_deg } => {
                    let n = k.tris.len();
                    let dn = d.normalize();
                    let mut m = 0u32;
                    for l in 0..W.min(n - i) {
                        if angle_acos_pass(o, dn, k.tris.v0(i + l), angle_deg) {
                            m |= 1 << l;
                        }
                    }
                    m
                }
                SimdPred::AngleCosine { k: kc } => {
                    let a = sub3(v0, ov);
                    let dt = dot(dv, &a);
                    let k2dd = _mm256_set1_ps(kc * kc * d.length_squared());
                    let rhs = _mm256_mul_ps(k2dd, dot(&a, &a));
                    let zero = _mm256_setzero_ps();
                    let dd = _mm256_mul_ps(dt, dt);
                    let m = if kc >= 0.0 {
                        _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(dt, zero), _mm256_cmp_ps::<_CMP_GE_OQ>(dd, rhs))
                    } else {
                        _mm256_or_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(dt, zero), _mm256_cmp_ps::<_CMP_LE_OQ>(dd, rhs))
                    };
                    bits(m)
                }
                SimdPred::Distance { reach_sq } => {
                    let a = sub3(v0, ov);
                    let c = cross(dv, &a);
                    let lhs = dot(&c, &c);
                    let rhs = _mm256_mul_ps(load1_tail(reach_sq, i), _mm256_set1_ps(d.length_squared()));
                    bits(_mm256_cmp_ps::<_CMP_LE_OQ>(lhs, rhs))
                }
                SimdPred::Sphere { cx, cy, cz, r } => {
                    let cv = load3_tail(cx, cy, cz, i);
                    let rv = load1_tail(r, i);
                    let a = sub3(&cv, ov);
                    let c = cross(dv, &a);
                    let lhs = dot(&c, &c);
                    let dd = d.length_squared();
                    let rhs = _mm256_mul_ps(_mm256_mul_ps(rv, rv), _mm256_set1_ps(dd));
                    let neg_r = _mm256_sub_ps(_mm256_setzero_ps(), rv);
                    let ahead =
                        _mm256_cmp_ps::<_CMP_GE_OQ>(dot(dv, &a), _mm256_mul_ps(neg_r, _mm256_set1_ps(dd.sqrt())));
                    bits(_mm256_and_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(lhs, rhs), ahead))
                }
            }
        }
    }

    /// Möller–Trumbore on 8 lanes: `(u, v, t, hit bits)` with `t_min < t < t_max`.
    #[inline(always)]
    unsafe fn mt(ov: &V3, dv: &V3, v0: &V3, e1: &V3, e2: &V3, t_min: f32, t_max: f32) -> (__m256, __m256, __m256, u32) {
        unsafe {
            let p = cross(dv, e2);
            let det = dot(e1, &p);
            let inv = _mm256_div_ps(_mm256_set1_ps(1.0), det);
            let s = sub3(ov, v0);
            let u = _mm256_mul_ps(dot(&s, &p), inv);
            let q = cross(&s, e1);
            let v = _mm256_mul_ps(dot(dv, &q), inv);
            let t = _mm256_mul_ps(dot(e2, &q), inv);
            let zero = _mm256_setzero_ps();
            let one = _mm256_set1_ps(1.0);
            let mut m = _mm256_cmp_ps::<_CMP_NEQ_OQ>(det, zero);
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_GE_OQ>(u, zero));
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_LE_OQ>(u, one));
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_GE_OQ>(v, zero));
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_LE_OQ>(_mm256_add_ps(u, v), one));
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_GT_OQ>(t, _mm256_set1_ps(t_min)));
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_LT_OQ>(t, _mm256_set1_ps(t_max)));
            (u, v, t, bits(m))
        }
    }

    /// The watertight test on 8 lanes, in the same operations and order as
    /// `triangle::intersect_watertight`: `(u, v, t, hit bits)` with `t_min < t < t_max`. Lanes of
    /// `pass` with an edge function of exactly 0 (the scalar test's double-precision fallback) are
    /// redone by the scalar test, so every lane equals it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn woop(
        wr: &WatertightRay,
        tr: &TriangleSoA,
        i: usize,
        pass: u32,
        v0: &V3,
        t_min: f32,
        t_max: f32,
    ) -> (__m256, __m256, __m256, u32) {
        unsafe {
            let ov = splat3(wr.origin);
            let v1 = load3_tail(&tr.v1[0], &tr.v1[1], &tr.v1[2], i);
            let v2 = load3_tail(&tr.v2[0], &tr.v2[1], &tr.v2[2], i);
            let (a, b, c) = (sub3(v0, &ov), sub3(&v1, &ov), sub3(&v2, &ov));
            let comp = |v: &V3, k: usize| match k {
                0 => v.x,
                1 => v.y,
                _ => v.z,
            };
            let [kx, ky, kz] = wr.k;
            let (sx, sy, sz) = (_mm256_set1_ps(wr.shear[0]), _mm256_set1_ps(wr.shear[1]), _mm256_set1_ps(wr.shear[2]));
            let shear = |v: &V3, k: usize, s: __m256| _mm256_sub_ps(comp(v, k), _mm256_mul_ps(s, comp(v, kz)));
            let (ax, ay) = (shear(&a, kx, sx), shear(&a, ky, sy));
            let (bx, by) = (shear(&b, kx, sx), shear(&b, ky, sy));
            let (cx, cy) = (shear(&c, kx, sx), shear(&c, ky, sy));
            let u = _mm256_sub_ps(_mm256_mul_ps(cx, by), _mm256_mul_ps(cy, bx));
            let v = _mm256_sub_ps(_mm256_mul_ps(ax, cy), _mm256_mul_ps(ay, cx));
            let w = _mm256_sub_ps(_mm256_mul_ps(bx, ay), _mm256_mul_ps(by, ax));
            let zero = _mm256_setzero_ps();
            let any_zero = _mm256_or_ps(
                _mm256_or_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(u, zero), _mm256_cmp_ps::<_CMP_EQ_OQ>(v, zero)),
                _mm256_cmp_ps::<_CMP_EQ_OQ>(w, zero),
            );
            let neg = _mm256_or_ps(
                _mm256_or_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(u, zero), _mm256_cmp_ps::<_CMP_LT_OQ>(v, zero)),
                _mm256_cmp_ps::<_CMP_LT_OQ>(w, zero),
            );
            let pos = _mm256_or_ps(
                _mm256_or_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(u, zero), _mm256_cmp_ps::<_CMP_GT_OQ>(v, zero)),
                _mm256_cmp_ps::<_CMP_GT_OQ>(w, zero),
            );
            let det = _mm256_add_ps(_mm256_add_ps(u, v), w);
            let (az, bz, cz) =
                (_mm256_mul_ps(sz, comp(&a, kz)), _mm256_mul_ps(sz, comp(&b, kz)), _mm256_mul_ps(sz, comp(&c, kz)));
            let t_scaled =
                _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(u, az), _mm256_mul_ps(v, bz)), _mm256_mul_ps(w, cz));
            let inv = _mm256_div_ps(_mm256_set1_ps(1.0), det);
            let t = _mm256_mul_ps(t_scaled, inv);
            let (bu, bv) = (_mm256_mul_ps(v, inv), _mm256_mul_ps(w, inv));
            let mut m = _mm256_andnot_ps(_mm256_and_ps(neg, pos), _mm256_cmp_ps::<_CMP_NEQ_OQ>(det, zero));
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_GT_OQ>(t, _mm256_set1_ps(t_min)));
            m = _mm256_and_ps(m, _mm256_cmp_ps::<_CMP_LT_OQ>(t, _mm256_set1_ps(t_max)));
            let mut hit = bits(m);
            let mut redo = bits(any_zero) & pass;
            if redo == 0 {
                return (bu, bv, t, hit);
            }
            let (mut ua, mut va, mut ta) = ([0f32; W], [0f32; W], [0f32; W]);
            _mm256_storeu_ps(ua.as_mut_ptr(), bu);
            _mm256_storeu_ps(va.as_mut_ptr(), bv);
            _mm256_storeu_ps(ta.as_mut_ptr(), t);
            while redo != 0 {
                let l = redo.trailing_zeros() as usize;
                redo &= redo - 1;
                let j = i + l;
                let p0 = Vec3::new(tr.v0x[j], tr.v0y[j], tr.v0z[j]);
                let p1 = Vec3::new(tr.v1[0][j], tr.v1[1][j], tr.v1[2][j]);
                let p2 = Vec3::new(tr.v2[0][j], tr.v2[1][j], tr.v2[2][j]);
                match intersect_watertight(wr, p0, p1, p2, t_min, t_max) {
                    Some((tt, uu, vv)) => {
                        hit |= 1 << l;
                        (ta[l], ua[l], va[l]) = (tt, uu, vv);
                    }
                    None => hit &= !(1 << l),
                }
            }
            (_mm256_loadu_ps(ua.as_ptr()), _mm256_loadu_ps(va.as_ptr()), _mm256_loadu_ps(ta.as_ptr()), hit)
        }
    }

    /// The watertight test's per-ray set-up, computed only when `T` is that test (for
    /// Möller–Trumbore the value is never read, and the branch folds away at compile time).
    #[inline(always)]
    fn watertight_ray<T: TriTest>(o: Vec3, d: Vec3) -> WatertightRay {
        if T::WATERTIGHT {
            WatertightRay::new(o, d)
        } else {
            WatertightRay { origin: o, k: [0, 1, 2], shear: [0.0; 3] }
        }
    }

    /// The full test `T` on lanes `i..i+8` (chosen at compile time: `T::WATERTIGHT` is a const).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn full_test<T: TriTest>(
        wr: &WatertightRay,
        ov: &V3,
        dv: &V3,
        tr: &TriangleSoA,
        i: usize,
        pass: u32,
        v0: &V3,
        t_min: f32,
        t_max: f32,
    ) -> (__m256, __m256, __m256, u32) {
        unsafe {
            if T::WATERTIGHT {
                woop(wr, tr, i, pass, v0, t_min, t_max)
            } else {
                let e1 = load3_tail(&tr.e1x, &tr.e1y, &tr.e1z, i);
                let e2 = load3_tail(&tr.e2x, &tr.e2y, &tr.e2z, i);
                mt(ov, dv, v0, &e1, &e2, t_min, t_max)
            }
        }
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn intersect<T: TriTest, S: Stats>(
        k: &SimdBrute<'_, T>,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        stats: &mut S,
    ) -> Option<TriHit> {
        let tr = k.tris;
        let n = tr.len();
        let (o, d) = (ray.origin, ray.dir);
        let (ov, dv) = unsafe { (splat3(o), splat3(d)) };
        let wr = watertight_ray::<T>(o, d);
        let mut best: Option<TriHit> = None;
        let mut t_best = t_max;
        let mut i = 0;
        while i < n {
            let valid = valid_bits(n, i);
            let v0 = unsafe { load3_tail(&tr.v0x, &tr.v0y, &tr.v0z, i) };
            let pass = unsafe { pred_bits(k, o, d, &ov, &dv, &v0, i) } & valid;
            if pass != 0 {
                stats.triangle_tests_add(pass.count_ones() as u64);
                let (u, v, t, hit) = unsafe { full_test::<T>(&wr, &ov, &dv, tr, i, pass, &v0, t_min, t_best) };
                let mut m = hit & pass;
                if m != 0 {
                    let (mut ua, mut va, mut ta) = ([0f32; W], [0f32; W], [0f32; W]);
                    unsafe {
                        _mm256_storeu_ps(ua.as_mut_ptr(), u);
                        _mm256_storeu_ps(va.as_mut_ptr(), v);
                        _mm256_storeu_ps(ta.as_mut_ptr(), t);
                    }
                    // In triangle order with the scalar kernel's strict `<`.
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        if ta[l] < t_best {
                            stats.triangle_hit();
                            t_best = ta[l];
                            best = Some((ta[l], ua[l], va[l], (i + l) as u32));
                        }
                    }
                }
            }
            i += W;
        }
        if !matches!(k.pred, SimdPred::None) {
            stats.cull_tests(n as u64);
        }
        best
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn occluded<T: TriTest, S: Stats>(
        k: &SimdBrute<'_, T>,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        stats: &mut S,
    ) -> bool {
        let tr = k.tris;
        let n = tr.len();
        let (o, d) = (ray.origin, ray.dir);
        let (ov, dv) = unsafe { (splat3(o), splat3(d)) };
        let culls = !matches!(k.pred, SimdPred::None);
        let wr = watertight_ray::<T>(o, d);
        let mut i = 0;
        while i < n {
            let valid = valid_bits(n, i);
            let v0 = unsafe { load3_tail(&tr.v0x, &tr.v0y, &tr.v0z, i) };
            let pass = unsafe { pred_bits(k, o, d, &ov, &dv, &v0, i) } & valid;
            let mut hit = 0;
            if pass != 0 {
                hit = unsafe { full_test::<T>(&wr, &ov, &dv, tr, i, pass, &v0, t_min, t_max) }.3 & pass;
            }
            if hit != 0 {
                // The scalar kernel stops at the first hit: count what it would have counted.
                let first = hit.trailing_zeros();
                let upto = (2u32 << first) - 1;
                if culls {
                    stats.cull_tests(upto.count_ones() as u64);
                }
                stats.triangle_tests_add((pass & upto).count_ones() as u64);
                stats.triangle_hit();
                return true;
            }
            if culls {
                stats.cull_tests(valid.count_ones() as u64);
            }
            stats.triangle_tests_add(pass.count_ones() as u64);
            i += W;
        }
        false
    }
}
