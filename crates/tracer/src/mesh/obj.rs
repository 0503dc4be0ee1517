//! A line-by-line check of OBJ text before `tobj` reads it (cold code).
//!
//! `tobj` parses well-formed files well but says little about bad ones ("face parse error",
//! without a line). This pass finds every problem it can with its line number, so that a user
//! with a broken file is told where to look, and it counts what the loader ignores (two-vertex
//! faces, `l` and `p` elements, unsupported keywords, unreferenced vertices) so that those become
//! warnings with counts rather than silent changes.
//!
//! It is also the one place the file's own vertex list is read (`stats` reports vertices as the
//! file lists them; `tobj`'s `single_index` may split a vertex that carries two normals).

use glam::Vec3;
use std::path::Path;
use std::str::SplitAsciiWhitespace;

use super::{MAX_COORDINATE, MeshError};

/// What the check learnt about a file that passed it.
#[derive(Clone, Debug, Default)]
pub struct ObjScan {
    /// The `v` positions in file order.
    pub positions: Vec<Vec3>,
    /// Per `v` line: does some face corner use it.
    pub referenced: Vec<bool>,
    /// `f` lines with at least three corners.
    pub faces: usize,
    /// `f` lines with one or two corners (no triangle; skipped).
    pub short_faces: usize,
    /// `l` (line) and `p` (point) elements, which a ray tracer of surfaces ignores.
    pub lines: usize,
    pub points: usize,
    /// Keywords the loader does not use (`vp`, `curv`, `cstype`, ...), with their line counts, in
    /// the order first seen.
    pub unsupported: Vec<(String, usize)>,
}

impl ObjScan {
    pub fn unreferenced(&self) -> usize {
        self.referenced.iter().filter(|r| !**r).count()
    }

    /// One warning per kind of thing the loader ignored, with its count.
    pub fn warnings(&self, path: &Path) -> Vec<String> {
        let p = path.display();
        let mut w = Vec::new();
        let plural = |n: usize, one: &str, many: &str| if n == 1 { format!("1 {one}") } else { format!("{n} {many}") };
        if self.short_faces > 0 {
            w.push(format!(
                "{p}: {} skipped (a face needs three)",
                plural(self.short_faces, "face with fewer than three vertices", "faces with fewer than three vertices")
            ));
        }
        if self.lines > 0 {
            w.push(format!(
                "{p}: {} ignored (a ray tracer of surfaces draws no lines)",
                plural(self.lines, "`l` element", "`l` elements")
            ));
        }
        if self.points > 0 {
            w.push(format!(
                "{p}: {} ignored (a ray tracer of surfaces draws no points)",
                plural(self.points, "`p` element", "`p` elements")
            ));
        }
        for (k, n) in &self.unsupported {
            w.push(format!("{p}: {} with the unsupported keyword `{k}` ignored", plural(*n, "line", "lines")));
        }
        let u = self.unreferenced();
        if u > 0 && self.faces > 0 {
            w.push(format!("{p}: {} that no face uses", plural(u, "vertex", "vertices")));
        }
        w
    }
}

/// Keywords that carry no geometry for us but are normal in OBJ files.
const HARMLESS: &[&str] = &["o", "g", "s", "mtllib", "usemtl", "vt", "vn"];

fn err(path: &Path, line: usize, msg: impl Into<String>) -> MeshError {
    MeshError::Line { path: path.to_path_buf(), line, msg: msg.into() }
}

/// One index field of a face corner: `Ok(None)` when empty (as the `vt` in `1//3`).
fn index_field(s: &str) -> Result<Option<i64>, String> {
    if s.is_empty() {
        return Ok(None);
    }
    s.parse::<i64>().map(Some).map_err(|_| format!("`{s}` is not a whole number"))
}

/// Resolves a 1-based or negative (relative) OBJ index against `count` elements defined so far.
/// Positive indices may point forward (some exporters do that; `tobj` accepts it), so they are only
/// checked against the file's final count, by the caller.
fn resolve(i: i64, count: usize, what: &str) -> Result<i64, String> {
    match i {
        0 => Err(format!("{what} index 0 is invalid (OBJ indices start at 1; negative ones count back)")),
        i if i < 0 => {
            let r = count as i64 + i;
            if r < 0 {
                Err(format!("{what} index {i} points before the first {what} ({count} defined so far)"))
            } else {
                Ok(r)
            }
        }
        i => Ok(i - 1),
    }
}

/// Checks OBJ bytes; on success returns the scan, otherwise the first problem with its line.
pub fn check_obj(path: &Path, bytes: &[u8]) -> Result<ObjScan, MeshError> {
    let mut check = Check::new(path);
    for (n, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        check.line(n + 1, raw)?;
    }
    check.finish(bytes)
}

/// What [`check_obj`] carries from line to line.
struct Check<'a> {
    path: &'a Path,
    scan: ObjScan,
    nvt: usize,
    nvn: usize,
    /// Largest positive index of each kind and the line that used it (checked at the end).
    max_pos: [(i64, usize); 3],
    refs: Vec<i64>,
    saw_geometry: bool,
    /// Whether the first `v` line had vertex colours, and its line (tobj needs all or none).
    colours: Option<(bool, usize)>,
}

impl<'a> Check<'a> {
    fn new(path: &'a Path) -> Self {
        Check {
            path,
            scan: ObjScan::default(),
            nvt: 0,
            nvn: 0,
            max_pos: [(0i64, 0usize); 3],
            refs: Vec::new(),
            saw_geometry: false,
            colours: None,
        }
    }

    /// One line of the file, `line_no` counting from 1.
    fn line(&mut self, line_no: usize, raw: &[u8]) -> Result<(), MeshError> {
        let path = self.path;
        if raw.contains(&0) {
            return Err(err(path, line_no, "holds a NUL byte: this is a binary file, not OBJ text"));
        }
        let Ok(text) = std::str::from_utf8(raw) else {
            return Err(err(path, line_no, "is not UTF-8 text: this looks like a binary file, not an OBJ"));
        };
        let text = text.trim();
        if text.is_empty() || text.starts_with('#') {
            return Ok(());
        }
        let mut it = text.split_ascii_whitespace();
        let key = it.next().unwrap_or_default();
        match key {
            "v" => self.vertex(line_no, it)?,
            "vt" => self.nvt += 1,
            "vn" => self.normal(line_no, it)?,
            "f" => self.face(line_no, it)?,
            "l" => self.scan.lines += 1,
            "p" => self.scan.points += 1,
            k if HARMLESS.contains(&k) => {}
            k => match self.scan.unsupported.iter_mut().find(|(u, _)| u == k) {
                Some((_, c)) => *c += 1,
                None => self.scan.unsupported.push((k.chars().take(24).collect(), 1)),
            },
        }
        Ok(())
    }

    /// A `v` line after its keyword.
    fn vertex(&mut self, line_no: usize, mut it: SplitAsciiWhitespace<'_>) -> Result<(), MeshError> {
        let path = self.path;
        let mut c = [0.0f32; 3];
        for (k, slot) in c.iter_mut().enumerate() {
            let Some(tok) = it.next() else {
                return Err(err(path, line_no, format!("`v` needs 3 coordinates, found {k} (truncated line?)")));
            };
            *slot = coordinate(path, line_no, tok)?;
        }
        // A fourth value (w) or three more (vertex colours) may follow; they must be numbers.
        let rest: Vec<&str> = it.collect();
        if let Some(tok) = rest.iter().find(|t| t.parse::<f32>().is_err()) {
            return Err(err(path, line_no, format!("`v` has a value `{tok}` that is not a number")));
        }
        if !matches!(rest.len(), 0 | 1 | 3) {
            return Err(err(
                path,
                line_no,
                format!("`v` has {} values; OBJ allows 3 (x y z), 4 (x y z w) or 6 (x y z r g b)", 3 + rest.len()),
            ));
        }
        let coloured = rest.len() == 3;
        match self.colours {
            None => self.colours = Some((coloured, line_no)),
            Some((first, first_line)) if first != coloured => {
                let (with, without) = if coloured { (line_no, first_line) } else { (first_line, line_no) };
                return Err(err(
                    path,
                    line_no,
                    format!(
                        "vertex colours on some `v` lines only (line {with} has r g b, line {without} has \
                         none); give them on every `v` line or on none"
                    ),
                ));
            }
            Some(_) => {}
        }
        self.scan.positions.push(Vec3::from_array(c));
        self.saw_geometry = true;
        Ok(())
    }

    /// A `vn` line after its keyword.
    fn normal(&mut self, line_no: usize, it: SplitAsciiWhitespace<'_>) -> Result<(), MeshError> {
        let path = self.path;
        let vals: Vec<&str> = it.collect();
        if vals.len() < 3 {
            return Err(err(path, line_no, format!("`vn` needs 3 components, found {} (truncated line?)", vals.len())));
        }
        if let Some(tok) = vals.iter().find(|t| t.parse::<f32>().map(|x| !x.is_finite()).unwrap_or(true)) {
            return Err(err(path, line_no, format!("`vn` component `{tok}` is not a finite number")));
        }
        self.nvn += 1;
        Ok(())
    }

    /// An `f` line after its keyword.
    fn face(&mut self, line_no: usize, it: SplitAsciiWhitespace<'_>) -> Result<(), MeshError> {
        let path = self.path;
        self.saw_geometry = true;
        let mut corners = 0;
        for corner in it {
            corners += 1;
            let mut fields = corner.split('/');
            let counts = [self.scan.positions.len(), self.nvt, self.nvn];
            for (kind, what) in ["vertex", "texture coordinate", "normal"].iter().enumerate() {
                let field = fields.next().unwrap_or_default();
                let parsed =
                    index_field(field).map_err(|m| err(path, line_no, format!("face corner `{corner}`: {m}")))?;
                let Some(i) = parsed else {
                    if kind == 0 {
                        return Err(err(path, line_no, format!("face corner `{corner}` has no vertex index")));
                    }
                    continue;
                };
                let r = resolve(i, counts[kind], what)
                    .map_err(|m| err(path, line_no, format!("face corner `{corner}`: {m}")))?;
                if i > 0 && i > self.max_pos[kind].0 {
                    self.max_pos[kind] = (i, line_no);
                }
                if kind == 0 {
                    self.refs.push(r);
                }
            }
            if fields.next().is_some() {
                return Err(err(path, line_no, format!("face corner `{corner}` has more than three fields")));
            }
        }
        if corners < 3 {
            self.scan.short_faces += 1;
        } else {
            self.scan.faces += 1;
        }
        Ok(())
    }

    /// The checks that need the whole file: not empty, some geometry, indices within the counts.
    fn finish(self, bytes: &[u8]) -> Result<ObjScan, MeshError> {
        let Check { path, mut scan, nvt, nvn, max_pos, refs, saw_geometry, .. } = self;
        if bytes.trim_ascii().is_empty() {
            return Err(MeshError::Parse { path: path.to_path_buf(), msg: "the file is empty".into() });
        }
        if !saw_geometry {
            return Err(MeshError::Parse {
                path: path.to_path_buf(),
                msg: "no `v` or `f` lines at all: this is not an OBJ mesh".into(),
            });
        }
        let counts = [scan.positions.len(), nvt, nvn];
        for (kind, (what, whats)) in
            [("vertex", "vertices"), ("texture coordinate", "texture coordinates"), ("normal", "normals")]
                .iter()
                .enumerate()
        {
            let (i, line) = max_pos[kind];
            if i as usize > counts[kind] {
                return Err(err(
                    path,
                    line,
                    format!("a face uses {what} {i}, but the file has {} {whats}", counts[kind]),
                ));
            }
        }
        scan.referenced = vec![false; scan.positions.len()];
        for r in refs {
            scan.referenced[r as usize] = true;
        }
        Ok(scan)
    }
}

/// One `v` coordinate: a finite f32 within [`MAX_COORDINATE`].
fn coordinate(path: &Path, line_no: usize, tok: &str) -> Result<f32, MeshError> {
    let x: f32 = tok.parse().map_err(|_| err(path, line_no, format!("`v` coordinate `{tok}` is not a number")))?;
    if !x.is_finite() {
        return Err(err(path, line_no, format!("`v` coordinate `{tok}` is not a finite single-precision number")));
    }
    if x.abs() > MAX_COORDINATE {
        return Err(err(
            path,
            line_no,
            format!(
                "`v` coordinate {tok} is beyond ±{MAX_COORDINATE:e}: the single-precision triangle test \
                 multiplies three coordinates and would overflow; rescale the mesh"
            ),
        ));
    }
    Ok(x)
}
