//! The paper's renderer: a brute-force Whitted ray tracer for one triangle mesh among primitive
//! objects, with the paper's per-triangle culling pre-tests (angle and distance comparison).
//!
//! Codemap (see ARCHITECTURE.md at the workspace root):
//! - [`ray`], [`camera`], [`material`], [`scene`]: the small value types of the Whitted part;
//! - [`mesh`] (with [`mesh::obj`]): OBJ loading and its line-by-line check (cold code, returns `Result`);
//! - [`triangle`], [`cull`], [`brute`], [`simd`], [`bvh::traverse`], [`bvh::wide_traverse`]: the hot
//!   kernels (files with their own rules); [`bvh`]: the SAH build; [`bvh::wide`]: its 8-wide collapse;
//! - [`simd`] is a folder, one concern per file: `mod.rs` (the public API: [`SimdIsa`],
//!   [`simd::best_isa`], [`simd::SimdBrute`]), `lanes.rs` (the [`simd::Lanes`] operations),
//!   `predicate.rs` ([`simd::SimdPredicate`]), `tritest.rs` (the full tests on lanes), `scan.rs`
//!   (the one-ray and blocked loops), `isa.rs` ([`simd::Isa`] and the `#[target_feature]` entry
//!   points), `x86.rs` (the AVX2 and AVX-512 intrinsics);
//! - [`shapes`]: sphere and plane intersection;
//! - [`prepared`]: [`PreparedMesh`], [`Kernel`], [`TriangleTest`] and [`AccelVisitor`]: the one
//!   match from mode x kernel x test to a concrete kernel ([`PreparedMesh::with_accel`]);
//! - [`render`]: the Whitted shading path, [`Frame`] and the parallel, deterministic frame loop
//!   ([`Renderer`]);
//! - [`counters`]: exact ray and test counters, compiled out of timed renders;
//! - [`calibrate`]: per-test costs on a mesh's own triangles, for the runner's cost model;
//! - [`rng`]: a tiny seeded generator for tests and procedural meshes (no entropy anywhere).
//!
//! Conventions: right-handed, y up, counter-clockwise front faces (shading is two-sided, so winding
//! only matters for which side of a closed mesh is "inside" for refraction); f32 everywhere; angles
//! in identifiers carry their unit (`fov_deg`, `angle_deg`).

pub mod brute;
pub mod bvh;
pub mod calibrate;
pub mod camera;
pub mod counters;
pub mod cull;
#[cfg(feature = "embree")]
pub mod embree;
pub mod material;
pub mod mesh;
pub mod prepared;
pub mod procedural;
pub mod ray;
pub mod render;
pub mod rng;
pub mod scene;
pub mod shapes;
pub mod simd;
pub mod triangle;

/// The commit this crate was built from (`git rev-parse HEAD` at build time; `unknown` outside a
/// git checkout), embedded by `build.rs`.
pub const BUILD_COMMIT: &str = env!("TRACER_BUILD_COMMIT");
/// Whether the sources this crate was built from differed from [`BUILD_COMMIT`].
pub const BUILD_DIRTY: bool = const_str_is_true(env!("TRACER_BUILD_DIRTY"));

const fn const_str_is_true(s: &str) -> bool {
    matches!(s.as_bytes(), b"true")
}

pub use camera::Camera;
pub use counters::Counters;
pub use cull::{AngleForm, CullMode};
pub use material::{Light, Material};
pub use mesh::{Mesh, MeshError};
pub use prepared::{AccelVisitor, Kernel, PreparedMesh, TriangleTest, Viewpoints};
pub use ray::Ray;
pub use render::{Frame, Renderer};
pub use scene::{Plane, Scene, Sphere};
pub use simd::SimdIsa;
