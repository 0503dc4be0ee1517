//! Where meshes come from: an OBJ path, or a generated spec `generated:sphere:N` (a closed sphere
//! of exactly N triangles, made on demand and never written to disk).

use crate::meshgen;
use crate::stats::{MeshStats, mesh_stats, scan_obj};
use anyhow::{Context, Result, bail};
use tracer::Mesh;

pub const GENERATED_PREFIX: &str = "generated:";

/// Loads a mesh from a spec: a path to an OBJ file, or `generated:sphere:N`.
pub fn load_mesh(spec: &str) -> Result<Mesh> {
    if let Some(rest) = spec.strip_prefix(GENERATED_PREFIX) {
        return generated(spec, rest);
    }
    Ok(Mesh::load_obj(spec)?)
}

fn generated(spec: &str, rest: &str) -> Result<Mesh> {
    let mut parts = rest.split(':');
    match (parts.next(), parts.next(), parts.next()) {
        (Some("sphere"), Some(n), None) => {
            let n: usize = n
                .replace('_', "")
                .parse()
                .with_context(|| format!("{spec}: the triangle count {n:?} is not a whole number"))?;
            meshgen::sphere(n).map_err(anyhow::Error::msg)
        }
        _ => bail!("{spec}: unknown generated mesh; the form is generated:sphere:N (N triangles, 100 to 2000000)"),
    }
}

/// Loads a mesh and computes its statistics (for files, vertices as the file lists them).
pub fn load_with_stats(spec: &str) -> Result<(Mesh, MeshStats)> {
    let mesh = load_mesh(spec)?;
    let stats = if spec.starts_with(GENERATED_PREFIX) {
        mesh_stats(&mesh, None)
    } else {
        let bytes = std::fs::read(spec).with_context(|| format!("{spec}: cannot read mesh file"))?;
        mesh_stats(&mesh, Some(&scan_obj(&String::from_utf8_lossy(&bytes))))
    };
    Ok((mesh, stats))
}
