//! Mesh statistics: the paper's three properties and what a user needs to trust a mesh.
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

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MeshStats {
    pub file: String,
    pub triangles: usize,
    pub vertices: usize,
    pub longest_side_avg: f64,
    pub neighbors_avg: f64,
    pub bbox_min: [f32; 3],
    pub bbox_max: [f32; 3],
    /// Triangles of zero area (their edge cross product is exactly zero).
    pub degenerate: usize,
    /// Vertices no face uses.
    pub unreferenced: usize,
    /// Vertices whose position equals an earlier vertex's exactly (seams, split normals).
    pub duplicate_positions: usize,
}

/// What the file itself says, beside what the loader made of it: its `v` positions in order and
/// which of them faces reference (OBJ indices resolved, negative ones included).
#[derive(Clone, Debug, Default)]
pub struct FileVertices {
    pub positions: Vec<Vec3>,
    pub referenced: Vec<bool>,
}

/// Scans OBJ text for `v` lines and the position index of every `f` corner. The file has already
/// been loaded by tobj (which validates it), so lines this scan cannot read are skipped.
pub fn scan_obj(text: &str) -> FileVertices {
    let mut fv = FileVertices::default();
    let mut refs: Vec<i64> = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f32> = it.take(3).filter_map(|s| s.parse().ok()).collect();
                if c.len() == 3 {
                    fv.positions.push(Vec3::new(c[0], c[1], c[2]));
                }
            }
            Some("f") => {
                let n = fv.positions.len() as i64;
                for corner in it {
                    if let Some(Ok(i)) = corner.split('/').next().map(str::parse::<i64>) {
                        refs.push(if i < 0 { n + i } else { i - 1 });
                    }
                }
            }
            _ => {}
        }
    }
    fv.referenced = vec![false; fv.positions.len()];
    for i in refs {
        if i >= 0 && (i as usize) < fv.referenced.len() {
            fv.referenced[i as usize] = true;
        }
    }
    fv
}

/// Statistics of a loaded mesh. `file` gives the file's own vertices when the mesh came from one
/// (the loader may split vertices that carry different normals); `None` uses the mesh's arrays.
pub fn mesh_stats(mesh: &Mesh, file: Option<&FileVertices>) -> MeshStats {
    let t = mesh.triangle_count();
    let mut longest_sum = 0.0f64;
    let mut degenerate = 0;
    for i in 0..t {
        let [a, b, c] = mesh.triangle(i);
        let l = (b - a).length().max((c - b).length()).max((a - c).length());
        longest_sum += l as f64;
        if (b - a).cross(c - a) == Vec3::ZERO {
            degenerate += 1;
        }
    }
    let (positions, unreferenced): (&[Vec3], usize) = match file {
        Some(fv) => (&fv.positions, fv.referenced.iter().filter(|r| !**r).count()),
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
    MeshStats {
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
