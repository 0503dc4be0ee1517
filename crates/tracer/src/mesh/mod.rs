//! Triangle meshes and OBJ loading (cold code: allocates, returns `Result`).
//!
//! Every group and object of an OBJ file becomes one mesh, as the paper treats a mesh as one
//! object. Loading uses `tobj` with `triangulate` and `single_index` (quads and n-gons are
//! fan-triangulated from their first corner, with a warning for those that are not convex or not
//! flat; negative indices are resolved by tobj). Per-vertex normals from the file give smooth
//! shading when every part of the file has them; otherwise shading uses the geometric (flat)
//! normal of each triangle. Files are read through [`read_mesh_file`] only: regular files, capped
//! in size ([`MAX_MESH_BYTES`], [`MAX_MTL_BYTES`]).

use glam::Vec3;
use std::cell::RefCell;
use std::collections::HashMap;
use std::io::{BufReader, Read};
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
    /// Things worth telling the user that did not stop the load (missing mtllib, ...), at most
    /// [`MAX_WARNINGS`] and a last one that counts the rest.
    pub warnings: Vec<String>,
    /// Zero-area triangles the loader dropped (they can never be hit; see [`Mesh::load_obj`]).
    pub degenerate_skipped: usize,
}

/// Largest coordinate magnitude a mesh may have. The Möller–Trumbore test multiplies three
/// coordinate differences (`t = e2 · ((o - a) × e1) / det`), so coordinates beyond about
/// 6.9e12 overflow single precision (3.4e38); 1e12 keeps a margin.
pub const MAX_COORDINATE: f32 = 1e12;

/// Below this bounding radius (half the bounding box's diagonal) a mesh loads with a warning:
/// the triangle tests form products of three lengths (`e2 · ((o - v0) × e1)`), which leave
/// single precision's normal range near 1e-38, so hits are lost. Measured by rendering (96 x 72,
/// the default scene, modes none, distance, sphere, bvh and angle, both triangle tests) a
/// 576-triangle torus and a 1,998,000-triangle sphere (bvh only) scaled by 10^k against their
/// unit-scale images: every primary hit kept and at most 0.3 % of pixels changed (rounding of the
/// scaled numbers) for radii from 1.7e-12 (sphere) and 2e-13 (torus) up to the [`MAX_COORDINATE`]
/// limit; at 1.7e-13 (sphere) and 2e-14 (torus) primary hits differ and 5 to 8 % of pixels
/// (tests/limits.rs keeps the torus part). 1e-11 keeps a margin of 6 over the finer mesh. There is
/// no upper radius limit: [`MAX_COORDINATE`] refuses the files first, and up to it the renders
/// were right.
pub const MIN_RELIABLE_RADIUS: f32 = 1e-11;

/// Below this bounding radius a mesh is refused: in the measurements of
/// [`MIN_RELIABLE_RADIUS`] no ray hit the mesh at all from 1.7e-14 (sphere) and 2e-15 (torus).
pub const MIN_RENDERABLE_RADIUS: f32 = 1e-14;

/// The most bytes read from an OBJ file. The loader's peak memory is about 6 times the file
/// (tests/obj_corpus.rs: a 10-million-line file of 210 MB peaks at 1.2 GB), so 2 GiB, about 90
/// million lines or a 30-million-triangle mesh, needs some 12 GB: more than the largest mesh
/// here (2 million triangles) by far, and what a benchmark machine can still hold. The cap turns
/// a device such as `/dev/zero`, or a wrong file, into an error instead of an out-of-memory.
pub const MAX_MESH_BYTES: u64 = 2 << 30;

/// The most bytes read from an `mtllib` file. A material library is a few hundred bytes per
/// material, and the renderer does not use it (the scene gives the mesh its material; the file
/// is only read to report a broken one), so 64 MiB only guards against devices and mistakes.
pub const MAX_MTL_BYTES: u64 = 64 << 20;

/// The most warnings kept per mesh; the rest are counted in one more ("and 12 more warnings").
/// Warnings are already one per kind, but a file can hold any number of unknown keywords.
pub const MAX_WARNINGS: usize = 20;

/// Why a mesh could not be loaded. Every variant names the file, and each message states its
/// cause once (no variant has an error `source`, so `{:#}` chains do not print it again).
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The operating system refused (`what`: "mesh file", "material library").
    #[error("{path}: cannot read {what}: {err}")]
    Io { path: PathBuf, what: &'static str, err: std::io::Error },
    /// Not a regular file (a folder, a FIFO, a device) or over the size cap.
    #[error("{path}: {what} {msg}")]
    NotAFile { path: PathBuf, what: &'static str, msg: String },
    #[error("{path}: not a valid OBJ file: {msg}")]
    Parse { path: PathBuf, msg: String },
    /// tobj refused a file the line check passed (a bug of the line check: it should not happen).
    #[error(
        "{path}: not a valid OBJ file: tobj, the OBJ reader, says \"{msg}\" where the line check found nothing wrong"
    )]
    Tobj { path: PathBuf, msg: String },
    #[error("{path}:{line}: {msg}")]
    Line { path: PathBuf, line: usize, msg: String },
    #[error("{path}: the mesh has no faces (an OBJ needs `f` lines; {vertices} vertices were read{why})")]
    Empty { path: PathBuf, vertices: usize, why: String },
    #[error("{path}: vertex {index} (counting from 0) has a non-finite coordinate ({value})")]
    NonFinite { path: PathBuf, index: usize, value: String },
    #[error(
        "{path}: vertex {index} (counting from 0) ({value}) is beyond ±{MAX_COORDINATE:e}, \
         where single-precision triangle tests overflow"
    )]
    TooLarge { path: PathBuf, index: usize, value: String },
    #[error("{path}: face {face} references vertex {index}, but the file has {count} vertices")]
    BadIndex { path: PathBuf, face: usize, index: u32, count: usize },
    #[error(
        "{path}: the mesh's bounding radius {radius:e} is below {MIN_RENDERABLE_RADIUS:e}: at that scale the \
         single-precision triangle tests underflow and no ray hits it; rescale the mesh (by 1e6, say)"
    )]
    TooSmall { path: PathBuf, radius: f32 },
    #[error("{name}: {msg}")]
    Invalid { name: String, msg: String },
}

/// The whole of a regular file of at most `max_bytes` bytes; `what` names it in messages ("mesh
/// file", "material library"). A folder, a FIFO (which would block for ever), a socket or a
/// device (`/dev/zero` never ends) is refused before anything is read, and at most
/// `max_bytes + 1` bytes are read, so a file that grows while it is read is refused too.
pub fn read_mesh_file(path: &Path, what: &'static str, max_bytes: u64) -> Result<Vec<u8>, MeshError> {
    let refuse = |msg: String| MeshError::NotAFile { path: path.to_path_buf(), what, msg };
    let io = |err| MeshError::Io { path: path.to_path_buf(), what, err };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(refuse("is a folder, not a file".into()));
    }
    if !meta.is_file() {
        return Err(refuse("is not a regular file (a FIFO, socket or device)".into()));
    }
    if meta.len() > max_bytes {
        return Err(refuse(format!("is {} bytes, over the limit of {}", meta.len(), bytes_shown(max_bytes))));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path).and_then(|f| f.take(max_bytes + 1).read_to_end(&mut bytes)).map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(refuse(format!("grew past the limit of {} while it was read", bytes_shown(max_bytes))));
    }
    Ok(bytes)
}

/// `2 GiB`, `64 MiB` or `1000 bytes`.
fn bytes_shown(n: u64) -> String {
    match n {
        n if n >= 1 << 30 && n.is_multiple_of(1 << 30) => format!("{} GiB", n >> 30),
        n if n >= 1 << 20 && n.is_multiple_of(1 << 20) => format!("{} MiB", n >> 20),
        n => format!("{n} bytes"),
    }
}

/// At most [`MAX_WARNINGS`] warnings, the last of them counting the ones left out.
fn cap_warnings(path: &Path, mut w: Vec<String>) -> Vec<String> {
    if w.len() > MAX_WARNINGS {
        let more = w.len() - (MAX_WARNINGS - 1);
        w.truncate(MAX_WARNINGS - 1);
        w.push(format!("{}: and {more} more warnings", path.display()));
    }
    w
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
    /// The file is read with [`read_mesh_file`] (a regular file of at most [`MAX_MESH_BYTES`]).
    /// The text is checked line by line first ([`obj::check_obj`]), so a bad file is
    /// reported with its line. Things a surface ray tracer ignores load with a warning and a count:
    /// faces of one or two vertices, `l` and `p` elements, unsupported keywords, unreferenced
    /// vertices, a missing `mtllib` file, texture-coordinate and normal indices that name nothing
    /// (dropped), non-convex or bent faces of four corners or more (split as a fan regardless),
    /// a mesh too small for reliable single-precision tests ([`MIN_RELIABLE_RADIUS`]), and
    /// zero-area triangles, which are dropped (no ray can hit them, and keeping them would only
    /// add tests).
    pub fn load_obj(path: impl AsRef<Path>) -> Result<Mesh, MeshError> {
        let path = path.as_ref();
        let bytes = read_mesh_file(path, "mesh file", MAX_MESH_BYTES)?;
        Self::load_obj_bytes(path, &bytes).map(|(mesh, _)| mesh)
    }

    /// [`Mesh::load_obj`] on bytes already read; `path` names them in messages and locates
    /// `mtllib` files. Also returns the line check's scan (the file's own vertex list).
    pub fn load_obj_bytes(path: &Path, bytes: &[u8]) -> Result<(Mesh, ObjScan), MeshError> {
        let scan = check_obj(path, bytes)?;
        let (models, mtl_warnings) = read_with_tobj(path, &scan, bytes)?;
        let (mesh, degenerate) = Self::from_models(path, &scan, &models)?;
        let mut mesh = mesh;
        let radius = mesh.bounding_radius();
        if radius < MIN_RENDERABLE_RADIUS {
            return Err(MeshError::TooSmall { path: path.to_path_buf(), radius });
        }
        let mut warnings = Vec::new();
        if radius < MIN_RELIABLE_RADIUS {
            warnings.push(format!(
                "{}: the mesh's bounding radius {radius:e} is below {MIN_RELIABLE_RADIUS:e}: single-precision \
                 triangle tests lose hits at this scale, so the image and counters are not reliable; rescale \
                 the mesh (by 1e6, say)",
                path.display()
            ));
        }
        warnings.extend(scan.warnings(path));
        if degenerate > 0 {
            warnings.push(format!(
                "{}: {degenerate} zero-area triangle{} dropped (no ray can hit {})",
                path.display(),
                if degenerate == 1 { "" } else { "s" },
                if degenerate == 1 { "it" } else { "them" }
            ));
        }
        warnings.extend(mtl_warnings);
        mesh.warnings = cap_warnings(path, warnings);
        mesh.degenerate_skipped = degenerate;
        Ok((mesh, scan))
    }

    /// One mesh from tobj's models, without zero-area triangles (counted in the second value).
    fn from_models(path: &Path, scan: &ObjScan, models: &[tobj::Model]) -> Result<(Mesh, usize), MeshError> {
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut all_have_normals = true;
        let mut indices = Vec::new();
        let mut degenerate = 0;
        for m in models {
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
        let mesh = Mesh::from_parts(name, positions, normals, indices).map_err(|e| match e {
            MeshError::Empty { .. } => {
                let mut why = String::new();
                if scan.short_faces.count > 0 {
                    why += &format!("; faces with fewer than three vertices skipped: {}", scan.short_faces.count);
                }
                if degenerate > 0 {
                    why += &format!("; zero-area triangles dropped: {degenerate}");
                }
                MeshError::Empty { path: path.to_path_buf(), vertices: scan.positions.len(), why }
            }
            other => other,
        })?;
        Ok((mesh, degenerate))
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

    /// Half the diagonal of the bounding box (the default scene's unit of length).
    pub fn bounding_radius(&self) -> f32 {
        let (lo, hi) = self.bounds();
        0.5 * (hi - lo).length()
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
        unit_normal((b - a).cross(c - a))
    }

    /// Shading normal at barycentrics `(u, v)` of triangle `i`: interpolated from the file's
    /// normals when it has them (falling back to the geometric normal if they cancel out).
    pub fn shading_normal(&self, i: usize, u: f32, v: f32) -> Vec3 {
        self.interpolated_normal(i, u, v).unwrap_or_else(|| self.geometric_normal(i))
    }

    /// The geometric and the shading normal of triangle `i` at `(u, v)`, as
    /// [`Mesh::geometric_normal`] and [`Mesh::shading_normal`] give them, with the geometric
    /// normal computed once (the shading normal falls back to it).
    #[inline]
    pub fn normals(&self, i: usize, u: f32, v: f32) -> (Vec3, Vec3) {
        let ng = self.geometric_normal(i);
        (ng, self.interpolated_normal(i, u, v).unwrap_or(ng))
    }

    /// The file's normals interpolated at `(u, v)` and normalised; `None` without normals or
    /// where they cancel out.
    #[inline]
    fn interpolated_normal(&self, i: usize, u: f32, v: f32) -> Option<Vec3> {
        let n = self.normals.as_ref()?;
        let t = self.indices[i];
        let s = (1.0 - u - v) * n[t[0] as usize] + u * n[t[1] as usize] + v * n[t[2] as usize];
        let s = s.normalize_or_zero();
        (s != Vec3::ZERO).then_some(s)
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

/// `n` normalised, also when its squared length leaves f32's normal range: a cross product of
/// sides below about 1e-10 or above 1e10 squares to below 1.2e-38 or above 3.4e38, which
/// `normalize_or_zero` turns into a zero (or a wrong) normal, and the shading with it (measured:
/// 830 of 6,912 pixels changed at a torus radius of 2e-11 or 2e11). Such an `n` is divided by its
/// largest component first. A squared length in range takes exactly `normalize_or_zero`, so every
/// ordinary mesh shades bit for bit as before.
#[inline]
fn unit_normal(n: Vec3) -> Vec3 {
    if n.length_squared().is_normal() {
        return n.normalize_or_zero();
    }
    let m = n.abs().max_element();
    if m > 0.0 && m.is_finite() { (n / m).normalize_or_zero() } else { Vec3::ZERO }
}

/// tobj's pass over the checked text (rewritten where [`ObjScan::tobj_text`] says so), with
/// triangulation and one index per vertex. `mtllib` files are read with [`read_mesh_file`]
/// (each once, however often the file names it); what is wrong with one becomes a warning, as the
/// renderer does not use materials. An error here is one the line check cannot see: an index
/// defined only after the `o`, `g` or `usemtl` that ends its face's group (given with the face's
/// line), or a bug of the line check ([`MeshError::Tobj`]).
fn read_with_tobj(path: &Path, scan: &ObjScan, bytes: &[u8]) -> Result<(Vec<tobj::Model>, Vec<String>), MeshError> {
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let libraries: RefCell<HashMap<PathBuf, tobj::MTLLoadResult>> = RefCell::new(HashMap::new());
    let warnings = RefCell::new(Vec::new());
    let text = scan.tobj_text(bytes);
    let loaded = tobj::load_obj_buf(&mut BufReader::new(&text[..]), &opts, |mtl: &Path| {
        let p = base.join(mtl);
        if let Some(r) = libraries.borrow().get(&p) {
            return r.clone();
        }
        let obj = path.display();
        let r = match read_mesh_file(&p, "material library", MAX_MTL_BYTES) {
            Ok(b) => tobj::load_mtl_buf(&mut BufReader::new(b.as_slice())).inspect_err(|e| {
                warnings.borrow_mut().push(format!(
                    "{obj}: material library {} is not valid MTL ({e}); using the scene's mesh material",
                    p.display()
                ))
            }),
            Err(MeshError::Io { err, .. }) if err.kind() == std::io::ErrorKind::NotFound => {
                let msg = format!("{obj}: material library {} not found; using the scene's mesh material", p.display());
                warnings.borrow_mut().push(msg);
                Err(tobj::LoadError::OpenFileFailed)
            }
            Err(e) => {
                warnings.borrow_mut().push(format!("{obj}: {e}; using the scene's mesh material"));
                Err(tobj::LoadError::OpenFileFailed)
            }
        };
        libraries.borrow_mut().insert(p, r.clone());
        r
    });
    match loaded {
        Ok((models, _materials)) => Ok((models, warnings.into_inner())),
        Err(e) => Err(tobj_error(path, scan, e)),
    }
}

/// A tobj error as a message with a line where the scan knows one.
fn tobj_error(path: &Path, scan: &ObjScan, e: tobj::LoadError) -> MeshError {
    use tobj::LoadError as L;
    let kind = match e {
        L::FaceVertexOutOfBounds | L::FaceColorOutOfBounds => Some(0),
        L::FaceTexCoordOutOfBounds => Some(1),
        L::FaceNormalOutOfBounds => Some(2),
        _ => None,
    };
    match kind.and_then(|k| scan.crossing[k].map(|c| (k, c))) {
        Some((k, (index, line, boundary, key))) => {
            let (what, whats) =
                [("vertex", "vertices"), ("texture coordinate", "texture coordinates"), ("normal", "normals")][k];
            MeshError::Line {
                path: path.to_path_buf(),
                line,
                msg: format!(
                    "a face uses {what} {index}, which the file defines only after the `{key}` on line {boundary}; \
                     the OBJ reader (tobj) resolves a group's indices where the group ends, so define {whats} \
                     before the faces that use them"
                ),
            }
        }
        None => MeshError::Tobj { path: path.to_path_buf(), msg: e.to_string() },
    }
}
