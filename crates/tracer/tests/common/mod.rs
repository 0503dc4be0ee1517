//! Helpers shared by the tracer's integration tests. Every test file is a crate of its own that
//! uses a few of them (`mod common;`), so the rest would be dead code there.
#![allow(dead_code)]

use glam::Vec3;
use std::path::PathBuf;
use tracer::brute::TriHit;
use tracer::rng::SplitMix64;
use tracer::{Frame, Mesh, Ray, Scene};

/// A hit with its floats as bits, so that `assert_eq!` compares `t`, `u` and `v` exactly.
pub fn hit_bits(h: Option<TriHit>) -> Option<(u32, u32, u32, u32)> {
    h.map(|h| (h.0.to_bits(), h.1.to_bits(), h.2.to_bits(), h.3))
}

/// The centre of the mesh's bounding box and the length of its diagonal.
pub fn centre_and_size(mesh: &Mesh) -> (Vec3, f32) {
    let (lo, hi) = mesh.bounds();
    (0.5 * (lo + hi), (hi - lo).length())
}

/// A uniformly drawn triangle index of `mesh`.
pub fn random_triangle(rng: &mut SplitMix64, mesh: &Mesh) -> usize {
    (rng.next_u64() % mesh.triangle_count() as u64) as usize
}

/// A ray from a random point `size` away from `centre` towards a random point within
/// `spread * size` of it.
pub fn ray_from_outside(rng: &mut SplitMix64, centre: Vec3, size: f32, spread: f32) -> Ray {
    let o = centre + size * rng.unit_vec3();
    let target = centre + spread * size * rng.range(0.0, 1.0) * rng.unit_vec3();
    Ray::new(o, (target - o).normalize())
}

/// The default scene around `mesh`, `width` x `height` pixels.
pub fn scene_for(mesh: &Mesh, width: u32, height: u32) -> Scene {
    let (lo, hi) = mesh.bounds();
    Scene::default_for_mesh(lo, hi, width, height)
}

/// Pixels whose RGB differs between two frames of one size.
pub fn differing_pixels(a: &Frame, b: &Frame) -> usize {
    a.rgb.chunks(3).zip(b.rgb.chunks(3)).filter(|(x, y)| x != y).count()
}

/// `tracer-{tag}-{process id}` in the system's temporary folder, created if missing.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tracer-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
