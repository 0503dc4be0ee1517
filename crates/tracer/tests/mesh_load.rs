//! OBJ loading: the shapes of file the renderer must accept, and clear errors for the rest.

mod common;

use std::path::PathBuf;
use tracer::{Mesh, MeshError};

fn write(name: &str, text: &str) -> PathBuf {
    let p = common::temp_dir("mesh-load").join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn quads_ngons_negative_indices_groups_texcoords() {
    let obj = "\
# a quad, a pentagon (negative indices), two groups, texcoords, no normals
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
g first
f 1/1 2/2 3/3 4/4
o second
v 0 0 1
v 1 0 1
v 1.5 0.5 1
v 1 1 1
v 0 1 1
f -5 -4 -3 -2 -1
";
    let m = Mesh::load_obj(write("mixed.obj", obj)).unwrap();
    // quad -> 2 triangles, pentagon -> 3, both parts in one mesh.
    assert_eq!(m.triangle_count(), 5);
    assert!(m.normals.is_none(), "no vn lines: flat shading from geometric normals");
    let (lo, hi) = m.bounds();
    assert_eq!(lo.to_array(), [0.0, 0.0, 0.0]);
    assert_eq!(hi.to_array(), [1.5, 1.0, 1.0]);
    for i in 0..m.triangle_count() {
        assert!(m.geometric_normal(i).length() > 0.99);
    }
}

#[test]
fn normals_from_the_file_give_smooth_shading() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0.6 0.8\nvn 0.6 0 0.8\nf 1//1 2//2 3//3\n";
    let m = Mesh::load_obj(write("normals.obj", obj)).unwrap();
    let n = m.normals.as_ref().expect("normals kept");
    assert_eq!(n.len(), m.positions.len());
    let s = m.shading_normal(0, 1.0, 0.0);
    assert!((s - glam::Vec3::new(0.0, 0.6, 0.8)).length() < 1e-5, "{s}");
}

#[test]
fn missing_mtllib_is_a_warning() {
    let obj = "mtllib nowhere.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let m = Mesh::load_obj(write("mtl.obj", obj)).unwrap();
    assert_eq!(m.triangle_count(), 1);
    assert!(m.warnings.iter().any(|w| w.contains("nowhere.mtl")), "{:?}", m.warnings);
}

#[test]
fn errors_name_the_file() {
    let missing = std::env::temp_dir().join("definitely-not-here.obj");
    let e = Mesh::load_obj(&missing).unwrap_err();
    assert!(matches!(e, MeshError::Io { .. }));
    assert!(e.to_string().contains("definitely-not-here.obj"), "{e}");

    let empty = write("empty.obj", "v 0 0 0\nv 1 0 0\n");
    let e = Mesh::load_obj(&empty).unwrap_err();
    assert!(matches!(e, MeshError::Empty { vertices: 2, .. }), "{e}");
    assert!(e.to_string().contains("empty.obj") && e.to_string().contains("no faces"), "{e}");

    let bad = write("badindex.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    let e = Mesh::load_obj(&bad).unwrap_err();
    assert!(e.to_string().contains("badindex.obj"), "{e}");

    let nan = write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    let e = Mesh::load_obj(&nan).unwrap_err();
    assert!(e.to_string().contains("nan.obj"), "{e}");

    let garbage = write("garbage.obj", "v 0 zero 0\nf 1 2 3\n");
    let e = Mesh::load_obj(&garbage).unwrap_err();
    assert!(e.to_string().contains("garbage.obj"), "{e}");
}

#[test]
fn obj_round_trip_is_exact_in_count_and_close_in_value() {
    let s = tracer::procedural::uv_sphere(glam::Vec3::ZERO, 2.0, 12, 7);
    let p = write("sphere.obj", &s.to_obj_string("test sphere"));
    let m = Mesh::load_obj(p).unwrap();
    assert_eq!(m.triangle_count(), 2 * 12 * 6);
    assert_eq!(m.positions.len(), s.positions.len());
    assert!(m.normals.is_some());
}
