//! Where meshes come from: an OBJ path, or a generated spec `generated:sphere:N` (a closed sphere
//! of exactly N triangles, made on demand and never written to disk).

use super::generator;
use super::properties::{MeshProperties, mesh_properties};
use anyhow::{Context, Result, bail};
use tracer::Mesh;

pub const GENERATED_PREFIX: &str = "generated:";

/// Loads a mesh from a spec: a path to an OBJ file, or `generated:sphere:N`.
pub fn load_mesh(spec: &str) -> Result<Mesh> {
    if spec.starts_with(GENERATED_PREFIX) {
        return generated(spec);
    }
    Ok(Mesh::load_obj(spec)?)
}

/// A generated spec, checked without building the mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Generated {
    Sphere(usize),
}

/// Parses `generated:sphere:N` (N triangles, 100 to 2,000,000; `_` separators allowed).
pub fn parse_generated(spec: &str) -> Result<Generated> {
    let rest = spec.strip_prefix(GENERATED_PREFIX).unwrap_or(spec);
    let mut parts = rest.split(':');
    match (parts.next(), parts.next(), parts.next()) {
        (Some("sphere"), Some(n), None) => {
            let n: usize = n
                .replace('_', "")
                .parse()
                .with_context(|| format!("{spec}: the triangle count {n:?} is not a whole number"))?;
            if !(generator::SPHERE_MIN..=generator::SPHERE_MAX).contains(&n) {
                bail!("{spec}: the triangle count must be in [{}, {}]", generator::SPHERE_MIN, generator::SPHERE_MAX);
            }
            Ok(Generated::Sphere(n))
        }
        _ => bail!("{spec}: unknown generated mesh; the form is generated:sphere:N (N triangles, 100 to 2000000)"),
    }
}

fn generated(spec: &str) -> Result<Mesh> {
    match parse_generated(spec)? {
        Generated::Sphere(n) => generator::sphere(n).map_err(anyhow::Error::msg),
    }
}

/// Loads a mesh and computes its statistics (for files, vertices as the file lists them).
pub fn load_with_properties(spec: &str) -> Result<(Mesh, MeshProperties)> {
    if spec.starts_with(GENERATED_PREFIX) {
        let mesh = load_mesh(spec)?;
        let stats = mesh_properties(&mesh, None);
        return Ok((mesh, stats));
    }
    let path = std::path::Path::new(spec);
    let bytes = tracer::mesh::read_mesh_file(path, "mesh file", tracer::mesh::MAX_MESH_BYTES)?;
    let (mesh, scan) = Mesh::load_obj_bytes(path, &bytes)?;
    let stats = mesh_properties(&mesh, Some(&scan));
    Ok((mesh, stats))
}
