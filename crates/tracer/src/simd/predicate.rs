//! [`SimdPredicate`]: the brute-force culling predicates of [`crate::cull`] in vector form, one
//! implementation per predicate type, giving a pass bit per lane.
//!
//! Hot-kernel rules for this file: `bits` is `#[inline(always)]`, allocates nothing and has no
//! `dyn`, `Result`, logging or locking. Each implementation repeats its scalar predicate's
//! operations in the same order on the same per-ray data ([`Predicate::ray_data`]), so every lane
//! makes the scalar decision (tests/simd.rs). The `fma` kernel's lanes ([`Lanes::FMA`]) take the
//! same formulas with fused multiply-adds instead (its decisions may differ from the scalar ones
//! for a vertex within a rounding of the threshold); the acos form has no such variant: the
//! `fma` kernel runs the acos cells with the cosine form's predicate (`crate::prepared`).
//! [`DistanceEye`] (the `eye` kernel) is the exception: its `eye_bits` evaluate the shared-point
//! form of [`crate::cull::EyeTable`] (as [`crate::cull::eye_pass`] does for one triangle), which no
//! scalar kernel runs; its `bits` are [`DistanceCull`]'s `fma` form.

use super::lanes::{Lanes, V3, cross, cross_fma, dot, dot_fma, load1, load3, splat3, sub3};
use crate::cull::{ACOS_COEFFS, AngleAcos, AngleCosine, DistanceCull, DistanceEye, NoCull, Predicate, SphereCull};
use crate::triangle::TriangleSoA;
use glam::Vec3;

/// A brute-force pre-test in vector form. Implemented for the scalar kernel's predicate types,
/// with the same per-ray data ([`Predicate::ray_data`]) and the same decisions.
pub trait SimdPredicate: Predicate {
    /// Whether the per-triangle arrays hold at least `n` triangles.
    fn covers(&self, n: usize) -> bool;
    /// Pass bits of triangles `i..i+W` (lanes past the end may be set: the caller masks them).
    /// `v0` holds their first vertices, `ov` and `dv` the ray's origin and direction. `TAIL`
    /// says the step may reach past the last triangle (its loads are then padded).
    ///
    /// # Safety
    /// Call only from an [`Isa`](super::Isa) entry point for `L`, with `i + W <= tris.len()` unless `TAIL`,
    /// on a predicate that [`covers`](SimdPredicate::covers) the triangles.
    unsafe fn bits<L: Lanes, const TAIL: bool>(
        &self,
        rd: &Self::RayData,
        ov: &V3<L>,
        dv: &V3<L>,
        v0: &V3<L>,
        tris: &TriangleSoA,
        i: usize,
    ) -> u32;

    /// Which of the predicate's shared-point tables ([`SimdPredicate::eye_bits`]) the ray from
    /// `origin` along `dir` with segment end `t_end` takes, if any; only [`DistanceEye`] has them.
    /// Asked once per scan of a ray, never per step.
    #[inline(always)]
    fn eye_of(&self, origin: Vec3, dir: Vec3, t_end: f32) -> Option<usize> {
        let _ = (origin, dir, t_end);
        None
    }

    /// The ray's vector for [`SimdPredicate::eye_bits`] (its unit direction), splatted by the
    /// caller once per run of steps.
    #[inline(always)]
    fn eye_dir(&self, rd: &Self::RayData) -> Vec3 {
        let _ = rd;
        Vec3::ZERO
    }

    /// Pass bits of full step `i..i+W` in the shared-point form of table `table`, for a ray that
    /// [`eye_of`](SimdPredicate::eye_of) gave it, with unit direction `du` (splatted).
    ///
    /// # Safety
    /// As [`SimdPredicate::bits`] with `TAIL = false`; `table` from `eye_of`.
    #[inline(always)]
    unsafe fn eye_bits<L: Lanes>(&self, table: usize, du: &V3<L>, i: usize) -> u32 {
        let _ = (table, du, i);
        0
    }
}

impl SimdPredicate for NoCull {
    fn covers(&self, _: usize) -> bool {
        true
    }
    #[inline(always)]
    unsafe fn bits<L: Lanes, const TAIL: bool>(
        &self,
        _: &(),
        _: &V3<L>,
        _: &V3<L>,
        _: &V3<L>,
        _: &TriangleSoA,
        _: usize,
    ) -> u32 {
        L::FULL
    }
}

impl SimdPredicate for AngleAcos {
    fn covers(&self, _: usize) -> bool {
        true
    }
    /// `cull::angle_acos_pass` lane by lane: the same length, division, clamp and
    /// [`crate::cull::acos`] polynomial, and `to_degrees`'s multiplication.
    #[inline(always)]
    unsafe fn bits<L: Lanes, const TAIL: bool>(
        &self,
        rd: &(Vec3, Vec3),
        ov: &V3<L>,
        _: &V3<L>,
        v0: &V3<L>,
        _: &TriangleSoA,
        _: usize,
    ) -> u32 {
        unsafe {
            let a = sub3(v0, ov);
            let la = L::sqrt(dot(&a, &a));
            let zero = L::zero();
            let du = splat3::<L>(rd.1);
            let x = L::div(dot(&du, &a), la);
            // f32::clamp(-1, 1): a NaN stays NaN.
            let (lo, hi) = (L::splat(-1.0), L::splat(1.0));
            let x = L::select(L::lt(x, lo), lo, L::select(L::gt(x, hi), hi, x));
            let ax = L::abs(x);
            let c = &ACOS_COEFFS;
            let mut p = L::splat(c[7]);
            for &ck in c[..7].iter().rev() {
                p = L::add(L::mul(p, ax), L::splat(ck));
            }
            let r = L::mul(L::sqrt(L::sub(L::splat(1.0), ax)), p);
            let acos = L::select(L::lt(x, zero), L::sub(L::splat(std::f32::consts::PI), r), r);
            // f32::to_degrees: one multiplication by 180 / pi.
            let deg = L::mul(acos, L::splat(1f32.to_degrees()));
            L::bits(L::or(L::eq(la, zero), L::le(deg, L::splat(self.angle_deg))))
        }
    }
}

impl SimdPredicate for AngleCosine {
    fn covers(&self, _: usize) -> bool {
        true
    }
    #[inline(always)]
    unsafe fn bits<L: Lanes, const TAIL: bool>(
        &self,
        rd: &(Vec3, Vec3, f32),
        ov: &V3<L>,
        dv: &V3<L>,
        v0: &V3<L>,
        _: &TriangleSoA,
        _: usize,
    ) -> u32 {
        unsafe {
            let a = sub3(v0, ov);
            let (dt, aa) = if L::FMA { (dot_fma(dv, &a), dot_fma(&a, &a)) } else { (dot(dv, &a), dot(&a, &a)) };
            let rhs = L::mul(L::splat(rd.2), aa);
            let zero = L::zero();
            let dd = L::mul(dt, dt);
            let m = if self.k >= 0.0 {
                L::and(L::ge(dt, zero), L::ge(dd, rhs))
            } else {
                L::or(L::ge(dt, zero), L::le(dd, rhs))
            };
            L::bits(m)
        }
    }
}

impl SimdPredicate for DistanceCull<'_> {
    fn covers(&self, n: usize) -> bool {
        self.reach_sq.len() >= n
    }
    #[inline(always)]
    unsafe fn bits<L: Lanes, const TAIL: bool>(
        &self,
        rd: &(Vec3, Vec3, f32),
        ov: &V3<L>,
        dv: &V3<L>,
        v0: &V3<L>,
        _: &TriangleSoA,
        i: usize,
    ) -> u32 {
        unsafe {
            let a = sub3(v0, ov);
            if L::FMA {
                // |d x a|^2 <= reach^2 |d|^2 as |(d / |d|) x a|^2 <= reach^2: the direction is
                // scaled once per ray (the scaling is loop-invariant), one multiplication less
                // per step.
                let s = L::splat(1.0 / rd.2.sqrt());
                let du = V3::<L> { x: L::mul(dv.x, s), y: L::mul(dv.y, s), z: L::mul(dv.z, s) };
                let c = cross_fma(&du, &a);
                return L::bits(L::le(dot_fma(&c, &c), load1::<L, TAIL>(self.reach_sq, i)));
            }
            let c = cross(dv, &a);
            let lhs = dot(&c, &c);
            let rhs = L::mul(load1::<L, TAIL>(self.reach_sq, i), L::splat(rd.2));
            L::bits(L::le(lhs, rhs))
        }
    }
}

impl SimdPredicate for DistanceEye<'_> {
    fn covers(&self, n: usize) -> bool {
        let full = |t: &crate::cull::EyeTable| [&t.wx, &t.wy, &t.wz, &t.k].iter().all(|a| a.len() >= n);
        self.reach_sq.len() >= n && self.tables.iter().all(|t| t.k.is_empty() || full(t))
    }
    /// Rays no table takes, and the padded last step: [`DistanceCull`]'s form on the same ray
    /// (the eye kernel's lanes are the `fma` kernel's).
    #[inline(always)]
    unsafe fn bits<L: Lanes, const TAIL: bool>(
        &self,
        rd: &(Vec3, Vec3, f32, Vec3),
        ov: &V3<L>,
        dv: &V3<L>,
        v0: &V3<L>,
        tris: &TriangleSoA,
        i: usize,
    ) -> u32 {
        let cross_form = DistanceCull { reach_sq: self.reach_sq };
        unsafe { cross_form.bits::<L, TAIL>(&(rd.0, rd.1, rd.2), ov, dv, v0, tris, i) }
    }
    #[inline(always)]
    fn eye_of(&self, origin: Vec3, dir: Vec3, t_end: f32) -> Option<usize> {
        self.table_of(origin, dir, t_end)
    }
    #[inline(always)]
    fn eye_dir(&self, rd: &(Vec3, Vec3, f32, Vec3)) -> Vec3 {
        rd.3
    }
    /// `(d . w)^2 >= k` lane by lane ([`crate::cull::EyeTable`]): three loads of `w`, one of `k`,
    /// a dot product, a square and a compare.
    #[inline(always)]
    unsafe fn eye_bits<L: Lanes>(&self, table: usize, du: &V3<L>, i: usize) -> u32 {
        unsafe {
            let t = self.tables.get_unchecked(table);
            let w = load3::<L, false>(&t.wx, &t.wy, &t.wz, i);
            let dt = dot_fma(du, &w);
            L::bits(L::ge(L::mul(dt, dt), load1::<L, false>(&t.k, i)))
        }
    }
}

impl SimdPredicate for SphereCull<'_> {
    fn covers(&self, n: usize) -> bool {
        [self.cx, self.cy, self.cz, self.r].iter().all(|a| a.len() >= n)
    }
    #[inline(always)]
    unsafe fn bits<L: Lanes, const TAIL: bool>(
        &self,
        rd: &(Vec3, Vec3, f32, f32),
        ov: &V3<L>,
        dv: &V3<L>,
        _: &V3<L>,
        _: &TriangleSoA,
        i: usize,
    ) -> u32 {
        unsafe {
            let cv = load3::<L, TAIL>(self.cx, self.cy, self.cz, i);
            let rv = load1::<L, TAIL>(self.r, i);
            let a = sub3(&cv, ov);
            let (lhs, da) = if L::FMA {
                let c = cross_fma(dv, &a);
                (dot_fma(&c, &c), dot_fma(dv, &a))
            } else {
                let c = cross(dv, &a);
                (dot(&c, &c), dot(dv, &a))
            };
            let rhs = L::mul(L::mul(rv, rv), L::splat(rd.2));
            let neg_r = L::sub(L::zero(), rv);
            let ahead = L::ge(da, L::mul(neg_r, L::splat(rd.3)));
            L::bits(L::and(L::le(lhs, rhs), ahead))
        }
    }
}
