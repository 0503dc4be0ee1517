//! Mesh properties (what the `stats` command prints): the paper's three properties and what a
//! user needs to trust a mesh.
//!
//! Conventions (they reproduce the paper's figures):
//! - `triangles`: after triangulation (what the renderer tests);
//! - `vertices`: every `v` line of the file (for a generated mesh, its vertex array);
//! - `longest_side_avg`: the mean over triangles of the triangle's longest edge;
//! - `neighbors_avg`: `3 * triangles / vertices`, the mean number of triangles using a vertex
//!   taken over all vertices of the file (a 1,692-triangle mesh with 855 vertices gives 5.93684,
//!   as in the paper's Table 2).

use glam::Vec3;
use serde::Serialize;
use std::collections::HashSet;
use tracer::Mesh;
use tracer::mesh::obj::ObjScan;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MeshProperties {
    pub file: String,
    pub triangles: usize,
    pub vertices: usize,
    pub longest_side_avg: f64,
    pub neighbors_avg: f64,
    pub bbox_min: [f32; 3],
    pub bbox_max: [f32; 3],
    /// Triangles of zero area (their edge cross product is exactly zero); the OBJ loader drops
    /// them, so `triangles` does not include them.
    pub degenerate: usize,
    /// Vertices no face uses.
    pub unreferenced: usize,
    /// Vertices whose position equals an earlier vertex's exactly (seams, split normals).
    pub duplicate_positions: usize,
}

/// Statistics of a loaded mesh. `file` gives the file's own vertices when the mesh came from one
/// (the loader may split vertices that carry different normals); `None` uses the mesh's arrays.
pub fn mesh_properties(mesh: &Mesh, file: Option<&ObjScan>) -> MeshProperties {
    let t = mesh.triangle_count();
    let mut longest_sum = 0.0f64;
    let mut degenerate = mesh.degenerate_skipped;
    for i in 0..t {
        let [a, b, c] = mesh.triangle(i);
        let l = (b - a).length().max((c - b).length()).max((a - c).length());
        longest_sum += l as f64;
        if (b - a).cross(c - a) == Vec3::ZERO {
            degenerate += 1;
        }
    }
    let (positions, unreferenced): (&[Vec3], usize) = match file {
        Some(fv) => (&fv.positions, fv.unreferenced()),
        None => {
            let mut used = vec![false; mesh.positions.len()];
            for tri in &mesh.indices {
                for &i in tri {
                    used[i as usize] = true;
                }
            }
            (&mesh.positions, used.iter().filter(|u| !**u).count())
        }
    };
    let mut seen = HashSet::with_capacity(positions.len());
    let duplicate_positions = positions.iter().filter(|p| !seen.insert(p.to_array().map(f32::to_bits))).count();
    let v = positions.len();
    let (lo, hi) = mesh.bounds();
    MeshProperties {
        file: mesh.name.clone(),
        triangles: t,
        vertices: v,
        longest_side_avg: if t > 0 { longest_sum / t as f64 } else { 0.0 },
        neighbors_avg: if v > 0 { 3.0 * t as f64 / v as f64 } else { 0.0 },
        bbox_min: lo.to_array(),
        bbox_max: hi.to_array(),
        degenerate,
        unreferenced,
        duplicate_positions,
    }
}
