//! Where meshes come from: an OBJ path (and, later, generated specs).

use anyhow::Result;
use tracer::Mesh;

/// Loads a mesh from a spec: a path to an OBJ file.
pub fn load_mesh(spec: &str) -> Result<Mesh> {
    let mesh = Mesh::load_obj(spec)?;
    Ok(mesh)
}
