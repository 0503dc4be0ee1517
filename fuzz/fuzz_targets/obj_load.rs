//! The OBJ loading path on arbitrary bytes: the line check, tobj, index and coordinate checks,
//! degenerate-triangle dropping, and the statistics over what loaded. Any panic, hang or
//! out-of-memory is a bug; an `Err` is the expected answer to garbage.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    // A path whose folder does not exist, so `mtllib` lines are "missing" without touching disk.
    let path = Path::new("/nonexistent-fuzz-dir/input.obj");
    if let Ok((mesh, scan)) = tracer::Mesh::load_obj_bytes(path, data) {
        assert!(mesh.triangle_count() > 0);
        let stats = cullbench::mesh::properties::mesh_properties(&mesh, Some(&scan));
        assert_eq!(stats.triangles, mesh.triangle_count());
        for i in 0..mesh.triangle_count() {
            let n = mesh.geometric_normal(i);
            assert!(n.is_finite());
        }
    }
});
