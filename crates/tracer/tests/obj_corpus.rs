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
    ("huge_coordinates.obj", Some(2), "beyond ±1e12"),
    ("index_past_end.obj", Some(4), "a face uses vertex 4, but the file has 3 vertices"),
    ("index_zero.obj", Some(4), "vertex index 0 is invalid"),
    ("inf_coordinate.obj", Some(4), "`inf` is not a finite"),
    ("nan_coordinate.obj", Some(4), "`nan` is not a finite"),
    ("negative_before_first.obj", Some(4), "index -4 points before the first vertex"),
    ("no_faces.obj", None, "no faces"),
    ("normal_index_past_end.obj", Some(5), "a face uses normal 2, but the file has 1 normals"),
    ("not_obj.ply.obj", None, "not an OBJ mesh"),
    ("only_two_vertex_face.obj", None, "faces with fewer than three vertices skipped: 1"),
    ("overflow_coordinate.obj", Some(4), "`1e39` is not a finite single-precision number"),
    ("truncated_normal.obj", Some(4), "`vn` needs 3 components, found 2"),
    ("truncated_vertex.obj", Some(5), "`v` needs 3 coordinates, found 2"),
    ("vertex_colours_mixed.obj", Some(2), "vertex colours on some `v` lines only"),
    ("vertex_seven_values.obj", Some(3), "`v` has 7 values"),
];

const LOADS: &[&str] = &["odd_but_valid.obj", "warnings.obj"];

#[test]
fn every_corpus_file_is_listed() {
    let mut listed: Vec<&str> = FAILS.iter().map(|f| f.0).chain(LOADS.iter().copied()).collect();
    listed.sort();
    let mut found: Vec<String> =
        std::fs::read_dir(corpus()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    found.sort();
    assert_eq!(found, listed, "a corpus file without an expectation (or a listed file missing)");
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
fn a_directory_is_a_clear_io_error() {
    let e = Mesh::load_obj(corpus()).unwrap_err().to_string();
    assert!(e.contains("cannot read mesh file") && e.contains("corpus/obj"), "{e}");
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
