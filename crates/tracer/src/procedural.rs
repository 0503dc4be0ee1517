//! Procedural meshes for tests and for the project's generated meshes (cold code).

use crate::mesh::Mesh;
use glam::Vec3;

/// A closed UV sphere of radius `radius` around `center` with `slices` segments around the y
/// axis and `stacks` bands from pole to pole: `2 * slices * (stacks - 1)` triangles, counter-
/// clockwise seen from outside, with exact per-vertex normals (smooth shading).
pub fn uv_sphere(center: Vec3, radius: f32, slices: u32, stacks: u32) -> Mesh {
    assert!(slices >= 3 && stacks >= 2, "uv_sphere needs slices >= 3 and stacks >= 2");
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut push = |n: Vec3| {
        positions.push(center + radius * n);
        normals.push(n);
    };
    push(Vec3::Y);
    for i in 1..stacks {
        let theta = std::f32::consts::PI * i as f32 / stacks as f32;
        for j in 0..slices {
            let phi = std::f32::consts::TAU * j as f32 / slices as f32;
            push(Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin()));
        }
    }
    push(-Vec3::Y);
    let ring = |i: u32, j: u32| 1 + (i - 1) * slices + (j % slices);
    let south = positions.len() as u32 - 1;
    let mut indices = Vec::new();
    for j in 0..slices {
        indices.push([0, ring(1, j), ring(1, j + 1)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b, c, d) = (ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1));
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    for j in 0..slices {
        indices.push([south, ring(stacks - 1, j + 1), ring(stacks - 1, j)]);
    }
    Mesh::from_parts(format!("uv_sphere:{slices}x{stacks}"), positions, Some(normals), indices)
        .expect("a generated sphere is valid")
}

/// A closed torus around the y axis (major radius `major`, minor radius `minor`) with `nu`
/// segments around the axis and `nv` around the tube: `2 * nu * nv` triangles, with exact normals.
/// Not convex, so reflected rays leave it and hit it again.
pub fn torus(center: Vec3, major: f32, minor: f32, nu: u32, nv: u32) -> Mesh {
    assert!(nu >= 3 && nv >= 3, "torus needs nu, nv >= 3");
    let mut positions = Vec::with_capacity((nu * nv) as usize);
    let mut normals = Vec::with_capacity((nu * nv) as usize);
    for i in 0..nu {
        let u = std::f32::consts::TAU * i as f32 / nu as f32;
        for j in 0..nv {
            let v = std::f32::consts::TAU * j as f32 / nv as f32;
            let n = Vec3::new(v.cos() * u.cos(), v.sin(), -v.cos() * u.sin());
            let ring = Vec3::new(u.cos(), 0.0, -u.sin());
            positions.push(center + major * ring + minor * n);
            normals.push(n);
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut indices = Vec::with_capacity((2 * nu * nv) as usize);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            indices.push([a, b, c]);
            indices.push([a, c, d]);
        }
    }
    Mesh::from_parts(format!("torus:{nu}x{nv}"), positions, Some(normals), indices).expect("a generated torus is valid")
}
