//! Scene files on arbitrary bytes: TOML, the typed and the non-finite checks (`parse`), then the
//! scene built around a few mesh bounds (`build`: frame conversion, materials, lookups and
//! `Scene::validate`). Nothing is rendered (too slow per execution); instead a built scene must
//! validate and give finite primary rays. An `Err` is the right answer to garbage; a panic or a
//! hang is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

/// Mesh bounds: a unit cube, a tiny and a huge mesh, a flat one and one far from the origin.
const BOUNDS: [([f32; 3], [f32; 3]); 5] = [
    ([-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]),
    ([0.0, 0.0, 0.0], [1e-6, 1e-6, 1e-6]),
    ([-1e6, -1e6, -1e6], [1e6, 1e6, 1e6]),
    ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]),
    ([1e6, 1e6, 1e6], [1e6 + 1.0, 1e6 + 1.0, 1e6 + 1.0]),
];
const W: u32 = 8;
const H: u32 = 6;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(f) = cullbench::config::scene_file::parse(Path::new("scene.toml"), text) else { return };
    for (lo, hi) in BOUNDS {
        let Ok(scene) = cullbench::config::scene_file::build(Some(&f), "scene.toml", lo.into(), hi.into(), W, H) else {
            continue;
        };
        if let Err(e) = scene.validate() {
            panic!("build accepted a scene that validate refuses: {e}");
        }
        // The camera the renderer would use: every primary ray (corners and centre) is finite.
        let basis = scene.camera.basis();
        for (x, y) in [(0, 0), (W - 1, 0), (0, H - 1), (W - 1, H - 1), (W / 2, H / 2)] {
            let r = basis.ray(x, y);
            assert!(
                r.origin.is_finite() && r.dir.is_finite(),
                "bounds {lo:?}..{hi:?}: pixel ({x}, {y}) gives a non-finite primary ray {r:?} (camera {:?})",
                scene.camera
            );
        }
    }
});
