//! The SIMD brute-force kernel: 8 (AVX2) or 16 (AVX-512) triangles per step over the
//! structure-of-arrays layout, for every brute-force culling mode and both full tests. The
//! predicate gives a lane mask; the full test (Möller–Trumbore or the watertight one) runs only on
//! steps where some lane passed.
//!
//! Hot-kernel rules for every file of this folder: no allocation, no `dyn`, no `Result`, no
//! logging or locking per ray. Everything is a type parameter fixed once per render: the predicate
//! `P` (the scalar kernel's own predicate types, which implement [`SimdPredicate`]), the full
//! test `T`, the instruction set `I` ([`Avx2`] or [`Avx512`], detected at run time by [`best_isa`]
//! when the mesh is prepared) and the statistics sink. The kernel body is written once over the
//! [`Lanes`] operations and compiled twice, inside a `#[target_feature(enable = "avx2")]` and a
//! `#[target_feature(enable = "avx512f")]` entry point.
//!
//! Identical to the scalar kernel, bit for bit, on either instruction set: every lane computes the
//! same IEEE operations in the same order as `triangle::intersect_triangle` and the `cull`
//! predicates (glam's scalar `cross` and `dot` orders, no fused multiply-add, exact division), so
//! `u`, `v`, `t` and every predicate decision are the same numbers; lanes that pass are then taken
//! in triangle order with the scalar kernel's strict `t < t_best`, so the same triangle wins, and
//! the counters count the same events. The paper's acos angle form uses the crate's own
//! [`crate::cull::acos`] polynomial in both kernels, so its lanes compute the scalar numbers too.
//! Tests in `tests/simd.rs` check all of it for both instruction sets.
//!
//! Ray blocking: [`MeshAccel::intersect_many`] and [`MeshAccel::occluded_many`] (the renderer's
//! blocks of rays of every kind in timed renders) walk the triangles in chunks ([`CHUNK_MT`] or [`CHUNK`]) and
//! run every ray of the block over one chunk before the next, so the chunk's arrays stay in L1
//! while they are reused. Each ray still sees the triangles in index order with its own running
//! `t_best`, so its closest hit is the one-ray kernel's; a blocked ray skips the later chunks.
//!
//! The files, one concern each (every one a hot file with its own `//!` rules):
//! - `lanes.rs`: the [`Lanes`] operations and [`V3`], with glam's `cross` and `dot` orders;
//! - `predicate.rs`: [`SimdPredicate`], the culling predicates lane by lane;
//! - `tritest.rs`: Möller–Trumbore and the watertight test on lanes;
//! - `scan.rs`: the loops over the triangles, one ray at a time and blocked;
//! - `isa.rs`: [`Isa`], [`Avx2`] and [`Avx512`], and the `#[target_feature]` entry points;
//! - `x86.rs`: the AVX2 and AVX-512 intrinsics behind [`Lanes`].

mod isa;
mod lanes;
mod predicate;
mod scan;
mod tritest;
#[cfg(target_arch = "x86_64")]
mod x86;

pub use isa::{Avx2, Avx512, Fma, Isa};
pub use lanes::{Lanes, V3};
pub use predicate::SimdPredicate;
pub(crate) use tritest::mt_block;

use crate::brute::{MeshAccel, TriHit};
use crate::counters::Stats;
use crate::ray::Ray;
use crate::triangle::{MollerTrumbore, TriTest, TriangleSoA};

/// Triangles per chunk of the blocked kernel for the watertight and the plane-then-edges tests:
/// 512 triangles are 30 KiB with their vertices, inside a 48 KiB L1 data cache. A multiple of
/// every lane count.
pub const CHUNK: usize = 512;

/// Triangles per chunk for Möller–Trumbore: 1,024 triangles are 36 KiB of first vertices and
/// edges (40 KiB with the distance test's reach), as in the anchors' C kernel; twice as many
/// steps per ray between two chunk switches as [`CHUNK`].
pub const CHUNK_MT: usize = 1024;

/// The chunk size of full test `T`.
#[inline(always)]
pub(crate) fn chunk_of<T: TriTest>() -> usize {
    if T::WATERTIGHT || T::GEOMETRIC { CHUNK } else { CHUNK_MT }
}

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
                SimdIsa::Avx2 => {
                    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
                }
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

    fn occluded_many(&self, rays: &[Ray], t_min: f32, t_max: &[f32], out: &mut [bool]) {
        assert!(rays.len() == t_max.len() && rays.len() == out.len(), "occluded_many: slices of different lengths");
        // SAFETY: as above.
        unsafe { I::occluded_many(self, rays, t_min, t_max, out) }
    }
}
