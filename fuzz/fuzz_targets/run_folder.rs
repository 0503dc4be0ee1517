//! Run folders on arbitrary bytes: the input is split into the files of one folder, written to a
//! fresh temporary folder, and fed to `compare` (the folder against itself), `report` (rewrites
//! REPORT.md, the tables and the plots in place, and the timing estimates of summary.csv and
//! the manifest's A/A control from raw.csv) and `merge` (into a sibling folder that does not
//! exist yet). An `Err` is the right answer to a corrupted folder; a panic, a hang or an
//! out-of-memory is a bug, and so is any change to the input files or any file written beside
//! the two folders (nothing a run folder says may make cullbench write outside `--out`). A report
//! that succeeds must be inert (issue 29): REPORT.md without raw HTML but `<br>`, REPORT.html with
//! its own two scripts only.
//!
//! Framing: sections separated by the line `--8<--` (`SEP` below), in this order: `summary.csv`,
//! `raw.csv`, `manifest.toml`, then optionally an image: a first line with its file name (kept
//! to `[A-Za-z0-9_.-]`, written under `images/`) and the PNG bytes; the same bytes are also written
//! under every `images/NAME.png` that summary.csv names (safe names only, at most 256), so that
//! `merge` gets past copying the images. A missing section is a missing file. `make_seeds.sh` builds inputs in this framing from the committed run folders.
//!
//! The code under test may write where a corrupted CSV or manifest points, so this target refuses
//! to run unless it is inside `sandbox.sh` (everything read-only but a fresh /tmp and the corpus
//! and artifact folders); an attempt to write outside shows up as "Read-only file system" and is
//! reported as a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Once;

const SEP: &[u8] = b"\n--8<--\n";
const FILES: [&str; 3] = ["summary.csv", "raw.csv", "manifest.toml"];

/// Exits unless the checkout is read-only (the sandbox) or `CULLBENCH_FUZZ_UNSANDBOXED` is set.
fn check_sandbox() {
    let probe = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!(".sandbox-probe-{}", std::process::id()));
    if fs::write(&probe, b"").is_ok() {
        let _ = fs::remove_file(&probe);
        if std::env::var_os("CULLBENCH_FUZZ_UNSANDBOXED").is_none() {
            eprintln!(
                "run_folder: the checkout is writable; run this target through fuzz/sandbox.sh (a corrupted \
                 run folder can make cullbench write anywhere), or set CULLBENCH_FUZZ_UNSANDBOXED=1"
            );
            std::process::exit(2);
        }
    }
}

fn split<'a>(mut data: &'a [u8], sep: &[u8]) -> Vec<&'a [u8]> {
    let mut parts = Vec::new();
    while let Some(i) = data.windows(sep.len()).position(|w| w == sep) {
        parts.push(&data[..i]);
        data = &data[i + sep.len()..];
    }
    parts.push(data);
    parts
}

/// `(name, bytes)` of the image section: the first line, kept to a safe single file name.
fn image(section: &[u8]) -> (String, &[u8]) {
    let (name, png) = match section.iter().position(|&b| b == b'\n') {
        Some(i) => (&section[..i], &section[i + 1..]),
        None => (section, &[][..]),
    };
    let mut name: String =
        name.iter().filter(|b| b.is_ascii_alphanumeric() || b"_.-".contains(b)).take(64).map(|&b| b as char).collect();
    if name.is_empty() || name.starts_with('.') {
        name.insert_str(0, "x");
    }
    (name, png)
}

/// The safe `NAME.png` of every `images/NAME.png` in the text, at most 256.
fn image_names(text: &[u8]) -> Vec<String> {
    let safe = |b: &u8| b.is_ascii_alphanumeric() || b"_.-".contains(b);
    let mut names: Vec<String> = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.windows(7).position(|w| w == b"images/") {
        rest = &rest[i + 7..];
        let n = rest.iter().take_while(|b| safe(b)).count();
        let name = String::from_utf8_lossy(&rest[..n]).into_owned();
        if name.ends_with(".png") && !name.starts_with('.') && n <= 64 && !names.contains(&name) {
            names.push(name);
        }
        if names.len() == 256 {
            break;
        }
    }
    names
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// An error from a write outside /tmp and the fuzz folders: a write cullbench must not attempt.
/// `CULLBENCH_FUZZ_VERBOSE=1` prints every error (to see how far the seeds get).
fn assert_no_escape(what: &str, r: &anyhow::Result<impl std::fmt::Debug>) {
    if let Err(e) = r {
        let msg = format!("{e:#}");
        if std::env::var_os("CULLBENCH_FUZZ_VERBOSE").is_some() {
            eprintln!("run_folder: {what}: {msg}");
        }
        assert!(!msg.contains("os error 30"), "{what} tried to write outside its folders: {msg}");
    }
}

fuzz_target!(|data: &[u8]| {
    static SANDBOX: Once = Once::new();
    SANDBOX.call_once(check_sandbox);

    // top/a/b/{run,out}: a relative escape of one to three levels lands in a folder checked below.
    let top: PathBuf = std::env::temp_dir().join(format!("cullbench-fuzz-run_folder-{}", std::process::id()));
    let base = top.join("a").join("b");
    let (dir, out) = (base.join("run"), base.join("out"));
    let _ = fs::remove_dir_all(&top);
    fs::create_dir_all(dir.join("images")).expect("create the temporary run folder");

    let sections = split(data, SEP);
    let mut inputs: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    for (name, bytes) in FILES.iter().zip(&sections) {
        inputs.push((dir.join(name), bytes.to_vec()));
    }
    if let Some(s) = sections.get(3) {
        let (name, png) = image(s);
        inputs.push((dir.join("images").join(name), png.to_vec()));
        for n in image_names(sections[0]) {
            let p = dir.join("images").join(n);
            if !inputs.iter().any(|(q, _)| *q == p) {
                inputs.push((p, png.to_vec()));
            }
        }
    }
    for (p, bytes) in &inputs {
        fs::write(p, bytes).expect("write an input file");
    }

    let r = cullbench::analysis::compare::compare_dirs(&dir, &dir, &Default::default());
    assert_no_escape("compare", &r);
    let r = cullbench::commands::report::run(&dir, false);
    assert_no_escape("report", &r);
    if r.is_ok() {
        let md = fs::read_to_string(dir.join("REPORT.md")).expect("REPORT.md written");
        for e in pulldown_cmark::Parser::new_ext(&md, pulldown_cmark::Options::ENABLE_TABLES) {
            if let pulldown_cmark::Event::Html(h) | pulldown_cmark::Event::InlineHtml(h) = e {
                assert!(h.trim() == "<br>", "REPORT.md holds raw HTML {h:?}");
            }
        }
        let html = fs::read_to_string(dir.join("REPORT.html")).expect("REPORT.html written");
        assert_eq!(html.matches("<script").count(), 2, "REPORT.html holds a script of the folder's");
    }
    let r = cullbench::commands::merge::run(std::slice::from_ref(&dir), &out);
    assert_no_escape("merge", &r);
    if r.is_ok() {
        for f in ["summary.csv", "raw.csv", "manifest.toml", "REPORT.md"] {
            assert!(out.join(f).is_file(), "merge succeeded without writing {f}");
        }
    }

    // No input changed but the two report rewrites (summary.csv's estimates and the manifest's
    // A/A control, recomputed from raw.csv), nothing written beside the folders.
    for (p, bytes) in inputs.iter().filter(|(p, _)| !p.ends_with("summary.csv") && !p.ends_with("manifest.toml")) {
        let now = fs::read(p).unwrap_or_else(|e| panic!("{}: input file gone: {e}", p.display()));
        assert!(now == *bytes, "{}: input file changed ({} bytes, was {})", p.display(), now.len(), bytes.len());
    }
    assert_eq!(entries(&top), ["a"], "a file written beside the run folder");
    assert_eq!(entries(&top.join("a")), ["b"], "a file written beside the run folder");
    let mut b = entries(&base);
    b.retain(|e| e != "out");
    assert_eq!(b, ["run"], "a file written beside the run folder");

    let _ = fs::remove_dir_all(&top);
});
