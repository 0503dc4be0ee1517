//! `cullbench render` end to end: a mesh written by the test, JSON output, the PNG, and the error
//! paths (exit code 2 with a message naming the file or option, never a panic).

mod common;
use common::*;
use std::path::PathBuf;

/// A path for a file of its own name, in a folder of its own.
fn tmp(name: &str) -> PathBuf {
    tmpdir(name).join(name)
}

/// Each test writes its own copy (tests run in parallel and share the temporary folder).
fn write_octahedron(test: &str) -> PathBuf {
    let p = tmp(&format!("octa-{test}.obj"));
    let obj = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
               f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
    std::fs::write(&p, obj).unwrap();
    p
}

fn render_json(mesh: &std::path::Path, mode: &[&str], out: &std::path::Path) -> serde_json::Value {
    let o = bin()
        .args(["render", "--mesh", mesh.to_str().unwrap(), "--width", "40", "--height", "30", "--json", "--out"])
        .arg(out)
        .args(mode)
        .output()
        .unwrap();
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert_eq!(stdout.trim().lines().count(), 1, "exactly one JSON object: {stdout}");
    serde_json::from_str(&stdout).unwrap()
}

#[test]
fn render_writes_png_and_one_json_object() {
    let mesh = write_octahedron("json");
    let out_none = tmp("none.png");
    let v = render_json(&mesh, &["--mode", "none"], &out_none);
    for key in ["mesh", "triangles", "mode", "angle_deg", "width", "height", "time_s", "preprocess_s", "counters"] {
        assert!(v.get(key).is_some(), "missing key {key} in {v}");
    }
    assert_eq!(v["triangles"], 8);
    assert_eq!(v["mode"], "none");
    assert_eq!(v["width"], 40);
    let c = &v["counters"];
    for key in [
        "rays_primary",
        "rays_shadow",
        "rays_reflection",
        "rays_refraction",
        "cull_tests",
        "triangle_tests",
        "triangle_hits",
    ] {
        assert!(c[key].is_u64(), "counter {key} in {c}");
    }
    assert_eq!(c["rays_primary"], 40 * 30);
    assert_eq!(c["cull_tests"], 0);
    let img = image::open(&out_none).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (40, 30));

    // Distance: the same picture, byte for byte, with fewer full tests.
    let out_dist = tmp("dist.png");
    let d = render_json(&mesh, &["--mode", "distance"], &out_dist);
    assert_eq!(d["mode"], "distance");
    assert_eq!(image::open(&out_dist).unwrap().to_rgb8(), img);
    assert!(d["counters"]["triangle_tests"].as_u64() < c["triangle_tests"].as_u64());

    // Angle: its parameter is reported.
    let a = render_json(&mesh, &["--mode", "angle", "--angle-deg", "45"], &tmp("angle.png"));
    assert_eq!(a["angle_deg"], 45.0);
}

fn expect_error(args: &[&str], must_mention: &str) {
    expect_exit_2(args, &[must_mention]);
}

#[test]
fn errors_exit_2_and_name_the_cause() {
    let out = tmp("x.png");
    let out = out.to_str().unwrap();
    expect_error(&["render", "--mesh", "/no/such/mesh.obj", "--out", out], "/no/such/mesh.obj");
    let bad = tmp("bad.obj");
    std::fs::write(&bad, "v 0 0 zero\nf 1 2 3\n").unwrap();
    expect_error(&["render", "--mesh", bad.to_str().unwrap(), "--out", out], "bad.obj");
    let empty = tmp("empty.obj");
    std::fs::write(&empty, "# nothing\n").unwrap();
    expect_error(&["render", "--mesh", empty.to_str().unwrap(), "--out", out], "no `v` or `f` lines");
    let mesh = write_octahedron("errors");
    let m = mesh.to_str().unwrap();
    expect_error(&["render", "--mesh", m, "--mode", "sideways", "--out", out], "sideways");
    expect_error(&["render", "--mesh", m, "--mode", "angle", "--angle-deg", "0", "--out", out], "--angle-deg");
    expect_error(&["render", "--mesh", m, "--width", "0", "--out", out], "--width");
    expect_error(&["render", "--mesh", m, "--scene", "/no/such/scene.toml", "--out", out], "/no/such/scene.toml");
    let scene = tmp("bad-scene.toml");
    std::fs::write(&scene, "max_depth = 5\nbogus_key = 1\n").unwrap();
    expect_error(&["render", "--mesh", m, "--scene", scene.to_str().unwrap(), "--out", out], "bogus_key");
    std::fs::write(&scene, "[[spheres]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"plastic\"\n").unwrap();
    expect_error(&["render", "--mesh", m, "--scene", scene.to_str().unwrap(), "--out", out], "plastic");
    expect_error(&["render", "--mesh", m, "--out", "/no/such/dir/x.png"], "/no/such/dir/x.png");
}

#[test]
fn scene_file_applies_over_the_default() {
    let mesh = write_octahedron("scene");
    let scene = tmp("scene.toml");
    std::fs::write(
        &scene,
        "background = [1.0, 0.0, 0.0]\nspheres = []\nplanes = []\n\
         [[lights]]\nposition = [0.0, 5.0, 5.0]\n",
    )
    .unwrap();
    let out = tmp("scene.png");
    let o = bin()
        .args(["render", "--mesh", mesh.to_str().unwrap(), "--width", "32", "--height", "24", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgb8();
    // No floor, no spheres: the corners are the red background.
    assert_eq!(img.get_pixel(0, 0).0, [255, 0, 0]);
    assert_eq!(img.get_pixel(31, 23).0, [255, 0, 0]);
}
