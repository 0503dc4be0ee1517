//! A line-by-line check of OBJ text before `tobj` reads it (cold code).
//!
//! `tobj` parses well-formed files well but says little about bad ones ("face parse error",
//! without a line). This pass finds every problem it can with its line number, so that a user
//! with a broken file is told where to look, and it counts what the loader ignores (two-vertex
//! faces, `l` and `p` elements, unsupported keywords, unreferenced vertices) so that those become
//! warnings with counts and the first line rather than silent changes.
//!
//! It checks everything `tobj`'s own pass would refuse, with the same tokenising (any Unicode
//! blank separates tokens, as in `str::split_whitespace`), so that a file that passes is read by
//! `tobj` without an error. Valid OBJ that `tobj` would refuse or misread is handed to it
//! rewritten ([`ObjScan::tobj_text`]; the file is copied only when a line needs it): a leading
//! UTF-8 byte-order mark is skipped, `vt u` gets its `v`, a tab after `usemtl` or `mtllib`
//! becomes a space, `l` elements are blanked (tobj would make a triangle fan of a polyline of
//! three points or more), and texture-coordinate and normal indices that name nothing the file
//! has (as broken exporters write `f 1//5` with no `vn` lines) are dropped from their corner.
//!
//! It is also the one place the file's own vertex list is read (`stats` reports vertices as the
//! file lists them; `tobj`'s `single_index` may split a vertex that carries two normals).

use glam::{DVec3, Vec3};
use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;
use std::str::SplitWhitespace;

use super::{MAX_COORDINATE, MeshError};

/// Keywords quoted in messages are cut to this many characters, so that a file of long junk
/// words gives short lines.
pub const MAX_KEYWORD_CHARS: usize = 32;

/// A face of four or more corners whose corners lie farther than this fraction of its size (the
/// largest distance from its centroid to a corner) from its plane is reported as not flat: below
/// 1 % the two ways of splitting a quad differ by less than a pixel at the default framing.
pub const NON_PLANAR_TOLERANCE: f64 = 1e-2;

/// How many lines had something, and the first of them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    pub count: usize,
    /// 1-based; meaningful when `count > 0`.
    pub first_line: usize,
}

impl Tally {
    fn add(&mut self, line: usize) {
        if self.count == 0 {
            self.first_line = line;
        }
        self.count += 1;
    }
}

/// Face lines whose corners name a texture coordinate or normal the file does not have.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Dangling {
    pub lines: Tally,
    /// The first such index as written, and how many of that kind the file has.
    pub first_index: i64,
    pub available: usize,
}

/// What the check learnt about a file that passed it.
#[derive(Clone, Debug, Default)]
pub struct ObjScan {
    /// The `v` positions in file order (divided by `w` where the line has one, as tobj does).
    pub positions: Vec<Vec3>,
    /// Per `v` line: does some face corner use it.
    pub referenced: Vec<bool>,
    /// `f` lines with at least three corners.
    pub faces: usize,
    /// `f` lines with one or two corners (no triangle; skipped).
    pub short_faces: Tally,
    /// `l` (line) and `p` (point) elements, which a ray tracer of surfaces ignores.
    pub lines: Tally,
    pub points: Tally,
    /// Keywords the loader does not use (`vp`, `curv`, `cstype`, ...), cut to
    /// [`MAX_KEYWORD_CHARS`], with their lines, in the order first seen.
    pub unsupported: Vec<(String, Tally)>,
    /// `usemtl` and `mtllib` lines without a name (ignored).
    pub nameless: [Tally; 2],
    /// Dangling texture-coordinate (`[0]`) and normal (`[1]`) indices, dropped.
    pub dangling: [Dangling; 2],
    /// Faces of four or more corners that are not convex, or not flat, in their own plane: the
    /// fan tobj splits them into (from the first corner) may not follow their outline.
    pub non_convex: Tally,
    pub non_planar: Tally,
    /// Bytes of a leading byte-order mark, skipped.
    pub(crate) skip: usize,
    /// `(1-based line, replacement)` for the lines tobj must see rewritten, in line order.
    pub(crate) fixups: Vec<(usize, String)>,
    /// Per index kind (vertex, texture coordinate, normal): the first face that uses an index
    /// defined only after an `o`, `g` or `usemtl` line that may end the face's group, where tobj
    /// resolves the group's indices (`(index, face line, boundary line, boundary keyword)`).
    pub(crate) crossing: [Option<(i64, usize, usize, &'static str)>; 3],
}

impl ObjScan {
    pub fn unreferenced(&self) -> usize {
        self.referenced.iter().filter(|r| !**r).count()
    }

    /// The text to hand to tobj: the file itself, or, when some line must be rewritten (see the
    /// module header), a copy with those lines replaced. Line numbers are kept.
    pub fn tobj_text<'b>(&self, bytes: &'b [u8]) -> Cow<'b, [u8]> {
        let body = &bytes[self.skip.min(bytes.len())..];
        if self.fixups.is_empty() {
            return Cow::Borrowed(body);
        }
        let mut out = Vec::with_capacity(body.len());
        let mut fixups = self.fixups.iter().peekable();
        for (n, raw) in body.split(|&b| b == b'\n').enumerate() {
            if n > 0 {
                out.push(b'\n');
            }
            match fixups.peek() {
                Some((line, text)) if *line == n + 1 => {
                    out.extend_from_slice(text.as_bytes());
                    fixups.next();
                }
                _ => out.extend_from_slice(raw),
            }
        }
        Cow::Owned(out)
    }

    /// One warning per kind of thing the loader ignored or changed, with its count and first line.
    pub fn warnings(&self, path: &Path) -> Vec<String> {
        let p = path.display();
        let mut w = Vec::new();
        let n = |t: &Tally, one: &str, many: &str| {
            if t.count == 1 { format!("1 {one}") } else { format!("{} {many}", t.count) }
        };
        let first = |t: &Tally| format!("first on line {}", t.first_line);
        if self.short_faces.count > 0 {
            let what = "face with fewer than three vertices";
            let what_n = "faces with fewer than three vertices";
            let t = &self.short_faces;
            w.push(format!("{p}: {} skipped (a face needs three; {})", n(t, what, what_n), first(t)));
        }
        for (t, kw, what) in [(&self.lines, "l", "lines"), (&self.points, "p", "points")] {
            if t.count > 0 {
                let one = format!("`{kw}` element");
                let many = format!("`{kw}` elements");
                w.push(format!(
                    "{p}: {} ignored (a ray tracer of surfaces draws no {what}; {})",
                    n(t, &one, &many),
                    first(t)
                ));
            }
        }
        for (k, t) in &self.unsupported {
            w.push(format!("{p}: {} with the unsupported keyword `{k}` ignored ({})", n(t, "line", "lines"), first(t)));
        }
        for (t, kw, what) in
            [(&self.nameless[0], "usemtl", "material name"), (&self.nameless[1], "mtllib", "file name")]
        {
            if t.count > 0 {
                let one = format!("`{kw}` line");
                let many = format!("`{kw}` lines");
                w.push(format!("{p}: {} without a {what} ignored ({})", n(t, &one, &many), first(t)));
            }
        }
        for (d, what, whats, effect) in [
            (&self.dangling[0], "texture coordinate", "texture coordinates", "dropped (the renderer uses none)"),
            (&self.dangling[1], "normal", "normals", "dropped, and the mesh is shaded flat (geometric normals)"),
        ] {
            if d.lines.count > 0 {
                w.push(format!(
                    "{p}: {} a {what} index the file does not have (first on line {}: {what} {}, and the file \
                     has {} {whats}); those indices were {effect}",
                    n(&d.lines, "face line uses", "face lines use"),
                    d.lines.first_line,
                    d.first_index,
                    d.available,
                ));
            }
        }
        if self.non_convex.count > 0 {
            w.push(format!(
                "{p}: {} ({}) split as a fan of triangles from the first corner, which may not follow the \
                 outline; split them into triangles before loading",
                n(&self.non_convex, "non-convex face", "non-convex faces"),
                first(&self.non_convex)
            ));
        }
        if self.non_planar.count > 0 {
            w.push(format!(
                "{p}: {} not flat (a corner is off the face's plane by over {} % of its size; {}): split as a fan \
                 from the first corner, one of several shapes it could have",
                n(&self.non_planar, "face of four or more corners is", "faces of four or more corners are"),
                NON_PLANAR_TOLERANCE * 100.0,
                first(&self.non_planar)
            ));
        }
        let u = self.unreferenced();
        if u > 0 && self.faces > 0 {
            let t = Tally { count: u, first_line: 0 };
            w.push(format!("{p}: {} that no face uses", n(&t, "vertex", "vertices")));
        }
        w
    }
}

/// Keywords that carry no geometry for us but are normal in OBJ files.
const HARMLESS: &[&str] = &["o", "g", "s"];

fn err(path: &Path, line: usize, msg: impl Into<String>) -> MeshError {
    MeshError::Line { path: path.to_path_buf(), line, msg: msg.into() }
}

/// A keyword as messages quote it: at most [`MAX_KEYWORD_CHARS`] characters, control
/// characters shown as `?`.
fn shown(k: &str) -> String {
    let mut s: String = k.chars().take(MAX_KEYWORD_CHARS).map(|c| if c.is_control() { '?' } else { c }).collect();
    if k.chars().nth(MAX_KEYWORD_CHARS).is_some() {
        s.push('…');
    }
    s
}

/// One index field of a face corner: `Ok(None)` when empty (as the `vt` in `1//3`).
fn index_field(s: &str) -> Result<Option<i64>, String> {
    if s.is_empty() {
        return Ok(None);
    }
    s.parse::<i64>().map(Some).map_err(|e| match e.kind() {
        std::num::IntErrorKind::PosOverflow | std::num::IntErrorKind::NegOverflow => {
            format!("index `{}` is too large (an index is at most {})", shown(s), i64::MAX)
        }
        _ => format!("`{}` is not a whole number", shown(s)),
    })
}

/// Resolves a 1-based or negative (relative) OBJ vertex index against `count` vertices defined
/// so far. Positive indices may point forward (some exporters do that; `tobj` accepts it within a
/// group), so they are only checked against the file's final count, by the caller.
fn resolve(i: i64, count: usize) -> Result<i64, String> {
    match i {
        0 => Err("vertex index 0 is invalid (OBJ indices start at 1; negative ones count back)".into()),
        i if i < 0 => {
            let r = count as i64 + i;
            if r < 0 {
                Err(format!("vertex index {i} points before the first vertex ({count} defined so far)"))
            } else {
                Ok(r)
            }
        }
        i => Ok(i - 1),
    }
}

/// Whether a texture-coordinate or normal index names one of `limit` (the file's final count),
/// given `so_far` defined before its line (for negative indices).
fn attribute_ok(i: i64, so_far: usize, limit: usize) -> bool {
    if i < 0 { so_far as i64 + i >= 0 } else { i >= 1 && i as u64 <= limit as u64 }
}

/// Checks OBJ bytes; on success returns the scan, otherwise the first problem with its line.
pub fn check_obj(path: &Path, bytes: &[u8]) -> Result<ObjScan, MeshError> {
    let skip = if bytes.starts_with("\u{feff}".as_bytes()) { 3 } else { 0 };
    let body = &bytes[skip..];
    // Classic Mac OS line ends (a CR alone): the whole file would read as one line.
    let lone = |i: usize| body[i] == b'\r' && body.get(i + 1) != Some(&b'\n');
    let lone_crs = (0..body.len().saturating_sub(1)).filter(|&i| lone(i)).count();
    if lone_crs > 0 && lone_crs >= body.iter().filter(|&&b| b == b'\n').count() {
        let at = (0..body.len()).find(|&i| lone(i)).unwrap_or(0);
        let line = body[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        return Err(err(
            path,
            line,
            "ends its lines with a CR alone (classic Mac OS line ends); OBJ lines end with LF or CR LF: convert the \
             file (for example `tr '\\r' '\\n' < in.obj > out.obj`)",
        ));
    }
    let mut check = Check::new(path, body);
    let mut start = 0;
    for (n, raw) in body.split(|&b| b == b'\n').enumerate() {
        check.line(n + 1, start, raw)?;
        start += raw.len() + 1;
    }
    let mut scan = check.finish()?;
    scan.skip = skip;
    Ok(scan)
}

/// A face line to look at again at the end, when the final counts are known: it has a texture
/// coordinate or normal index that is invalid or not yet defined.
struct Review {
    line: usize,
    /// Byte range of the line in the body.
    start: usize,
    end: usize,
    /// Texture coordinates and normals defined before the line.
    so_far: [usize; 2],
}

/// What [`check_obj`] carries from line to line.
struct Check<'a> {
    path: &'a Path,
    body: &'a [u8],
    scan: ObjScan,
    nvt: usize,
    nvn: usize,
    /// Largest positive vertex index and the line that used it (checked at the end).
    max_pos: (i64, usize),
    refs: Vec<i64>,
    saw_geometry: bool,
    /// Whether the first `v` line had vertex colours, and its line (tobj needs all or none).
    colours: Option<(bool, usize)>,
    unsupported_index: HashMap<String, usize>,
    review: Vec<Review>,
    /// Since the last `o`, `g` or `usemtl`: whether a face came, and per index kind the largest
    /// index not yet defined where it was used, with its line.
    group_has_faces: bool,
    group_forward: [(i64, usize); 3],
    /// The corners of the current face, for the convexity test.
    corners: Vec<Vec3>,
}

impl<'a> Check<'a> {
    fn new(path: &'a Path, body: &'a [u8]) -> Self {
        Check {
            path,
            body,
            scan: ObjScan::default(),
            nvt: 0,
            nvn: 0,
            max_pos: (0, 0),
            refs: Vec::new(),
            saw_geometry: false,
            colours: None,
            unsupported_index: HashMap::new(),
            review: Vec::new(),
            group_has_faces: false,
            group_forward: [(0, 0); 3],
            corners: Vec::new(),
        }
    }

    /// One line of the file, `line_no` counting from 1, starting at byte `start` of the body.
    fn line(&mut self, line_no: usize, start: usize, raw: &[u8]) -> Result<(), MeshError> {
        let path = self.path;
        if raw.contains(&0) {
            return Err(err(path, line_no, "holds a NUL byte: this is a binary file, not OBJ text"));
        }
        let Ok(raw_text) = std::str::from_utf8(raw) else {
            return Err(err(path, line_no, "is not UTF-8 text: this looks like a binary file, not an OBJ"));
        };
        let text = raw_text.trim();
        if text.is_empty() || text.starts_with('#') {
            return Ok(());
        }
        let mut it = text.split_whitespace();
        let key = it.next().unwrap_or_default();
        match key {
            "v" => self.vertex(line_no, it)?,
            "vt" => self.texcoord(line_no, it)?,
            "vn" => self.normal(line_no, it)?,
            "f" => self.face(line_no, start, start + raw.len(), it)?,
            "l" => {
                self.scan.lines.add(line_no);
                self.scan.fixups.push((line_no, String::new()));
            }
            "p" => self.scan.points.add(line_no),
            "usemtl" | "mtllib" => {
                self.end_group(line_no, if key == "usemtl" { "usemtl" } else { "mtllib" });
                self.name_line(line_no, key, raw_text.trim_end_matches('\r'), text[key.len()..].trim());
            }
            "o" | "g" => self.end_group(line_no, if key == "o" { "o" } else { "g" }),
            k if HARMLESS.contains(&k) => {}
            k => {
                let k = shown(k);
                match self.unsupported_index.get(&k) {
                    Some(&i) => self.scan.unsupported[i].1.add(line_no),
                    None => {
                        self.unsupported_index.insert(k.clone(), self.scan.unsupported.len());
                        let mut t = Tally::default();
                        t.add(line_no);
                        self.scan.unsupported.push((k, t));
                    }
                }
            }
        }
        Ok(())
    }

    /// A `usemtl` or `mtllib` line: tobj takes the name after the line's first space, so a line
    /// that does not read `keyword name` is rewritten to that; one without a name is blanked
    /// (tobj refuses a `usemtl` without one).
    fn name_line(&mut self, line_no: usize, key: &str, raw: &str, name: &str) {
        if name.is_empty() {
            self.scan.nameless[usize::from(key == "mtllib")].add(line_no);
            self.scan.fixups.push((line_no, String::new()));
        } else if raw.strip_prefix(key).and_then(|r| r.strip_prefix(' ')).map(str::trim) != Some(name) {
            self.scan.fixups.push((line_no, format!("{key} {name}")));
        }
    }

    /// An `o`, `g` or `usemtl` line, where tobj ends the current group if it has faces (for
    /// `usemtl`, when the material changes) and resolves its indices against what is defined so
    /// far: note the first index of each kind that is not defined yet.
    fn end_group(&mut self, line_no: usize, key: &'static str) {
        if key == "mtllib" || !self.group_has_faces {
            return;
        }
        let counts = [self.scan.positions.len(), self.nvt, self.nvn];
        for (kind, &(i, face_line)) in self.group_forward.iter().enumerate() {
            if i > counts[kind] as i64 && self.scan.crossing[kind].is_none() {
                self.scan.crossing[kind] = Some((i, face_line, line_no, key));
            }
        }
        self.group_forward = [(0, 0); 3];
        self.group_has_faces = false;
    }

    /// A `v` line after its keyword.
    fn vertex(&mut self, line_no: usize, mut it: SplitWhitespace<'_>) -> Result<(), MeshError> {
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
        if let [w] = rest[..] {
            c = divide_by_w(path, line_no, c, w)?;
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

    /// A `vt` line after its keyword: `u`, optionally `v` and `w`. tobj needs two values, so a
    /// line with `u` alone is handed to it as `vt u 0`.
    fn texcoord(&mut self, line_no: usize, it: SplitWhitespace<'_>) -> Result<(), MeshError> {
        let vals: Vec<&str> = it.take(2).collect();
        if vals.is_empty() {
            return Err(err(self.path, line_no, "`vt` needs a value (u, then optionally v and w), found none"));
        }
        if let Some(tok) = vals.iter().find(|t| t.parse::<f32>().is_err()) {
            return Err(err(self.path, line_no, format!("`vt` value `{tok}` is not a number")));
        }
        if vals.len() == 1 {
            self.scan.fixups.push((line_no, format!("vt {} 0", vals[0])));
        }
        self.nvt += 1;
        Ok(())
    }

    /// A `vn` line after its keyword.
    fn normal(&mut self, line_no: usize, it: SplitWhitespace<'_>) -> Result<(), MeshError> {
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

    /// An `f` line after its keyword; the line is bytes `start..end` of the body.
    fn face(&mut self, line_no: usize, start: usize, end: usize, it: SplitWhitespace<'_>) -> Result<(), MeshError> {
        let path = self.path;
        self.saw_geometry = true;
        self.group_has_faces = true;
        self.corners.clear();
        let mut corners = 0;
        let mut all_defined = true;
        let mut review = false;
        for corner in it {
            corners += 1;
            let mut fields = corner.split('/');
            let counts = [self.scan.positions.len(), self.nvt, self.nvn];
            for kind in 0..3 {
                let field = fields.next().unwrap_or_default();
                let parsed =
                    index_field(field).map_err(|m| err(path, line_no, format!("face corner `{corner}`: {m}")))?;
                let Some(i) = parsed else {
                    if kind == 0 {
                        return Err(err(path, line_no, format!("face corner `{corner}` has no vertex index")));
                    }
                    continue;
                };
                let forward = i > counts[kind] as i64;
                if forward && i > self.group_forward[kind].0 {
                    self.group_forward[kind] = (i, line_no);
                }
                if kind > 0 {
                    review |= forward || !attribute_ok(i, counts[kind], counts[kind]);
                    continue;
                }
                let r =
                    resolve(i, counts[0]).map_err(|m| err(path, line_no, format!("face corner `{corner}`: {m}")))?;
                if i > self.max_pos.0 {
                    self.max_pos = (i, line_no);
                }
                if forward {
                    all_defined = false;
                } else {
                    self.corners.push(self.scan.positions[r as usize]);
                }
                self.refs.push(r);
            }
            if fields.next().is_some() {
                return Err(err(path, line_no, format!("face corner `{corner}` has more than three fields")));
            }
        }
        if review {
            self.review.push(Review { line: line_no, start, end, so_far: [self.nvt, self.nvn] });
        }
        if corners < 3 {
            self.scan.short_faces.add(line_no);
            // tobj fails a face with no corners at all ("invalid polygon", no line): blank it.
            if corners == 0 {
                self.scan.fixups.push((line_no, String::new()));
            }
        } else {
            self.scan.faces += 1;
            if corners > 3 && all_defined {
                let (convex, planar) = polygon_shape(&self.corners);
                if !convex {
                    self.scan.non_convex.add(line_no);
                }
                if !planar {
                    self.scan.non_planar.add(line_no);
                }
            }
        }
        Ok(())
    }

    /// The face lines under review, now that the counts are final: drop every texture-coordinate
    /// and normal index that names nothing, and tell tobj the rewritten line. (tobj ignores such
    /// indices itself when the file has none of that kind, so those lines are only counted.)
    fn drop_dangling(&mut self) {
        let limits = [self.nvt, self.nvn];
        let mut fixups = Vec::new();
        for r in &self.review {
            let text = std::str::from_utf8(&self.body[r.start..r.end]).unwrap_or_default();
            let mut out = String::from("f");
            let mut dropped = [false; 2];
            for corner in text.split_whitespace().skip(1) {
                let mut fields: Vec<&str> = corner.split('/').collect();
                fields.resize(3, "");
                for kind in 1..3 {
                    let Ok(i) = fields[kind].parse::<i64>() else { continue };
                    if !attribute_ok(i, r.so_far[kind - 1], limits[kind - 1]) {
                        let d = &mut self.scan.dangling[kind - 1];
                        if !dropped[kind - 1] && d.lines.count == 0 {
                            (d.first_index, d.available) = (i, limits[kind - 1]);
                        }
                        dropped[kind - 1] = true;
                        fields[kind] = "";
                    }
                }
                out.push(' ');
                out.push_str(&match fields[..] {
                    [v, "", ""] => v.to_string(),
                    [v, t, ""] => format!("{v}/{t}"),
                    [v, t, n] => format!("{v}/{t}/{n}"),
                    _ => unreachable!("three fields"),
                });
            }
            for (kind, &d) in dropped.iter().enumerate() {
                if d {
                    self.scan.dangling[kind].lines.add(r.line);
                }
            }
            if dropped.iter().zip(limits).any(|(&d, limit)| d && limit > 0) {
                fixups.push((r.line, out));
            }
        }
        if !fixups.is_empty() {
            self.scan.fixups.extend(fixups);
            self.scan.fixups.sort_by_key(|f| f.0);
        }
    }

    /// The checks that need the whole file: not empty, some geometry, indices within the counts.
    fn finish(mut self) -> Result<ObjScan, MeshError> {
        let path = self.path;
        if self.body.trim_ascii().is_empty() {
            return Err(MeshError::Parse { path: path.to_path_buf(), msg: "the file is empty".into() });
        }
        if !self.saw_geometry {
            return Err(MeshError::Parse {
                path: path.to_path_buf(),
                msg: "no `v` or `f` lines at all: this is not an OBJ mesh".into(),
            });
        }
        let (i, line) = self.max_pos;
        let nv = self.scan.positions.len();
        if i as u64 > nv as u64 {
            return Err(err(path, line, format!("a face uses vertex {i}, but the file has {nv} vertices")));
        }
        self.drop_dangling();
        let mut scan = self.scan;
        scan.referenced = vec![false; nv];
        for r in self.refs {
            scan.referenced[r as usize] = true;
        }
        Ok(scan)
    }
}

/// One `v` coordinate: a finite f32 within [`MAX_COORDINATE`].
fn coordinate(path: &Path, line_no: usize, tok: &str) -> Result<f32, MeshError> {
    let x: f32 = tok.parse().map_err(|_| err(path, line_no, format!("`v` coordinate `{tok}` is not a number")))?;
    in_range(path, line_no, x, &format!("`v` coordinate `{tok}`"))
}

fn in_range(path: &Path, line_no: usize, x: f32, what: &str) -> Result<f32, MeshError> {
    if !x.is_finite() {
        return Err(err(path, line_no, format!("{what} is not a finite single-precision number")));
    }
    if x.abs() > MAX_COORDINATE {
        return Err(err(
            path,
            line_no,
            format!(
                "{what} is beyond ±{MAX_COORDINATE:e}: the single-precision triangle test \
                 multiplies three coordinates and would overflow; rescale the mesh"
            ),
        ));
    }
    Ok(x)
}

/// `x y z` divided by the line's `w`, as tobj divides them (in f32), checked as coordinates are.
fn divide_by_w(path: &Path, line_no: usize, c: [f32; 3], w: &str) -> Result<[f32; 3], MeshError> {
    let wv: f32 = w.parse().unwrap_or(f32::NAN);
    if wv == 0.0 {
        return Err(err(path, line_no, "`v` has w = 0 (a point at infinity), which no triangle can use"));
    }
    if !wv.is_finite() {
        return Err(err(path, line_no, format!("`v` weight w `{w}` is not a finite number")));
    }
    let mut out = c;
    for (k, x) in out.iter_mut().enumerate() {
        *x = in_range(path, line_no, *x / wv, &format!("`v` coordinate {} / w (w = {w})", c[k]))?;
    }
    Ok(out)
}

/// `(convex, planar)` for the corners of a face of four or more, in the plane of its Newell
/// normal and in double precision. Repeated corners are skipped; a face without area counts as
/// both (its zero-area triangles are dropped and counted elsewhere). Convex means every turn goes
/// the same way and the outline turns once around (a pentagram turns twice).
fn polygon_shape(corners: &[Vec3]) -> (bool, bool) {
    let mut p: Vec<DVec3> = Vec::with_capacity(corners.len());
    for c in corners.iter().map(|c| c.as_dvec3()) {
        if p.last() != Some(&c) {
            p.push(c);
        }
    }
    while p.len() > 1 && p.first() == p.last() {
        p.pop();
    }
    let n = p.len();
    if n < 4 {
        return (true, true);
    }
    let centroid = p.iter().sum::<DVec3>() / n as f64;
    let normal: DVec3 = (0..n).map(|i| (p[i] - centroid).cross(p[(i + 1) % n] - centroid)).sum();
    let Some(unit) = normal.try_normalize() else { return (true, true) };
    let size = p.iter().map(|q| (*q - centroid).length()).fold(0.0, f64::max);
    let planar = p.iter().all(|q| (*q - centroid).dot(unit).abs() <= NON_PLANAR_TOLERANCE * size);
    let mut turning = 0.0;
    for i in 0..n {
        let a = p[i] - p[(i + n - 1) % n];
        let b = p[(i + 1) % n] - p[i];
        let sin = a.cross(b).dot(unit);
        if sin < -1e-12 * a.length() * b.length() {
            return (false, planar);
        }
        turning += sin.atan2(a.dot(b));
    }
    (turning < 3.0 * std::f64::consts::PI, planar)
}
