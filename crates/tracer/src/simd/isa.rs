//! [`Isa`]: an instruction set as a type, and the kernel's entry points compiled for it. The only
//! `#[target_feature]` functions of the kernel are here; everything they call is
//! `#[inline(always)]`, so the whole scan compiles with the instruction set.
//!
//! Hot-kernel rules for this file: no allocation, `dyn`, `Result`, logging or locking; an entry
//! point runs only on a CPU that has its instruction set ([`super::SimdBrute::new`] checks it).

use super::lanes::Lanes;
use super::predicate::SimdPredicate;
use super::{SimdBrute, SimdIsa};
use crate::brute::TriHit;
use crate::counters::Stats;
use crate::ray::Ray;
use crate::triangle::TriTest;
// Used by the entry points, which exist on x86_64 only.
#[cfg(target_arch = "x86_64")]
use super::scan::{intersect, intersect_many, occluded, occluded_many};
#[cfg(target_arch = "x86_64")]
use crate::triangle::TriangleSoA;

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
    /// # Safety
    /// As [`Isa::intersect`].
    unsafe fn occluded_many<P: SimdPredicate, T: TriTest>(
        k: &SimdBrute<'_, P, T, Self>,
        rays: &[Ray],
        t_min: f32,
        t_max: &[f32],
        out: &mut [bool],
    );
}

/// AVX2: 8 lanes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Avx2;

/// AVX-512 (AVX512F): 16 lanes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Avx512;

/// The `fma` kernel on instruction set `I`: the same lanes with [`Lanes::FMA`] set, so the
/// predicates and Möller–Trumbore take their fused multiply-add, division-free forms (see
/// [`super`]). Not bit-identical with the scalar kernel; a kernel of its own.
#[derive(Clone, Copy, Debug, Default)]
pub struct Fma<I>(pub I);

/// `Lanes` for `Fma<$t>`: every operation is `$t`'s.
macro_rules! fma_lanes {
    ($t:ty) => {
        unsafe impl Lanes for Fma<$t> {
            const W: usize = <$t as Lanes>::W;
            type F = <$t as Lanes>::F;
            type M = <$t as Lanes>::M;
            const FULL: u32 = <$t as Lanes>::FULL;
            const FMA: bool = true;
            fma_lanes!(@f $t, splat(x: f32) -> Self::F);
            fma_lanes!(@f $t, zero() -> Self::F);
            fma_lanes!(@f $t, load(p: *const f32) -> Self::F);
            fma_lanes!(@f $t, load_first(p: *const f32, k: usize) -> Self::F);
            fma_lanes!(@f $t, store(p: *mut f32, v: Self::F) -> ());
            fma_lanes!(@f $t, add(a: Self::F, b: Self::F) -> Self::F);
            fma_lanes!(@f $t, sub(a: Self::F, b: Self::F) -> Self::F);
            fma_lanes!(@f $t, mul(a: Self::F, b: Self::F) -> Self::F);
            fma_lanes!(@f $t, div(a: Self::F, b: Self::F) -> Self::F);
            fma_lanes!(@f $t, sqrt(a: Self::F) -> Self::F);
            fma_lanes!(@f $t, abs(a: Self::F) -> Self::F);
            fma_lanes!(@f $t, select(m: Self::M, a: Self::F, b: Self::F) -> Self::F);
            fma_lanes!(@f $t, ge(a: Self::F, b: Self::F) -> Self::M);
            fma_lanes!(@f $t, le(a: Self::F, b: Self::F) -> Self::M);
            fma_lanes!(@f $t, gt(a: Self::F, b: Self::F) -> Self::M);
            fma_lanes!(@f $t, lt(a: Self::F, b: Self::F) -> Self::M);
            fma_lanes!(@f $t, eq(a: Self::F, b: Self::F) -> Self::M);
            fma_lanes!(@f $t, ne(a: Self::F, b: Self::F) -> Self::M);
            fma_lanes!(@f $t, and(a: Self::M, b: Self::M) -> Self::M);
            fma_lanes!(@f $t, or(a: Self::M, b: Self::M) -> Self::M);
            fma_lanes!(@f $t, andnot(a: Self::M, b: Self::M) -> Self::M);
            fma_lanes!(@f $t, bits(m: Self::M) -> u32);
            fma_lanes!(@f $t, flip_sign(a: Self::F, s: Self::F) -> Self::F);
            fma_lanes!(@f $t, fmadd(a: Self::F, b: Self::F, c: Self::F) -> Self::F);
            fma_lanes!(@f $t, fmsub(a: Self::F, b: Self::F, c: Self::F) -> Self::F);
        }
    };
    (@f $t:ty, $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        #[inline(always)]
        unsafe fn $name($($arg: $ty),*) -> $ret {
            unsafe { <$t as Lanes>::$name($($arg),*) }
        }
    };
}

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
            unsafe fn occluded_many<P: SimdPredicate, T: TriTest>(
                k: &SimdBrute<'_, P, T, Self>,
                rays: &[Ray],
                t_min: f32,
                t_max: &[f32],
                out: &mut [bool],
            ) {
                #[target_feature(enable = $feature)]
                unsafe fn entry<P: SimdPredicate, T: TriTest>(
                    pred: &P,
                    tr: &TriangleSoA,
                    rays: &[Ray],
                    t_min: f32,
                    t_max: &[f32],
                    out: &mut [bool],
                ) {
                    unsafe { occluded_many::<$t, P, T>(pred, tr, rays, t_min, t_max, out) }
                }
                unsafe { entry::<P, T>(&k.pred, k.tris, rays, t_min, t_max, out) }
            }
        }
    };
}

// AVX2 with FMA: every AVX2 CPU this kernel has met has FMA too, and `SimdIsa::available`
// asks for both. The exact kernel never calls `fmadd`/`fmsub` (LLVM does not contract a
// multiplication and an addition into one on its own), so enabling `fma` changes no rounding.
#[cfg(target_arch = "x86_64")]
isa_entry_points!(Avx2, SimdIsa::Avx2, "avx2,fma");
#[cfg(target_arch = "x86_64")]
isa_entry_points!(Avx512, SimdIsa::Avx512, "avx512f");
#[cfg(target_arch = "x86_64")]
fma_lanes!(Avx2);
#[cfg(target_arch = "x86_64")]
fma_lanes!(Avx512);
#[cfg(target_arch = "x86_64")]
isa_entry_points!(Fma<Avx2>, SimdIsa::Avx2, "avx2,fma");
#[cfg(target_arch = "x86_64")]
isa_entry_points!(Fma<Avx512>, SimdIsa::Avx512, "avx512f");
