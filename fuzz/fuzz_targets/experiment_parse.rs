//! The experiment-file parser (TOML, then every check of keys and values) on arbitrary bytes.
//! Relative mesh paths resolve against this crate's folder, so `../meshes/dolphin.obj` exists and
//! the fuzzer can reach the checks that come after the mesh list.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiment.toml");
    if let Ok(e) = cullbench::config::experiment::Experiment::parse(&path, data, false) {
        // A parsed experiment has cells and a sane image size.
        assert!(!e.modes.is_empty() && !e.meshes.is_empty() && !e.kernels.is_empty());
        assert!(e.width >= 1 && e.height >= 1 && e.repetitions >= 1);
    }
    let _ = cullbench::config::experiment::Experiment::parse(Path::new("experiment.toml"), data, true);
});
