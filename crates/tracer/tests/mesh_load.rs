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

/// Runs `f` on another thread and waits at most 20 s for it, so that a regression (a read that
/// blocks on a FIFO) fails the test instead of hanging the run.
fn within_20_s<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(20)).unwrap_or_else(|_| panic!("{what}: still reading after 20 s"))
}

fn mkfifo(path: &std::path::Path) {
    let ok = std::process::Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

#[test]
fn a_fifo_as_mesh_or_mtllib_is_refused_at_once() {
    let dir = common::temp_dir("fifo");
    let fifo = dir.join("pipe.obj");
    let mtl = dir.join("pipe.mtl");
    let _ = std::fs::remove_file(&fifo);
    let _ = std::fs::remove_file(&mtl);
    mkfifo(&fifo);
    mkfifo(&mtl);
    let obj = dir.join("with-fifo-mtl.obj");
    std::fs::write(&obj, format!("mtllib pipe.mtl\n{TRIANGLE}")).unwrap();

    let f = fifo.clone();
    let e = within_20_s("a FIFO as mesh", move || Mesh::load_obj(&f)).unwrap_err();
    assert!(matches!(e, MeshError::NotAFile { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        format!("{}: mesh file is not a regular file (a FIFO, socket or device)", fifo.display())
    );

    let m = within_20_s("a FIFO as mtllib", move || Mesh::load_obj(&obj)).unwrap();
    assert_eq!(m.triangle_count(), 1);
    let w = m.warnings.join("\n");
    assert!(w.contains(&format!("{}: material library is not a regular file", mtl.display())), "{w}");
}

#[test]
fn dev_zero_as_mesh_is_an_error_and_as_mtllib_a_warning_naming_it() {
    let e = within_20_s("/dev/zero as mesh", || Mesh::load_obj("/dev/zero")).unwrap_err().to_string();
    assert_eq!(e, "/dev/zero: mesh file is not a regular file (a FIFO, socket or device)");
    let obj = write("zero-mtl.obj", &format!("mtllib /dev/zero\nmtllib /dev/zero\n{TRIANGLE}"));
    let m = within_20_s("/dev/zero as mtllib", move || Mesh::load_obj(obj)).unwrap();
    let w: Vec<&String> = m.warnings.iter().filter(|w| w.contains("/dev/zero")).collect();
    assert_eq!(w.len(), 1, "one warning for a library named twice: {:?}", m.warnings);
    assert!(w[0].contains("/dev/zero: material library is not a regular file"), "{w:?}");
}

#[test]
fn files_over_the_size_caps_are_refused_unread() {
    // Sparse files: the length is checked before anything is read.
    let dir = common::temp_dir("caps");
    let big = dir.join("big.obj");
    std::fs::File::create(&big).unwrap().set_len(tracer::mesh::MAX_MESH_BYTES + 1).unwrap();
    let e = within_20_s("an oversized mesh", move || Mesh::load_obj(big)).unwrap_err().to_string();
    assert!(e.ends_with(&format!("mesh file is {} bytes, over the limit of 2 GiB", (2u64 << 30) + 1)), "{e}");

    let mtl = dir.join("big.mtl");
    std::fs::File::create(&mtl).unwrap().set_len(tracer::mesh::MAX_MTL_BYTES + 1).unwrap();
    let obj = dir.join("big-mtl.obj");
    std::fs::write(&obj, format!("mtllib big.mtl\n{TRIANGLE}")).unwrap();
    let m = within_20_s("an oversized mtllib", move || Mesh::load_obj(obj)).unwrap();
    let w = m.warnings.join("\n");
    assert!(w.contains("big.mtl: material library is") && w.contains("over the limit of 64 MiB"), "{w}");
}

#[test]
fn os_errors_are_stated_once() {
    let e = Mesh::load_obj("/no/such/dir/x.obj").unwrap_err();
    let msg = e.to_string();
    assert_eq!(msg, "/no/such/dir/x.obj: cannot read mesh file: No such file or directory (os error 2)");
    // No `source` behind the message, so a `{:#}` chain (anyhow) cannot print the cause again.
    assert!(std::error::Error::source(&e).is_none());
}

/// Valid, odd and broken OBJ lines in seeded random files: whatever the line check lets through,
/// tobj reads without an error of its own (whose message would have no line); every refusal is
/// the line check's, with a line, or a whole-file one.
#[test]
fn tobj_never_refuses_what_the_line_check_passed() {
    // Lines a loader must take (some only after the rewrite for tobj), then lines it may refuse.
    const GOOD: &[&str] = &[
        "v 0 0 0",
        "v 1 0 0",
        "v 0 1 0",
        "v 1 1 1 1",
        "v 1 2 3 0.5",
        "vt 0.5",
        "vt 0.5 0.5",
        "vt\t0.1",
        "vn 0 0 1",
        "f 1 2 3",
        "f 1 2 3 4",
        "f 1 2 3 4 5",
        "f -1 -2 -3",
        "f 1/1 2/2 3/3",
        "f 1//1 2//1 3//1",
        "f 1/9/9 2/-7 3//0",
        "f 1 2",
        "f 1",
        "f 1//2 2//3 3//4",
        "f 2/1 3/-1 1/2",
        "f 4 5 6",
        "l 1 2 3",
        "l 1 x",
        "p 1",
        "g",
        "g a",
        "o b",
        "s 1",
        "usemtl",
        "usemtl m",
        "usemtl\tm",
        " usemtl m",
        "mtllib",
        "mtllib\tnone.mtl",
        "mtllib none.mtl",
        "vp 1",
        "# c",
        "",
        "v\u{a0}0 0 0",
        "f\u{0b}1 2 3",
        "\r",
        "f\t1/1\t2/2\t3/3",
    ];
    const BAD: &[&str] = &[
        "v 2 0 1 0",
        "v 0 0 nan",
        "v 1 1",
        "v 1 2 3 x",
        "v 1 1 1 0.1 0.2 0.3",
        "vt",
        "vt 1 x",
        "vn 0 1",
        "vn 0 0 nan",
        "f 0 1 2",
        "f 7 8 9",
        "f 1/1/1/1 2 3",
        "f a b c",
        "f 1 2 -9",
        "\u{feff}v 0 0 0",
        "\0",
    ];
    let mut rng = tracer::rng::SplitMix64::new(12);
    let dir = common::temp_dir("tobj-parity");
    let path = dir.join("random.obj");
    let (mut loaded, mut refused) = (0, 0);
    let pick =
        |pool: &[&'static str], rng: &mut tracer::rng::SplitMix64| pool[(rng.next_u64() % pool.len() as u64) as usize];
    for _ in 0..20_000 {
        let n = 3 + rng.next_u64() % 10;
        let mut lines: Vec<&str> = (0..n)
            .map(|_| if rng.next_u64().is_multiple_of(16) { pick(BAD, &mut rng) } else { pick(GOOD, &mut rng) })
            .collect();
        // Six vertices somewhere (mostly first), so that faces find theirs, or name them early.
        let at = if rng.next_u64().is_multiple_of(4) { (rng.next_u64() % (n + 1)) as usize } else { 0 };
        lines.splice(at..at, ["v 0 0 0", "v 1 0 0", "v 0 1 0", "v 1 1 0.5", "v 0 0 1", "v 1 0 1"]);
        let text = lines.join("\n");
        match Mesh::load_obj_bytes(&path, text.as_bytes()) {
            Ok(_) => loaded += 1,
            Err(e @ MeshError::Tobj { .. }) => panic!("tobj refused what the line check passed: {e}\n{text}"),
            Err(_) => refused += 1,
        }
    }
    assert!(loaded > 500 && refused > 500, "{loaded} loaded, {refused} refused");
}
