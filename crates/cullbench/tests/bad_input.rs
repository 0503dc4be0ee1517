//! Bad input through the command line: every file of the corpora (the tracer's tests/corpus/obj,
//! and tests/corpus/experiments and tests/corpus/scenes here) gets exit code 2 and a message that
//! names the file and what is wrong, or (the OBJ files that load) exit 0 with warnings. Never a
//! panic.

mod common;
use common::*;
use std::path::{Path, PathBuf};

fn corpus(kind: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus").join(kind)
}

fn obj_corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tracer/tests/corpus/obj")
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// Runs `cullbench args`, asserts exit 2 and that stderr names `file` and says each of `words`.
fn expect_error(args: &[&str], file: &str, words: &[&str]) {
    let all: Vec<&str> = std::iter::once(file).chain(words.iter().copied()).collect();
    let err = expect_exit_2(args, &all);
    assert!(err.starts_with("cullbench: error: "), "{args:?}: {err}");
}

const EXPERIMENTS: &[(&str, &[&str])] = &[
    ("angle_nan.toml", &["modes[1].angle_deg", "NaN is outside (0, 180]"]),
    ("angle_over_180.toml", &["modes[1].angle_deg", "180.5 is outside (0, 180]"]),
    ("angle_tiny.toml", &["modes[1].angle_deg", "is below 0.001 degrees"]),
    ("angle_zero.toml", &["modes[1].angle_deg", "0 is outside (0, 180]"]),
    ("generated_unknown.toml", &["meshes[0]", "generated:cube:10", "unknown generated mesh"]),
    ("height_negative.toml", &["line 3, column 10", "expected u32"]),
    ("kernel_unknown.toml", &["kernels[0]", "unknown kernel \"gpu\""]),
    ("max_depth_huge.toml", &["key `max_depth`", "10000 is over the limit of 64"]),
    ("mesh_bad_obj.toml", &["index_past_end.obj:4:", "a face uses vertex 4"]),
    ("mesh_folder.toml", &["meshes[0]", "is a folder, not a mesh file"]),
    ("mesh_missing.toml", &["meshes[0]", "no/such/mesh.obj does not exist"]),
    ("mode_twice.toml", &["mode none is listed twice"]),
    ("name_reserved.toml", &["key `name`", "\"REPORT\" is the name of a file or folder every run writes"]),
    ("name_reserved_case.toml", &["key `name`", "\"Claims\" is the name of a file or folder every run writes"]),
    ("no_meshes.toml", &["key `meshes`", "at least one mesh"]),
    ("no_modes.toml", &["key `modes`", "at least one mode"]),
    ("not_utf8.toml", &["not UTF-8 text"]),
    ("passes_huge.toml", &["key `passes`", "11 must be a whole number from 1 to 10"]),
    ("passes_zero.toml", &["key `passes`", "0 must be a whole number from 1 to 10"]),
    ("quick_repetitions_huge.toml", &["key `quick.repetitions`", "20000 must be in [1, 10000]"]),
    ("quick_width_zero.toml", &["key `quick.width`", "at least 1x1"]),
    ("repetitions_huge.toml", &["key `repetitions`", "4294967296 must be in [1, 10000]"]),
    ("repetitions_negative.toml", &["key `repetitions`", "-1 must be in [1, 10000]"]),
    ("scene_bad.toml", &["negative_radius.toml", "radius", "must be positive"]),
    ("scene_missing.toml", &["key `scene`", "no-such-scene.toml does not exist"]),
    ("simd_isa_unknown.toml", &["key `simd_isa`", "unknown instruction set \"sse\""]),
    ("simd_isa_without_simd.toml", &["key `simd_isa`", "no cell runs a SIMD kernel"]),
    ("syntax_line3.toml", &["line 3, column 9"]),
    ("syntax_unclosed.toml", &["line 2", "unclosed array"]),
    ("threads_huge.toml", &["key `threads`", "100000 is over the limit of 1024"]),
    ("unknown_key.toml", &["line 3, column 1", "unknown field `colour`"]),
    ("unknown_mode.toml", &["modes[0].mode", "unknown mode \"sideways\""]),
    ("unknown_mode_key.toml", &["unknown field `angle`"]),
    ("warmup_huge.toml", &["key `warmup`", "4294967296 must be in [0, 1000]"]),
    ("warmup_negative.toml", &["key `warmup`", "-1 must be in [0, 1000]"]),
    ("width_zero.toml", &["key `width`", "at least 1x1"]),
    ("wrong_type_meshes.toml", &["line 1", "expected a sequence"]),
    ("wrong_type_width.toml", &["line 3", "invalid type: string \"wide\""]),
];

const SCENES: &[(&str, &[&str])] = &[
    ("camera_degenerate.toml", &["look_from equals look_at"]),
    ("camera_far_apart.toml", &["too far apart for single precision"]),
    ("camera_up_parallel.toml", &["camera up is parallel to the view direction"]),
    ("camera_up_zero.toml", &["camera.up must not be zero"]),
    ("center_two_numbers.toml", &["line 2, column 10", "expected an array of length 3"]),
    ("epsilon_negative.toml", &["key `epsilon`", "-1 must be in (0, 0.1]"]),
    ("light_nan.toml", &["key `lights[0].position[1]`", "not a finite number"]),
    ("light_negative.toml", &["light 0", "must be finite and >= 0"]),
    ("negative_radius.toml", &["sphere 0", "must be positive"]),
    ("syntax.toml", &["line 1, column 8"]),
    ("transparency_over_1.toml", &["material \"m\"", "must be in [0, 1]"]),
    ("unknown_frame.toml", &["line 1, column 9", "unknown variant `galaxy`"]),
    ("unknown_key.toml", &["line 3, column 1", "unknown field `shadows`"]),
    ("unknown_material.toml", &["spheres[0]", "unknown material \"velvet\""]),
];

#[test]
fn every_corpus_file_has_an_expectation() {
    let names = |t: &[(&str, &[&str])]| t.iter().map(|e| e.0.to_string()).collect::<Vec<_>>();
    assert_eq!(files(&corpus("experiments")), names(EXPERIMENTS));
    assert_eq!(files(&corpus("scenes")), names(SCENES));
}

#[test]
fn bad_experiment_files_exit_2_naming_file_and_key() {
    let out = tmpdir("experiments");
    for &(file, words) in EXPERIMENTS {
        let p = corpus("experiments").join(file);
        let o = out.join(file);
        expect_error(&["run", p.to_str().unwrap(), "--out", o.to_str().unwrap()], file, words);
        // Nothing was measured, so nothing may pretend to be a result.
        assert!(!o.join("summary.csv").exists(), "{file}: a failed run left a summary");
    }
}

#[test]
fn bad_scene_files_exit_2_naming_file_and_key() {
    let out = tmpdir("scenes");
    let mesh = repo().join("meshes/dolphin.obj");
    for &(file, words) in SCENES {
        let p = corpus("scenes").join(file);
        let png = out.join("x.png");
        let args = [
            "render",
            "--mesh",
            mesh.to_str().unwrap(),
            "--scene",
            p.to_str().unwrap(),
            "--width",
            "8",
            "--height",
            "6",
        ];
        let mut args = args.to_vec();
        args.extend(["--out", png.to_str().unwrap()]);
        expect_error(&args, file, words);
        assert!(!png.exists(), "{file}: an image was written for a bad scene");
    }
}

/// The OBJ corpus: (file, whether it loads, words stderr must hold). A file that loads exits 0
/// and each word is in a warning; one that does not exits 2 with `cullbench: error: <path>` and
/// the words.
const OBJ: &[(&str, bool, &[&str])] = &[
    ("binary_garbage.obj", false, &[":1: is not UTF-8 text"]),
    ("byte_order_mark.obj", true, &[]),
    ("corner_four_fields.obj", false, &[":4: face corner `1/1/1/1` has more than three fields"]),
    ("dangling_normals.obj", true, &["2 face lines use a normal index the file does not have (first on line 6"]),
    ("empty_file.obj", false, &["the file is empty"]),
    ("face_not_index.obj", false, &[":4: face corner `x`"]),
    ("forward_across_group.obj", false, &[":5: a face uses vertex 6, which the file defines only after the `g`"]),
    ("huge_coordinates.obj", false, &[":2: `v` coordinate `1e30` is beyond ±1e12"]),
    ("index_past_end.obj", false, &[":4: a face uses vertex 4, but the file has 3 vertices"]),
    ("index_zero.obj", false, &[":4: face corner `0`: vertex index 0 is invalid"]),
    ("inf_coordinate.obj", false, &[":4: `v` coordinate `inf` is not a finite"]),
    ("nan_coordinate.obj", false, &[":4: `v` coordinate `nan` is not a finite"]),
    ("negative_before_first.obj", false, &[":4: face corner `-4`: vertex index -4 points before the first"]),
    ("no_faces.obj", false, &["the mesh has no faces"]),
    ("non_convex.obj", true, &["1 non-convex face (first on line 8) split as a fan"]),
    ("non_planar.obj", true, &["1 face of four or more corners is not flat"]),
    ("normal_index_past_end.obj", true, &["1 face line uses a normal index the file does not have"]),
    ("not_obj.ply.obj", false, &["no `v` or `f` lines at all: this is not an OBJ mesh"]),
    ("odd_but_valid.obj", true, &[]),
    ("only_two_vertex_face.obj", false, &["faces with fewer than three vertices skipped: 1"]),
    ("overflow_coordinate.obj", false, &[":4: `v` coordinate `1e39` is not a finite single-precision number"]),
    ("polyline.obj", true, &["1 `l` element ignored"]),
    ("small_scale.obj", true, &["bounding radius 7.0710676e-14 is below 1e-11"]),
    ("tiny_scale.obj", false, &["bounding radius 7.0710674e-18 is below 1e-14"]),
    ("truncated_normal.obj", false, &[":4: `vn` needs 3 components, found 2"]),
    ("truncated_vertex.obj", false, &[":5: `v` needs 3 coordinates, found 2"]),
    ("unknown_keywords.obj", true, &["300 lines with the unsupported keyword `xxxx", "and 7 more warnings"]),
    ("usemtl_without_name.obj", true, &["1 `usemtl` line without a material name ignored (first on line 2)"]),
    ("valid_vt_u_tab_usemtl.obj", true, &[]),
    ("vertex_colours_mixed.obj", false, &[":2: vertex colours on some `v` lines only"]),
    ("vertex_seven_values.obj", false, &[":3: `v` has 7 values"]),
    ("vt_empty.obj", false, &[":4: `vt` needs a value"]),
    ("vt_not_number.obj", false, &[":4: `vt` value `abc` is not a number"]),
    ("w_nan.obj", false, &[":2: `v` weight w `nan` is not a finite number"]),
    ("w_tiny.obj", false, &[":2: `v` coordinate 1 / w (w = 1e-30) is beyond ±1e12"]),
    ("w_zero.obj", false, &[":2: `v` has w = 0"]),
    ("warnings.obj", true, &["2 zero-area triangles dropped", "no-such-file.mtl not found"]),
];

#[test]
fn bad_obj_files_exit_2_in_stats_render_and_run() {
    let names: Vec<String> = OBJ.iter().map(|e| e.0.to_string()).collect();
    assert_eq!(files(&obj_corpus()), names, "an OBJ corpus file without an expectation (or one listed but missing)");
    let out = tmpdir("obj");
    for &(file, loads, words) in OBJ {
        let p = obj_corpus().join(file);
        let ps = p.to_str().unwrap();
        let stats = bin().args(["stats", ps]).output().unwrap();
        let png = out.join("x.png");
        let render =
            bin().args(["render", "--mesh", ps, "--width", "8", "--height", "6", "--out"]).arg(&png).output().unwrap();
        for (what, o) in [("stats", &stats), ("render", &render)] {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!err.contains("panicked"), "{what} {file}: {err}");
            if loads {
                assert_eq!(o.status.code(), Some(0), "{what} {file}: {err}");
                assert_eq!(words.is_empty(), !err.contains("cullbench: warning: "), "{what} {file}: {err}");
            } else {
                assert_eq!(o.status.code(), Some(2), "{what} {file}: {err}");
                assert!(err.contains(&format!("cullbench: error: {ps}")), "{what} {file}: {err}");
            }
            for w in words {
                assert!(err.contains(w), "{what} {file}: stderr should say {w:?}:\n{err}");
            }
        }
        if file == "warnings.obj" {
            let err = String::from_utf8_lossy(&stats.stderr);
            assert_eq!(err.matches("cullbench: warning: ").count(), 7, "{err}");
        }
        let _ = std::fs::remove_file(&png);
    }
}

/// A mesh path that is no regular file, or names nothing: exit 2 at once with what it is, and an
/// OS error stated once.
#[test]
fn non_regular_mesh_paths_exit_2_saying_what_they_are() {
    let d = tmpdir("non-regular");
    let fifo = d.join("pipe.obj");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let fifo = fifo.to_str().unwrap();
    let folder = d.to_str().unwrap();
    for (path, says) in [
        (fifo, "mesh file is not a regular file (a FIFO, socket or device)"),
        ("/dev/zero", "mesh file is not a regular file (a FIFO, socket or device)"),
        (folder, "mesh file is a folder, not a file"),
        ("/no/such.obj", "cannot read mesh file: No such file or directory (os error 2)"),
    ] {
        for args in [vec!["stats", path], vec!["render", "--mesh", path, "--width", "8", "--height", "6"]] {
            let err = expect_exit_2(&args, &[says]);
            assert_eq!(err.trim_end(), format!("cullbench: error: {path}: {says}"), "{args:?}");
        }
    }
}

#[test]
fn unwritable_output_folders_exit_2() {
    let d = tmpdir("unwritable");
    // A regular file where a folder must go: refused whoever runs the test (root included).
    let file = d.join("a-file");
    std::fs::write(&file, "").unwrap();
    let exp = repo().join("experiments/smoke.toml");
    let exp = exp.to_str().unwrap();
    let below = file.join("out");
    for out in [&file, &below] {
        let o = out.to_str().unwrap();
        expect_error(&["run", exp, "--out", o], o, &["cannot create the output folder"]);
    }
    let png = below.join("x.png");
    let mesh = repo().join("meshes/dolphin.obj");
    expect_error(
        &["render", "--mesh", mesh.to_str().unwrap(), "--width", "8", "--height", "6", "--out", png.to_str().unwrap()],
        png.to_str().unwrap(),
        &["the folder", "does not exist"],
    );
    expect_error(&["meshgen", "--out", below.to_str().unwrap()], below.to_str().unwrap(), &["cannot create"]);
}
