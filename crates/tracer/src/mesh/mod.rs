//! Triangle meshes and OBJ loading (cold code: allocates, returns `Result`).
//!
//! Every group and object of an OBJ file becomes one mesh, as the paper treats a mesh as one
//! object. Loading uses `tobj` with `triangulate` and `single_index` (quads and convex n-gons are
//! fan-triangulated; negative indices are resolved by tobj). Per-vertex normals from the file give
//! smooth shading when every part of the file has them; otherwise shading uses the geometric
//! (flat) normal of each triangle.

use glam::Vec3;
use std::io::BufReader;
use std::path::{Path, PathBuf};

pub mod obj;
use obj::{ObjScan, check_obj};

/// A triangle mesh in the file's coordinates (never rescaled: the culling tests see the file's
/// own numbers, as in the paper).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Where it came from (a path or a generator spec), for messages and tables.
    pub name: String,
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals, parallel to `positions`, when the file gives them everywhere.
    pub normals: Option<Vec<Vec3>>,
    pub indices: Vec<[u32; 3]>,
    /// Things worth telling the user that did not stop the load (missing mtllib, ...).
    pub warnings: Vec<String>,
    /// Zero-area triangles the loader dropped (they can never be hit; see [`Mesh::load_obj`]).
    pub degenerate_skipped: usize,
}

/// Largest coordinate magnitude a mesh may have. The Möller–Trumbore test multiplies three
/// coordinate differences (`t = e2 · ((o - a) × e1) / det`), so coordinates beyond about
/// 6.9e12 overflow single precision (3.4e38); 1e12 keeps a margin.
pub const MAX_COORDINATE: f32 = 1e12;

/// Why a mesh could not be loaded. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{path}: cannot read mesh file: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: not a valid OBJ file: {msg}")]
    Parse { path: PathBuf, msg: String },
    #[error("{path}:{line}: {msg}")]
    Line { path: PathBuf, line: usize, msg: String },
    #[error("{path}: the mesh has no faces (an OBJ needs `f` lines; {vertices} vertices were read{why})")]
    Empty { path: PathBuf, vertices: usize, why: String },
    #[error("{path}: vertex {index} has a non-finite coordinate ({value})")]
    NonFinite { path: PathBuf, index: usize, value: String },
    #[error(
        "{path}: vertex {index} ({value}) is beyond ±{MAX_COORDINATE:e}, \
         where single-precision triangle tests overflow"
    )]
    TooLarge { path: PathBuf, index: usize, value: String },
    #[error("{path}: face {face} references vertex {index}, but the file has {count} vertices")]
    BadIndex { path: PathBuf, face: usize, index: u32, count: usize },
    #[error("{name}: {msg}")]
    Invalid { name: String, msg: String },
}

impl Mesh {
    /// Builds a mesh from raw arrays, checking indices and coordinates.
    pub fn from_parts(
        name: impl Into<String>,
        positions: Vec<Vec3>,
        normals: Option<Vec<Vec3>>,
        indices: Vec<[u32; 3]>,
    ) -> Result<Mesh, MeshError> {
        let name = name.into();
        let path = PathBuf::from(&name);
        if indices.is_empty() {
            return Err(MeshError::Empty { path, vertices: positions.len(), why: String::new() });
        }
        if let Some((index, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(MeshError::NonFinite { path, index, value: format!("{p}") });
        }
        if let Some((index, p)) = positions.iter().enumerate().find(|(_, p)| p.abs().max_element() > MAX_COORDINATE) {
            return Err(MeshError::TooLarge { path, index, value: format!("{p}") });
        }
        for (face, tri) in indices.iter().enumerate() {
            for &i in tri {
                if i as usize >= positions.len() {
                    return Err(MeshError::BadIndex { path, face, index: i, count: positions.len() });
                }
            }
        }
        if let Some(n) = &normals
            && n.len() != positions.len()
        {
            return Err(MeshError::Invalid {
                name,
                msg: format!("{} normals for {} positions", n.len(), positions.len()),
            });
        }
        Ok(Mesh { name, positions, normals, indices, warnings: Vec::new(), degenerate_skipped: 0 })
    }

    /// Loads an OBJ file; all its groups and objects become one mesh.
    ///
    /// The text is checked line by line first ([`obj::check_obj`]), so a bad file is
    /// reported with its line. Things a surface ray tracer ignores load with a warning and a count:
    /// faces of one or two vertices, `l` and `p` elements, unsupported keywords, unreferenced
    /// vertices, a missing `mtllib` file, and zero-area triangles, which are dropped (no ray can
    /// hit them, and keeping them would only add tests).
    pub fn load_obj(path: impl AsRef<Path>) -> Result<Mesh, MeshError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| MeshError::Io { path: path.to_path_buf(), source })?;
        Self::load_obj_bytes(path, &bytes).map(|(mesh, _)| mesh)
    }

    /// [`Mesh::load_obj`] on bytes already read; `path` names them in messages and locates
    /// `mtllib` files. Also returns the line check's scan (the file's own vertex list).
    pub fn load_obj_bytes(path: &Path, bytes: &[u8]) -> Result<(Mesh, ObjScan), MeshError> {
        let scan = check_obj(path, bytes)?;
        let opts = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let missing_mtl = std::cell::RefCell::new(Vec::new());
        let (models, _materials) = tobj::load_obj_buf(&mut BufReader::new(bytes), &opts, |mtl: &Path| {
            let p = base.join(mtl);
            match std::fs::read(&p) {
                Ok(b) => tobj::load_mtl_buf(&mut BufReader::new(b.as_slice())),
                Err(_) => {
                    missing_mtl.borrow_mut().push(p.display().to_string());
                    Err(tobj::LoadError::OpenFileFailed)
                }
            }
        })
        .map_err(|e| MeshError::Parse { path: path.to_path_buf(), msg: e.to_string() })?;

        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut all_have_normals = true;
        let mut indices = Vec::new();
        let mut degenerate = 0;
        for m in &models {
            let mesh = &m.mesh;
            let base_index = positions.len() as u32;
            let nverts = mesh.positions.len() / 3;
            positions.extend(mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
            if mesh.normals.len() == mesh.positions.len() && !mesh.positions.is_empty() {
                normals.extend(mesh.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
            } else {
                all_have_normals = false;
                normals.extend(std::iter::repeat_n(Vec3::ZERO, nverts));
            }
            for (face, f) in mesh.indices.chunks_exact(3).enumerate() {
                for &i in f {
                    if i as usize >= nverts {
                        return Err(MeshError::BadIndex {
                            path: path.to_path_buf(),
                            face: indices.len() + face,
                            index: i,
                            count: nverts,
                        });
                    }
                }
                let t = [f[0] + base_index, f[1] + base_index, f[2] + base_index];
                let [a, b, c] = t.map(|i| positions[i as usize]);
                if (b - a).cross(c - a) == Vec3::ZERO {
                    degenerate += 1;
                    continue;
                }
                indices.push(t);
            }
        }
        let name = path.display().to_string();
        let normals = (all_have_normals && !normals.is_empty()).then_some(normals);
        let mut mesh = Mesh::from_parts(name, positions, normals, indices).map_err(|e| match e {
            MeshError::Empty { .. } => {
                let mut why = String::new();
                if scan.short_faces > 0 {
                    why += &format!("; faces with fewer than three vertices skipped: {}", scan.short_faces);
                }
                if degenerate > 0 {
                    why += &format!("; zero-area triangles dropped: {degenerate}");
                }
                MeshError::Empty { path: path.to_path_buf(), vertices: scan.positions.len(), why }
            }
            other => other,
        })?;
        mesh.warnings = scan.warnings(path);
        if degenerate > 0 {
            mesh.warnings.push(format!(
                "{}: {degenerate} zero-area triangle{} dropped (no ray can hit {})",
                path.display(),
                if degenerate == 1 { "" } else { "s" },
                if degenerate == 1 { "it" } else { "them" }
            ));
        }
        mesh.degenerate_skipped = degenerate;
        for p in missing_mtl.into_inner() {
            mesh.warnings
                .push(format!("{}: material library {p} not found; using the scene's mesh material", path.display()));
        }
        Ok((mesh, scan))
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions
            .iter()
            .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), &p| (lo.min(p), hi.max(p)))
    }

    /// The triangle's vertices.
    #[inline]
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        let t = self.indices[i];
        [self.positions[t[0] as usize], self.positions[t[1] as usize], self.positions[t[2] as usize]]
    }

    /// Unit geometric normal of triangle `i` (counter-clockwise winding faces it); zero when the
    /// triangle is degenerate.
    pub fn geometric_normal(&self, i: usize) -> Vec3 {
        let [a, b, c] = self.triangle(i);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// Shading normal at barycentrics `(u, v)` of triangle `i`: interpolated from the file's
    /// normals when it has them (falling back to the geometric normal if they cancel out).
    pub fn shading_normal(&self, i: usize, u: f32, v: f32) -> Vec3 {
        if let Some(n) = &self.normals {
            let t = self.indices[i];
            let s = (1.0 - u - v) * n[t[0] as usize] + u * n[t[1] as usize] + v * n[t[2] as usize];
            let s = s.normalize_or_zero();
            if s != Vec3::ZERO {
                return s;
            }
        }
        self.geometric_normal(i)
    }

    /// Writes the mesh as OBJ text (`v`, optional `vn`, `f` with 1-based indices), with fixed
    /// formatting so that the same mesh always gives the same bytes.
    pub fn to_obj_string(&self, header: &str) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        for line in header.lines() {
            let _ = writeln!(s, "# {line}");
        }
        for p in &self.positions {
            let _ = writeln!(s, "v {:.6} {:.6} {:.6}", p.x, p.y, p.z);
        }
        if let Some(n) = &self.normals {
            for v in n {
                let _ = writeln!(s, "vn {:.6} {:.6} {:.6}", v.x, v.y, v.z);
            }
            for t in &self.indices {
                let (a, b, c) = (t[0] + 1, t[1] + 1, t[2] + 1);
                let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
            }
        } else {
            for t in &self.indices {
                let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
            }
        }
        s
    }
}
