//! The bad-OBJ corpus (tests/corpus/obj): every file either fails with a message that names the
//! file, the line where there is one, and what is wrong, or loads with counted warnings. The CLI
//! side (exit code 2) is tested in the runner's tests/bad_input.rs over the same files.

mod common;

use std::path::{Path, PathBuf};
use tracer::Mesh;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/obj")
}

/// (file, line in the message or None, words the message must contain).
const FAILS: &[(&str, Option<usize>, &str)] = &[
    ("binary_garbage.obj", Some(1), "binary file"),
    ("corner_four_fields.obj", Some(4), "more than three fields"),
    ("empty_file.obj", None, "the file is empty"),
    ("face_not_index.obj", Some(4), "`x` is not a whole number"),
    ("forward_across_group.obj", Some(5), "a face uses vertex 6, which the file defines only after the `g` on line 6"),
    ("huge_coordinates.obj", Some(2), "beyond ±1e12"),
    ("index_past_end.obj", Some(4), "a face uses vertex 4, but the file has 3 vertices"),
    ("index_zero.obj", Some(4), "vertex index 0 is invalid"),
    ("inf_coordinate.obj", Some(4), "`inf` is not a finite"),
    ("nan_coordinate.obj", Some(4), "`nan` is not a finite"),
    ("negative_before_first.obj", Some(4), "index -4 points before the first vertex"),
    ("no_faces.obj", None, "no faces"),
    ("not_obj.ply.obj", None, "not an OBJ mesh"),
    ("only_two_vertex_face.obj", None, "faces with fewer than three vertices skipped: 1"),
    ("overflow_coordinate.obj", Some(4), "`1e39` is not a finite single-precision number"),
    ("tiny_scale.obj", None, "bounding radius 7.0710674e-18 is below 1e-14"),
    ("truncated_normal.obj", Some(4), "`vn` needs 3 components, found 2"),
    ("truncated_vertex.obj", Some(5), "`v` needs 3 coordinates, found 2"),
    ("vertex_colours_mixed.obj", Some(2), "vertex colours on some `v` lines only"),
    ("vertex_seven_values.obj", Some(3), "`v` has 7 values"),
    ("vt_empty.obj", Some(4), "`vt` needs a value"),
    ("vt_not_number.obj", Some(4), "`vt` value `abc` is not a number"),
    ("w_nan.obj", Some(2), "`v` weight w `nan` is not a finite number"),
    ("w_tiny.obj", Some(2), "`v` coordinate 1 / w (w = 1e-30) is beyond ±1e12"),
    ("w_zero.obj", Some(2), "`v` has w = 0"),
];

/// (file, triangles, words of each expected warning). No words: no warning at all.
const LOADS: &[(&str, usize, &[&str])] = &[
    ("byte_order_mark.obj", 1, &[]),
    (
        "dangling_normals.obj",
        2,
        &["2 face lines use a normal index the file does not have (first on line 6: normal 5, and the file has 0"],
    ),
    ("non_convex.obj", 4, &["1 non-convex face (first on line 8) split as a fan"]),
    ("non_planar.obj", 2, &["1 face of four or more corners is not flat", "first on line 6"]),
    (
        "normal_index_past_end.obj",
        1,
        &["1 face line uses a normal index the file does not have (first on line 5: normal 2, and the file has 1"],
    ),
    ("odd_but_valid.obj", 2, &[]),
    ("polyline.obj", 1, &["1 `l` element ignored", "1 vertex that no face uses"]),
    ("small_scale.obj", 1, &["bounding radius 7.0710676e-14 is below 1e-11"]),
    (
        "unknown_keywords.obj",
        1,
        &[
            "300 lines with the unsupported keyword `xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx…` ignored (first on line 7)",
            "1 line with the unsupported keyword `junk00` ignored (first on line 307)",
        ],
    ),
    (
        "usemtl_without_name.obj",
        1,
        &[
            "1 `usemtl` line without a material name ignored (first on line 2)",
            "1 `mtllib` line without a file name ignored (first on line 3)",
        ],
    ),
    ("valid_vt_u_tab_usemtl.obj", 1, &[]),
    ("warnings.obj", 3, &["no-such-file.mtl not found"]),
];

#[test]
fn every_corpus_file_is_listed() {
    let mut listed: Vec<&str> = FAILS.iter().map(|f| f.0).chain(LOADS.iter().map(|f| f.0)).collect();
    listed.sort();
    let mut found: Vec<String> =
        std::fs::read_dir(corpus()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    found.sort();
    assert_eq!(found, listed, "a corpus file without an expectation (or a listed file missing)");
}

#[test]
fn files_that_load_warn_as_listed() {
    for &(file, triangles, warnings) in LOADS {
        let m = Mesh::load_obj(corpus().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(m.triangle_count(), triangles, "{file}");
        let all = m.warnings.join("\n");
        if warnings.is_empty() {
            assert!(m.warnings.is_empty(), "{file}: {all}");
        }
        for words in warnings {
            assert!(all.contains(words), "{file}: missing warning {words:?} in:\n{all}");
        }
        assert!(m.warnings.iter().all(|w| w.starts_with(&format!("{}: ", corpus().join(file).display()))), "{all}");
        assert!(m.warnings.len() <= tracer::mesh::MAX_WARNINGS, "{file}: {all}");
    }
}

#[test]
fn many_unknown_keywords_give_one_warning_each_and_at_most_twenty() {
    let m = Mesh::load_obj(corpus().join("unknown_keywords.obj")).unwrap();
    // 26 keywords: 19 kept, then one line for the other 7.
    assert_eq!(m.warnings.len(), 20, "{:?}", m.warnings);
    assert!(m.warnings[19].ends_with("and 7 more warnings"), "{:?}", m.warnings);
    assert!(m.warnings.iter().all(|w| w.chars().count() < 200), "{:?}", m.warnings);
}

#[test]
fn dangling_normals_load_the_geometry_and_shade_flat() {
    for file in ["dangling_normals.obj", "normal_index_past_end.obj"] {
        let m = Mesh::load_obj(corpus().join(file)).unwrap();
        assert!(m.normals.is_none(), "{file}: a dropped normal leaves the mesh flat-shaded");
    }
}

#[test]
fn a_byte_order_mark_and_blanks_other_than_spaces_read_as_without() {
    let plain = Mesh::load_obj(corpus().join("byte_order_mark.obj")).unwrap();
    let tabs = Mesh::load_obj(corpus().join("valid_vt_u_tab_usemtl.obj")).unwrap();
    assert_eq!(plain.positions, tabs.positions);
    assert_eq!(plain.indices, tabs.indices);
}

#[test]
fn a_polyline_is_not_a_surface() {
    // tobj alone turns `l 1 2 4 3` into two triangles.
    let m = Mesh::load_obj(corpus().join("polyline.obj")).unwrap();
    assert_eq!(m.indices, vec![[0, 1, 2]]);
}

#[test]
fn bad_files_fail_with_file_line_and_reason() {
    for &(file, line, words) in FAILS {
        let path = corpus().join(file);
        let msg = match Mesh::load_obj(&path) {
            Ok(m) => panic!("{file} loaded ({} triangles) but should fail", m.triangle_count()),
            Err(e) => e.to_string(),
        };
        let prefix = match line {
            Some(l) => format!("{}:{l}: ", path.display()),
            None => format!("{}: ", path.display()),
        };
        assert!(msg.starts_with(&prefix), "{file}: message should start with {prefix:?}: {msg}");
        assert!(msg.contains(words), "{file}: message should say {words:?}: {msg}");
    }
}

#[test]
fn ignored_elements_are_warnings_with_counts() {
    let m = Mesh::load_obj(corpus().join("warnings.obj")).unwrap();
    // f 1 2 3, f 2 4 3 and the non-degenerate half of the quad `f 1 2 2 3` (its fan gives
    // (1,2,2), zero area, and (1,2,3)); `f 1 1 2` has zero area; `f 1 2` has two vertices.
    assert_eq!(m.triangle_count(), 3);
    assert_eq!(m.degenerate_skipped, 2);
    let all = m.warnings.join("\n");
    for words in [
        "1 face with fewer than three vertices skipped",
        "2 `l` elements ignored",
        "1 `p` element ignored",
        "1 line with the unsupported keyword `vp` ignored",
        "1 vertex that no face uses",
        "2 zero-area triangles dropped",
        "no-such-file.mtl not found",
    ] {
        assert!(all.contains(words), "missing warning {words:?} in:\n{all}");
    }
    assert!(m.warnings.iter().all(|w| w.contains("warnings.obj")), "every warning names the file:\n{all}");
}

#[test]
fn unusual_but_valid_obj_loads_without_warnings() {
    // w coordinates, texcoords, a normal shared by index, groups, smoothing, negative indices, CRLF.
    let m = Mesh::load_obj(corpus().join("odd_but_valid.obj")).unwrap();
    assert_eq!(m.triangle_count(), 2);
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    assert!(m.normals.is_some());
}

#[test]
fn a_directory_is_refused_as_a_folder() {
    let e = Mesh::load_obj(corpus()).unwrap_err().to_string();
    assert!(e.contains("mesh file is a folder, not a file") && e.contains("corpus/obj"), "{e}");
}

/// A 10-million-line file (a 1,828 x 1,828 vertex grid and its triangles) loads within memory:
/// about 1.2 GB peak and 6 s on the development machine, measured with /usr/bin/time.
#[test]
fn ten_million_lines_load() {
    let n = 1828usize;
    let mut s = String::with_capacity(230_000_000);
    use std::fmt::Write;
    for i in 0..n {
        for j in 0..n {
            let _ = writeln!(s, "v {i} {j} {}", (i * j) % 7);
        }
    }
    for i in 0..n - 1 {
        for j in 0..n - 1 {
            let a = i * n + j + 1;
            let _ = writeln!(s, "f {a} {} {}\nf {} {} {}", a + n, a + 1, a + 1, a + n, a + n + 1);
        }
    }
    let lines = s.bytes().filter(|&b| b == b'\n').count();
    assert!(lines >= 10_000_000, "{lines}");
    let dir = common::temp_dir("10m");
    let path = dir.join("grid.obj");
    std::fs::write(&path, &s).unwrap();
    drop(s);
    let m = Mesh::load_obj(&path);
    std::fs::remove_dir_all(&dir).unwrap();
    let m = m.unwrap();
    assert_eq!(m.triangle_count(), 2 * (n - 1) * (n - 1));
    assert_eq!(m.positions.len(), n * n);
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
}
