//! The SIMD brute-force kernel: 8 (AVX2) or 16 (AVX-512) triangles per step over the
//! structure-of-arrays layout, for every brute-force culling mode and both full tests. The
//! predicate gives a lane mask; the full test (Möller–Trumbore or the watertight one) runs only on
//! steps where some lane passed.
//!
//! Hot-kernel rules for this file: no allocation, no `dyn`, no `Result`, no logging or locking per
//! ray. Everything is a type parameter fixed once per render: the predicate `P` (the scalar
//! kernel's own predicate types, which implement [`SimdPredicate`] here), the full test `T`, the
//! instruction set `I` ([`Avx2`] or [`Avx512`], detected at run time by [`best_isa`] when the mesh
//! is prepared) and the statistics sink. The kernel body is written once over the [`Lanes`]
//! operations and compiled twice, inside a `#[target_feature(enable = "avx2")]` and a
//! `#[target_feature(enable = "avx512f")]` entry point.
//!
//! Identical to the scalar kernel, bit for bit, on either instruction set: every lane computes the
//! same IEEE operations in the same order as `triangle::intersect_triangle` and the `cull`
//! predicates (glam's scalar `cross` and `dot` orders, no fused multiply-add, exact division), so
//! `u`, `v`, `t` and every predicate decision are the same numbers; lanes that pass are then taken
//! in triangle order with the scalar kernel's strict `t < t_best`, so the same triangle wins, and
//! the counters count the same events. The paper's acos angle form uses the crate's own
//! [`crate::cull::acos`] polynomial in both kernels, so its lanes compute the scalar numbers too. Tests in `tests/simd.rs`
//! check all of it for both instruction sets.
//!
//! Ray blocking: [`MeshAccel::intersect_many`] (the renderer's primary rays in timed renders) walks
//! the triangles in chunks of [`CHUNK`] and runs every ray of the block over one chunk before the
//! next, so the chunk's arrays stay in L1 while they are reused. Each ray still sees the triangles
//! in index order with its own running `t_best`, so its closest hit is the one-ray kernel's.

use crate::brute::{MeshAccel, TriHit};
use crate::counters::{NoStats, Stats};
use crate::cull::{ACOS_COEFFS, AngleAcos, AngleCosine, DistanceCull, NoCull, Predicate, SphereCull};
use crate::ray::Ray;
use crate::triangle::{MollerTrumbore, TriTest, TriangleSoA, WatertightRay, intersect_watertight};
use glam::Vec3;

/// Triangles per chunk of the blocked kernel: 512 triangles are 18 KiB of Möller–Trumbore data
/// (first vertex and two edges) and 30 KiB with the watertight test's vertices, inside a 48 KiB
/// L1 data cache. A multiple of every lane count.
pub const CHUNK: usize = 512;

/// An instruction set the SIMD kernel is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SimdIsa {
    /// AVX2, 8 lanes.
    Avx2,
    /// AVX-512 (AVX512F), 16 lanes.
    Avx512,
}

impl SimdIsa {
    pub fn name(self) -> &'static str {
        match self {
            SimdIsa::Avx2 => "avx2",
            SimdIsa::Avx512 => "avx512",
        }
    }

    pub fn lanes(self) -> usize {
        match self {
            SimdIsa::Avx2 => 8,
            SimdIsa::Avx512 => 16,
        }
    }

    /// `"auto"` is not an instruction set: callers resolve it with [`best_isa`].
    pub fn parse(s: &str) -> Option<SimdIsa> {
        match s {
            "avx2" => Some(SimdIsa::Avx2),
            "avx512" => Some(SimdIsa::Avx512),
            _ => None,
        }
    }

    /// Whether this CPU runs it (run-time detection).
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            match self {
                SimdIsa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
                SimdIsa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// For manifests: `"avx512 (16 lanes)"`.
    pub fn describe(self) -> String {
        format!("{} ({} lanes)", self.name(), self.lanes())
    }
}

/// The widest instruction set this CPU runs: AVX-512 where it has AVX512F, else AVX2, else none.
pub fn best_isa() -> Option<SimdIsa> {
    [SimdIsa::Avx512, SimdIsa::Avx2].into_iter().find(|i| i.available())
}

/// Whether this CPU runs the SIMD kernel at all (AVX2 at least).
pub fn simd_available() -> bool {
    best_isa().is_some()
}

/// The instruction set the SIMD kernel picks by default here, for manifests.
pub fn simd_isa() -> String {
    best_isa().map_or_else(|| "none".to_string(), SimdIsa::describe)
}

/// Brute force, [`Lanes::W`] triangles per step, with predicate `P`, full test `T` and
/// instruction set `I`. Built by [`SimdBrute::new`], which checks what the kernel's unchecked
/// loads rely on.
pub struct SimdBrute<'a, P, T = MollerTrumbore, I = Avx2> {
    tris: &'a TriangleSoA,
    pred: P,
    _test: T,
    _isa: I,
}

impl<'a, P: SimdPredicate, T, I: Isa> SimdBrute<'a, P, T, I> {
    /// `None` when this CPU lacks `I`. Panics when an array of `pred` or `tris` is shorter than
    /// the triangle count (a programming error: they come from one mesh).
    pub fn new(tris: &'a TriangleSoA, pred: P, test: T, isa: I) -> Option<Self> {
        let n = tris.len();
        let soa = [&tris.v0y, &tris.v0z, &tris.e1x, &tris.e1y, &tris.e1z, &tris.e2x, &tris.e2y, &tris.e2z];
        let ok = soa.iter().all(|a| a.len() == n) && tris.v1.iter().chain(&tris.v2).all(|a| a.len() == n);
        assert!(ok && pred.covers(n), "SimdBrute: arrays shorter than the {n} triangles");
        I::ISA.available().then_some(SimdBrute { tris, pred, _test: test, _isa: isa })
    }
}

impl<P: SimdPredicate, T: TriTest, I: Isa> MeshAccel for SimdBrute<'_, P, T, I> {
    #[inline]
    fn intersect<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> Option<TriHit> {
        // SAFETY: a SimdBrute is only built for an instruction set this CPU has.
        unsafe { I::intersect(self, ray, t_min, t_max, stats) }
    }

    #[inline]
    fn occluded<S: Stats>(&self, ray: &Ray, t_min: f32, t_max: f32, stats: &mut S) -> bool {
        // SAFETY: as above.
        unsafe { I::occluded(self, ray, t_min, t_max, stats) }
    }

    fn intersect_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [Option<TriHit>]) {
        assert!(rays.len() == t_max.len() && rays.len() == out.len(), "intersect_many: slices of different lengths");
        // SAFETY: as above.
        unsafe { I::intersect_many(self, rays, t_min, t_max, out) }
    }
}

/// The vector operations the kernel is written in: one implementation per instruction set.
///
/// # Safety
/// Every method is `unsafe`: call them only from code compiled with the instruction set (the
/// entry points of [`Isa`]), into which they are always inlined.
#[allow(clippy::missing_safety_doc)] // one rule for every method, stated above
pub unsafe trait Lanes: Copy {
    /// Lanes per vector.
    const W: usize;
    /// A vector of `W` floats.
    type F: Copy;
    /// A lane mask.
    type M: Copy;
    /// All `W` bits set.
    const FULL: u32;
    unsafe fn splat(x: f32) -> Self::F;
    unsafe fn zero() -> Self::F;
    /// `W` floats from `p` (unaligned).
    unsafe fn load(p: *const f32) -> Self::F;
    unsafe fn store(p: *mut f32, v: Self::F);
    unsafe fn add(a: Self::F, b: Self::F) -> Self::F;
    unsafe fn sub(a: Self::F, b: Self::F) -> Self::F;
    unsafe fn mul(a: Self::F, b: Self::F) -> Self::F;
    unsafe fn div(a: Self::F, b: Self::F) -> Self::F;
    /// Correctly rounded, as `f32::sqrt`.
    unsafe fn sqrt(a: Self::F) -> Self::F;
    /// Clears the sign bit, as `f32::abs`.
    unsafe fn abs(a: Self::F) -> Self::F;
    /// Per lane, `a` where `m` is set, else `b`.
    unsafe fn select(m: Self::M, a: Self::F, b: Self::F) -> Self::F;
    /// Ordered comparisons: false when either lane is NaN. (`ne` is ordered too, unlike Rust's
    /// `!=`; its one use, `det != 0`, is and-ed with ordered tests of values computed from `det`,
    /// which a NaN `det` fails, so the decision is the scalar one.)
    unsafe fn ge(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn le(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn gt(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn lt(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn eq(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn ne(a: Self::F, b: Self::F) -> Self::M;
    unsafe fn and(a: Self::M, b: Self::M) -> Self::M;
    unsafe fn or(a: Self::M, b: Self::M) -> Self::M;
    /// `!a & b`.
    unsafe fn andnot(a: Self::M, b: Self::M) -> Self::M;
    /// One bit per lane, lane 0 lowest.
    unsafe fn bits(m: Self::M) -> u32;
}

/// Three vectors: lane `l` holds point or direction `l`.
#[derive(Clone, Copy)]
pub struct V3<L: Lanes> {
    pub x: L::F,
    pub y: L::F,
    pub z: L::F,
}

#[inline(always)]
unsafe fn splat3<L: Lanes>(v: Vec3) -> V3<L> {
    unsafe { V3 { x: L::splat(v.x), y: L::splat(v.y), z: L::splat(v.z) } }
}

/// Lanes `i..i+W` of one array. Without `TAIL` the caller guarantees `i + W <= x.len()` (a full
/// step: one unchecked load); with it, the lanes past the end are filled with 0 (a degenerate
/// triangle).
#[inline(always)]
unsafe fn load1<L: Lanes, const TAIL: bool>(x: &[f32], i: usize) -> L::F {
    let n = x.len();
    if !TAIL || i + L::W <= n {
        debug_assert!(i + L::W <= n);
        return unsafe { L::load(x.as_ptr().add(i)) };
    }
    let mut b = [0f32; 16];
    b[..n - i].copy_from_slice(&x[i..]);
    unsafe { L::load(b.as_ptr()) }
}

#[inline(always)]
unsafe fn load3<L: Lanes, const TAIL: bool>(x: &[f32], y: &[f32], z: &[f32], i: usize) -> V3<L> {
    unsafe { V3 { x: load1::<L, TAIL>(x, i), y: load1::<L, TAIL>(y, i), z: load1::<L, TAIL>(z, i) } }
}

/// `a - b` per component (glam's `Vec3 - Vec3`).
#[inline(always)]
unsafe fn sub3<L: Lanes>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    unsafe { V3 { x: L::sub(a.x, b.x), y: L::sub(a.y, b.y), z: L::sub(a.z, b.z) } }
}

/// glam's `cross`: `(a.y b.z - b.y a.z, a.z b.x - b.z a.x, a.x b.y - b.x a.y)`.
#[inline(always)]
unsafe fn cross<L: Lanes>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    unsafe {
        V3 {
            x: L::sub(L::mul(a.y, b.z), L::mul(b.y, a.z)),
            y: L::sub(L::mul(a.z, b.x), L::mul(b.z, a.x)),
            z: L::sub(L::mul(a.x, b.y), L::mul(b.x, a.y)),
        }
    }
}

/// glam's `dot`: `(a.x b.x + a.y b.y) + a.z b.z`.
#[inline(always)]
unsafe fn dot<L: Lanes>(a: &V3<L>, b: &V3<L>) -> L::F {
    unsafe { L::add(L::add(L::mul(a.x, b.x), L::mul(a.y, b.y)), L::mul(a.z, b.z)) }
}

/// Mask of the lanes `i..i+W` that are below `n`.
#[inline(always)]
fn valid_bits<L: Lanes>(n: usize, i: usize) -> u32 {
    if i + L::W <= n { L::FULL } else { (1u32 << (n - i)) - 1 }
}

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
    /// Call only from an [`Isa`] entry point for `L`, with `i + W <= tris.len()` unless `TAIL`,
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
            let dt = dot(dv, &a);
            let rhs = L::mul(L::splat(rd.2), dot(&a, &a));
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
            let c = cross(dv, &a);
            let lhs = dot(&c, &c);
            let rhs = L::mul(load1::<L, TAIL>(self.reach_sq, i), L::splat(rd.2));
            L::bits(L::le(lhs, rhs))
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
            let c = cross(dv, &a);
            let lhs = dot(&c, &c);
            let rhs = L::mul(L::mul(rv, rv), L::splat(rd.2));
            let neg_r = L::sub(L::zero(), rv);
            let ahead = L::ge(dot(dv, &a), L::mul(neg_r, L::splat(rd.3)));
            L::bits(L::and(L::le(lhs, rhs), ahead))
        }
    }
}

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
        (L::load(ua.as_ptr()), L::load(va.as_ptr()), L::load(ta.as_ptr()), hit)
    }
}

/// The watertight test's per-ray set-up, computed only when `T` is that test (for
/// Möller–Trumbore the value is never read, and the branch folds away at compile time).
#[inline(always)]
fn watertight_ray<T: TriTest>(o: Vec3, d: Vec3) -> WatertightRay {
    if T::WATERTIGHT { WatertightRay::new(o, d) } else { WatertightRay { origin: o, k: [0, 1, 2], shear: [0.0; 3] } }
}

/// The full test `T` on lanes `i..i+W` (chosen at compile time: `T::WATERTIGHT` is a const).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn full_test<L: Lanes, T: TriTest, const TAIL: bool>(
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
        } else {
            let e1 = load3::<L, TAIL>(&tr.e1x, &tr.e1y, &tr.e1z, i);
            let e2 = load3::<L, TAIL>(&tr.e2x, &tr.e2y, &tr.e2z, i);
            mt::<L>(ov, dv, v0, &e1, &e2, t_min, t_max)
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
    (ov, dv, wr): (&V3<L>, &V3<L>, &WatertightRay),
    i: usize,
    t_min: f32,
    t_best: &mut f32,
    best: &mut Option<TriHit>,
    stats: &mut S,
) {
    let valid = if TAIL { valid_bits::<L>(tr.len(), i) } else { L::FULL };
    let v0 = unsafe { load3::<L, TAIL>(&tr.v0x, &tr.v0y, &tr.v0z, i) };
    let pass = unsafe { pred.bits::<L, TAIL>(rd, ov, dv, &v0, tr, i) } & valid;
    if pass != 0 {
        stats.triangle_tests_add(pass.count_ones() as u64);
        let (u, v, t, hit) = unsafe { full_test::<L, T, TAIL>(wr, ov, dv, tr, i, pass, &v0, t_min, *t_best) };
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
    while i < full_end {
        unsafe { scan_step::<L, P, T, S, false>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_best, best, stats) };
        i += L::W;
    }
    if i < i1 {
        unsafe { scan_step::<L, P, T, S, true>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_best, best, stats) };
    }
}

#[inline(always)]
unsafe fn intersect<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats>(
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

/// Rays × triangles in chunks of [`CHUNK`] triangles: every ray runs over one chunk before the
/// next chunk is touched.
#[inline(always)]
unsafe fn intersect_many<L: Lanes, P: SimdPredicate, T: TriTest>(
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
        let c1 = (c0 + CHUNK).min(n);
        for ((ray, &tm), best) in rays.iter().zip(t_max).zip(out.iter_mut()) {
            let mut t_best = best.map_or(tm, |h| h.0);
            unsafe { scan::<L, P, T, NoStats>(pred, tr, ray, c0, c1, t_min, &mut t_best, best, &mut NoStats) };
        }
        c0 = c1;
    }
}

/// One step of [`occluded`]: whether a triangle of `i..i+W` blocks the ray, counting as the
/// scalar kernel does (it stops at the first hit).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn occluded_step<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats, const TAIL: bool>(
    pred: &P,
    tr: &TriangleSoA,
    rd: &P::RayData,
    (ov, dv, wr): (&V3<L>, &V3<L>, &WatertightRay),
    i: usize,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> bool {
    let valid = if TAIL { valid_bits::<L>(tr.len(), i) } else { L::FULL };
    let v0 = unsafe { load3::<L, TAIL>(&tr.v0x, &tr.v0y, &tr.v0z, i) };
    let pass = unsafe { pred.bits::<L, TAIL>(rd, ov, dv, &v0, tr, i) } & valid;
    let mut hit = 0;
    if pass != 0 {
        hit = unsafe { full_test::<L, T, TAIL>(wr, ov, dv, tr, i, pass, &v0, t_min, t_max) }.3 & pass;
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

#[inline(always)]
unsafe fn occluded<L: Lanes, P: SimdPredicate, T: TriTest, S: Stats>(
    pred: &P,
    tr: &TriangleSoA,
    ray: &Ray,
    t_min: f32,
    t_max: f32,
    stats: &mut S,
) -> bool {
    let n = tr.len();
    let (o, d) = (ray.origin, ray.dir);
    let rd = pred.ray_data(ray);
    let (ov, dv) = unsafe { (splat3::<L>(o), splat3::<L>(d)) };
    let wr = watertight_ray::<T>(o, d);
    let full_end = n / L::W * L::W;
    let mut i = 0;
    while i < full_end {
        if unsafe { occluded_step::<L, P, T, S, false>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_max, stats) } {
            return true;
        }
        i += L::W;
    }
    i < n && unsafe { occluded_step::<L, P, T, S, true>(pred, tr, &rd, (&ov, &dv, &wr), i, t_min, t_max, stats) }
}

/// An instruction set as a type: its [`Lanes`] and the kernel's entry points compiled for it.
///
/// # Safety
/// The entry points require the instruction set ([`SimdIsa::available`] for [`Isa::ISA`]).
pub unsafe trait Isa: Lanes + Default + Send + Sync + 'static {
    const ISA: SimdIsa;
    /// # Safety
    /// The CPU must have the instruction set.
    unsafe fn intersect<P: SimdPredicate, T: TriTest, S: Stats>(
        k: &SimdBrute<'_, P, T, Self>,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        stats: &mut S,
    ) -> Option<TriHit>;
    /// # Safety
    /// As [`Isa::intersect`].
    unsafe fn occluded<P: SimdPredicate, T: TriTest, S: Stats>(
        k: &SimdBrute<'_, P, T, Self>,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        stats: &mut S,
    ) -> bool;
    /// # Safety
    /// As [`Isa::intersect`].
    unsafe fn intersect_many<P: SimdPredicate, T: TriTest>(
        k: &SimdBrute<'_, P, T, Self>,
        rays: &[Ray],
        t_min: f32,
        t_max: &[f32],
        out: &mut [Option<TriHit>],
    );
}

/// AVX2: 8 lanes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Avx2;

/// AVX-512 (AVX512F): 16 lanes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Avx512;

/// Implements [`Isa`] for `$t` with entry points compiled for `$feature`.
macro_rules! isa_entry_points {
    ($t:ty, $isa:expr, $feature:literal) => {
        unsafe impl Isa for $t {
            const ISA: SimdIsa = $isa;
            unsafe fn intersect<P: SimdPredicate, T: TriTest, S: Stats>(
                k: &SimdBrute<'_, P, T, Self>,
                ray: &Ray,
                t_min: f32,
                t_max: f32,
                stats: &mut S,
            ) -> Option<TriHit> {
                #[target_feature(enable = $feature)]
                unsafe fn entry<P: SimdPredicate, T: TriTest, S: Stats>(
                    pred: &P,
                    tr: &TriangleSoA,
                    ray: &Ray,
                    t_min: f32,
                    t_max: f32,
                    stats: &mut S,
                ) -> Option<TriHit> {
                    unsafe { intersect::<$t, P, T, S>(pred, tr, ray, t_min, t_max, stats) }
                }
                unsafe { entry::<P, T, S>(&k.pred, k.tris, ray, t_min, t_max, stats) }
            }
            unsafe fn occluded<P: SimdPredicate, T: TriTest, S: Stats>(
                k: &SimdBrute<'_, P, T, Self>,
                ray: &Ray,
                t_min: f32,
                t_max: f32,
                stats: &mut S,
            ) -> bool {
                #[target_feature(enable = $feature)]
                unsafe fn entry<P: SimdPredicate, T: TriTest, S: Stats>(
                    pred: &P,
                    tr: &TriangleSoA,
                    ray: &Ray,
                    t_min: f32,
                    t_max: f32,
                    stats: &mut S,
                ) -> bool {
                    unsafe { occluded::<$t, P, T, S>(pred, tr, ray, t_min, t_max, stats) }
                }
                unsafe { entry::<P, T, S>(&k.pred, k.tris, ray, t_min, t_max, stats) }
            }
            unsafe fn intersect_many<P: SimdPredicate, T: TriTest>(
                k: &SimdBrute<'_, P, T, Self>,
                rays: &[Ray],
                t_min: f32,
                t_max: &[f32],
                out: &mut [Option<TriHit>],
            ) {
                #[target_feature(enable = $feature)]
                unsafe fn entry<P: SimdPredicate, T: TriTest>(
                    pred: &P,
                    tr: &TriangleSoA,
                    rays: &[Ray],
                    t_min: f32,
                    t_max: &[f32],
                    out: &mut [Option<TriHit>],
                ) {
                    unsafe { intersect_many::<$t, P, T>(pred, tr, rays, t_min, t_max, out) }
                }
                unsafe { entry::<P, T>(&k.pred, k.tris, rays, t_min, t_max, out) }
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::*;
    use std::arch::x86_64::*;

    // The methods are `#[inline(always)]` without `#[target_feature]`: they are always inlined
    // into the `#[target_feature]` entry points, where the intrinsics then compile with the
    // instruction set. (With `#[inline]` + `#[target_feature]` on each helper, LLVM kept some
    // as calls, one per step: 84 % of a `distance-simd` profile under `perf record`.)
    unsafe impl Lanes for Avx2 {
        const W: usize = 8;
        type F = __m256;
        type M = __m256;
        const FULL: u32 = 0xFF;
        #[inline(always)]
        unsafe fn splat(x: f32) -> __m256 {
            unsafe { _mm256_set1_ps(x) }
        }
        #[inline(always)]
        unsafe fn zero() -> __m256 {
            unsafe { _mm256_setzero_ps() }
        }
        #[inline(always)]
        unsafe fn load(p: *const f32) -> __m256 {
            unsafe { _mm256_loadu_ps(p) }
        }
        #[inline(always)]
        unsafe fn store(p: *mut f32, v: __m256) {
            unsafe { _mm256_storeu_ps(p, v) }
        }
        #[inline(always)]
        unsafe fn add(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_add_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn sub(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_sub_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn mul(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_mul_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn div(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_div_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn sqrt(a: __m256) -> __m256 {
            unsafe { _mm256_sqrt_ps(a) }
        }
        #[inline(always)]
        unsafe fn abs(a: __m256) -> __m256 {
            unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), a) }
        }
        #[inline(always)]
        unsafe fn select(m: __m256, a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_blendv_ps(b, a, m) }
        }
        #[inline(always)]
        unsafe fn ge(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_GE_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn le(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_LE_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn gt(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn lt(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn eq(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_EQ_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn ne(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_cmp_ps::<_CMP_NEQ_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn and(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_and_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn or(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_or_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn andnot(a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_andnot_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn bits(m: __m256) -> u32 {
            unsafe { _mm256_movemask_ps(m) as u32 }
        }
    }

    unsafe impl Lanes for Avx512 {
        const W: usize = 16;
        type F = __m512;
        type M = __mmask16;
        const FULL: u32 = 0xFFFF;
        #[inline(always)]
        unsafe fn splat(x: f32) -> __m512 {
            unsafe { _mm512_set1_ps(x) }
        }
        #[inline(always)]
        unsafe fn zero() -> __m512 {
            unsafe { _mm512_setzero_ps() }
        }
        #[inline(always)]
        unsafe fn load(p: *const f32) -> __m512 {
            unsafe { _mm512_loadu_ps(p) }
        }
        #[inline(always)]
        unsafe fn store(p: *mut f32, v: __m512) {
            unsafe { _mm512_storeu_ps(p, v) }
        }
        #[inline(always)]
        unsafe fn add(a: __m512, b: __m512) -> __m512 {
            unsafe { _mm512_add_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn sub(a: __m512, b: __m512) -> __m512 {
            unsafe { _mm512_sub_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn mul(a: __m512, b: __m512) -> __m512 {
            unsafe { _mm512_mul_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn div(a: __m512, b: __m512) -> __m512 {
            unsafe { _mm512_div_ps(a, b) }
        }
        #[inline(always)]
        unsafe fn sqrt(a: __m512) -> __m512 {
            unsafe { _mm512_sqrt_ps(a) }
        }
        #[inline(always)]
        unsafe fn abs(a: __m512) -> __m512 {
            unsafe { _mm512_abs_ps(a) }
        }
        #[inline(always)]
        unsafe fn select(m: __mmask16, a: __m512, b: __m512) -> __m512 {
            unsafe { _mm512_mask_blend_ps(m, b, a) }
        }
        #[inline(always)]
        unsafe fn ge(a: __m512, b: __m512) -> __mmask16 {
            unsafe { _mm512_cmp_ps_mask::<_CMP_GE_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn le(a: __m512, b: __m512) -> __mmask16 {
            unsafe { _mm512_cmp_ps_mask::<_CMP_LE_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn gt(a: __m512, b: __m512) -> __mmask16 {
            unsafe { _mm512_cmp_ps_mask::<_CMP_GT_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn lt(a: __m512, b: __m512) -> __mmask16 {
            unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn eq(a: __m512, b: __m512) -> __mmask16 {
            unsafe { _mm512_cmp_ps_mask::<_CMP_EQ_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn ne(a: __m512, b: __m512) -> __mmask16 {
            unsafe { _mm512_cmp_ps_mask::<_CMP_NEQ_OQ>(a, b) }
        }
        #[inline(always)]
        unsafe fn and(a: __mmask16, b: __mmask16) -> __mmask16 {
            a & b
        }
        #[inline(always)]
        unsafe fn or(a: __mmask16, b: __mmask16) -> __mmask16 {
            a | b
        }
        #[inline(always)]
        unsafe fn andnot(a: __mmask16, b: __mmask16) -> __mmask16 {
            !a & b
        }
        #[inline(always)]
        unsafe fn bits(m: __mmask16) -> u32 {
            m as u32
        }
    }

    isa_entry_points!(Avx2, SimdIsa::Avx2, "avx2");
    isa_entry_points!(Avx512, SimdIsa::Avx512, "avx512f");
}
