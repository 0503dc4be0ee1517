//! The vector operations the SIMD kernel is written in ([`Lanes`], one implementation per
//! instruction set in `x86.rs`) and the three-component helpers built on them.
//!
//! Hot-kernel rules for this file: every function is `#[inline(always)]` and `unsafe`, called only
//! from inside an [`Isa`](super::Isa) entry point; no allocation (the tail load is a masked
//! load), no `dyn`, `Result`, logging or locking. `sub3`, `cross` and `dot` repeat glam's scalar
//! operations in glam's order, with no fused multiply-add, so every lane is the scalar number.

use glam::Vec3;

/// The vector operations the kernel is written in: one implementation per instruction set.
///
/// # Safety
/// Every method is `unsafe`: call them only from code compiled with the instruction set (the
/// entry points of [`Isa`](super::Isa)), into which they are always inlined.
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
    /// Whether the kernel compiled for these lanes uses its fused multiply-add forms (the `fma`
    /// kernel, [`super::Fma`]): the predicates and Möller–Trumbore then round differently from
    /// the scalar kernel. `false` for [`Avx2`](super::Avx2) and [`Avx512`](super::Avx512), whose
    /// kernel is bit-identical to the scalar one.
    const FMA: bool = false;
    unsafe fn splat(x: f32) -> Self::F;
    unsafe fn zero() -> Self::F;
    /// `W` floats from `p` (unaligned).
    unsafe fn load(p: *const f32) -> Self::F;
    /// The first `k < W` floats from `p`, the other lanes 0; reads nothing past `p + k` (a masked
    /// load: the masked-off lanes do not fault).
    unsafe fn load_first(p: *const f32, k: usize) -> Self::F;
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
    /// `a` with its sign flipped in the lanes where `s` has its sign bit set (exact).
    unsafe fn flip_sign(a: Self::F, s: Self::F) -> Self::F;
    /// `a b + c` rounded once (only the `fma` kernel's forms call it).
    unsafe fn fmadd(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
    /// `a b - c` rounded once (only the `fma` kernel's forms call it).
    unsafe fn fmsub(a: Self::F, b: Self::F, c: Self::F) -> Self::F;
}

/// Three vectors: lane `l` holds point or direction `l`.
#[derive(Clone, Copy)]
pub struct V3<L: Lanes> {
    pub x: L::F,
    pub y: L::F,
    pub z: L::F,
}

#[inline(always)]
pub(super) unsafe fn splat3<L: Lanes>(v: Vec3) -> V3<L> {
    unsafe { V3 { x: L::splat(v.x), y: L::splat(v.y), z: L::splat(v.z) } }
}

/// Lanes `i..i+W` of one array. Without `TAIL` the caller guarantees `i + W <= x.len()` (a full
/// step: one unchecked load); with it, the lanes past the end are filled with 0 (a degenerate
/// triangle) by a masked load.
#[inline(always)]
pub(super) unsafe fn load1<L: Lanes, const TAIL: bool>(x: &[f32], i: usize) -> L::F {
    let n = x.len();
    if !TAIL || i + L::W <= n {
        debug_assert!(i + L::W <= n);
        return unsafe { L::load(x.as_ptr().add(i)) };
    }
    unsafe { L::load_first(x.as_ptr().add(i), n - i) }
}

#[inline(always)]
pub(super) unsafe fn load3<L: Lanes, const TAIL: bool>(x: &[f32], y: &[f32], z: &[f32], i: usize) -> V3<L> {
    unsafe { V3 { x: load1::<L, TAIL>(x, i), y: load1::<L, TAIL>(y, i), z: load1::<L, TAIL>(z, i) } }
}

/// `a - b` per component (glam's `Vec3 - Vec3`).
#[inline(always)]
pub(super) unsafe fn sub3<L: Lanes>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    unsafe { V3 { x: L::sub(a.x, b.x), y: L::sub(a.y, b.y), z: L::sub(a.z, b.z) } }
}

/// glam's `cross`: `(a.y b.z - b.y a.z, a.z b.x - b.z a.x, a.x b.y - b.x a.y)`.
#[inline(always)]
pub(super) unsafe fn cross<L: Lanes>(a: &V3<L>, b: &V3<L>) -> V3<L> {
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
pub(super) unsafe fn dot<L: Lanes>(a: &V3<L>, b: &V3<L>) -> L::F {
    unsafe { L::add(L::add(L::mul(a.x, b.x), L::mul(a.y, b.y)), L::mul(a.z, b.z)) }
}

/// `a x b` with fused multiply-adds (the `fma` kernel): `a.y b.z - a.z b.y` etc., one rounding
/// less per component than [`cross`].
#[inline(always)]
pub(super) unsafe fn cross_fma<L: Lanes>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    unsafe {
        V3 {
            x: L::fmsub(a.y, b.z, L::mul(a.z, b.y)),
            y: L::fmsub(a.z, b.x, L::mul(a.x, b.z)),
            z: L::fmsub(a.x, b.y, L::mul(a.y, b.x)),
        }
    }
}

/// `a . b` with fused multiply-adds (the `fma` kernel): `a.x b.x + (a.y b.y + a.z b.z)`.
#[inline(always)]
pub(super) unsafe fn dot_fma<L: Lanes>(a: &V3<L>, b: &V3<L>) -> L::F {
    unsafe { L::fmadd(a.x, b.x, L::fmadd(a.y, b.y, L::mul(a.z, b.z))) }
}

/// Mask of the lanes `i..i+W` that are below `n`.
#[inline(always)]
pub(super) fn valid_bits<L: Lanes>(n: usize, i: usize) -> u32 {
    if i + L::W <= n { L::FULL } else { (1u32 << (n - i)) - 1 }
}
