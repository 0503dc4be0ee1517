//! The committed record stays lean and portable (issue 32): the tracked files under `results/`
//! stay within a size budget (no REPORT.html, no per-cell renders: `cullbench report` and
//! `report --renders` make them again), and no tracked file under `results/` or `docs/` names
//! an absolute path of the machine it was made on. Each check is also run on a planted fault,
//! so that it is seen to fail.

mod common;
use common::repo;
use std::path::{Path, PathBuf};

/// The budget of the tracked files under `results/`, bytes.
const BUDGET: u64 = 15_000_000;
/// The largest one file may be (a figure, a CSV of raw samples).
const MAX_FILE: u64 = 1_500_000;

/// The tracked files under `dirs` (git's index), or every file when this is not a git checkout
/// (a source tarball).
fn tracked(dirs: &[&str]) -> Vec<PathBuf> {
    let root = repo();
    let o = std::process::Command::new("git").arg("-C").arg(&root).args(["ls-files", "-z", "--"]).args(dirs).output();
    match o {
        Ok(o) if o.status.success() => o
            .stdout
            .split(|b| *b == 0)
            .filter(|p| !p.is_empty())
            .map(|p| root.join(String::from_utf8_lossy(p).as_ref()))
            .filter(|p| p.is_file())
            .collect(),
        _ => {
            let mut out = Vec::new();
            for d in dirs {
                walk(&root.join(d), &mut out);
            }
            out
        }
    }
}

fn walk(d: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(d).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() && !p.is_symlink() {
            walk(&p, out);
        } else if p.is_file() {
            out.push(p);
        }
    }
}

/// What breaks the budget among `files` (path, bytes): the total, any file over `MAX_FILE`,
/// and files that `cullbench report` makes again (REPORT.html, `images/`, SVG figures).
fn over_budget(files: &[(String, u64)]) -> Vec<String> {
    let mut out = Vec::new();
    let total: u64 = files.iter().map(|f| f.1).sum();
    if total > BUDGET {
        out.push(format!("results/ holds {total} bytes, over its budget of {BUDGET}"));
    }
    for (p, n) in files {
        if *n > MAX_FILE {
            out.push(format!("{p}: {n} bytes, over {MAX_FILE} for one file"));
        }
        // The committed smoke baseline keeps its renders: the test suite compares every new smoke
        // run's images with them pixel by pixel (results/baseline/README.md).
        let baseline_render = p.starts_with("results/baseline/smoke/images/");
        let regenerated =
            p.ends_with("REPORT.html") || (p.contains("/images/") && !baseline_render) || p.ends_with(".svg");
        if regenerated {
            out.push(format!("{p}: made again by `cullbench report` (--renders); not committed"));
        }
    }
    out
}

#[test]
fn committed_results_stay_within_their_size_budget() {
    let root = repo();
    let files: Vec<(String, u64)> = tracked(&["results"])
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(&root).unwrap_or(p).display().to_string();
            (rel, std::fs::metadata(p).map(|m| m.len()).unwrap_or(0))
        })
        .collect();
    assert!(files.len() > 10, "no committed results found under {}", root.display());
    let bad = over_budget(&files);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    // A large PNG added to a run folder, a REPORT.html, a render: each is caught.
    let mut planted = files.clone();
    planted.push(("results/reproduce/plots/huge.png".into(), 20_000_000));
    planted.push(("results/reproduce/REPORT.html".into(), 10));
    planted.push(("results/reproduce/table1/images/a.png".into(), 10));
    let bad = over_budget(&planted);
    assert_eq!(bad.len(), 4, "{bad:?}");
}

/// Absolute paths of a machine in `text`: `/work/`, `/tmp/`, `/home/`, `/root/`, `/Users/`,
/// `/mnt/`, `/var/tmp/` at the start of a path (not inside a URL or a relative path).
fn machine_paths(text: &str) -> Vec<String> {
    const ROOTS: [&str; 7] = ["/work/", "/tmp/", "/home/", "/root/", "/Users/", "/mnt/", "/var/tmp/"];
    let b = text.as_bytes();
    let mut out = Vec::new();
    for root in ROOTS {
        let mut from = 0;
        while let Some(i) = text[from..].find(root) {
            let at = from + i;
            from = at + root.len();
            // Preceded by a path or URL character: part of something else (`a/tmp/`, `x.org/home/`).
            let before = if at == 0 { b' ' } else { b[at - 1] };
            if before.is_ascii_alphanumeric() || b"_.-~/:".contains(&before) {
                continue;
            }
            let end =
                text[at..].find(|c: char| c.is_whitespace() || "\"'`),]".contains(c)).map_or(text.len(), |e| at + e);
            out.push(text[at..end].to_string());
        }
    }
    out
}

#[test]
fn no_tracked_file_names_a_path_of_the_machine_it_ran_on() {
    let root = repo();
    let mut bad = Vec::new();
    for p in tracked(&["results", "docs"]) {
        let Ok(text) = std::fs::read_to_string(&p) else { continue }; // PNGs and other binaries
        for m in machine_paths(&text) {
            bad.push(format!("{}: {m}", p.strip_prefix(&root).unwrap_or(&p).display()));
        }
    }
    assert!(bad.is_empty(), "absolute machine paths in tracked files:\n{}", bad.join("\n"));
    // The check sees a temporary folder, a home and the work folder, and leaves URLs and
    // relative paths alone.
    let planted = "command_line = \"/tmp/cb/cullbench run x --out /work/main/results/x\"\nsee ~/home/ or \
                   https://example.org/home/x and results/tmp/a, `/home/someone/x`";
    assert_eq!(machine_paths(planted), ["/work/main/results/x", "/tmp/cb/cullbench", "/home/someone/x"]);
}

/// A committed copy of a run (its images and REPORT.html removed) reports without them, keeps
/// saying where they went, and `report --renders` draws them again byte for byte; a copy whose
/// counters do not match this build's renders is refused, not drawn.
#[test]
fn a_copy_without_images_reports_and_report_renders_draws_them_again() {
    let d = common::tmpdir("lean");
    let full = d.join("full");
    // From the repository root, as a committed run is made: the manifest names the experiment
    // file relative to it.
    let o =
        common::bin().current_dir(repo()).args(["run", "experiments/smoke.toml", "--out"]).arg(&full).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = std::fs::read_to_string(full.join("manifest.toml")).unwrap();
    assert!(m.contains("experiment_file = \"experiments/smoke.toml\""), "{m}");
    let lean = d.join("lean");
    std::fs::create_dir(&lean).unwrap();
    for f in ["manifest.toml", "summary.csv", "raw.csv"] {
        std::fs::copy(full.join(f), lean.join(f)).unwrap();
    }
    let o = common::bin().arg("report").arg(&lean).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = std::fs::read_to_string(lean.join("REPORT.md")).unwrap();
    assert!(report.contains("(not kept)") && report.contains("cullbench report --renders"), "{report}");
    assert!(!report.contains("](images/"), "a link to an image the copy lacks:\n{report}");
    // The machine table has a header with labels (issue 32: its header row was empty).
    assert!(report.contains("| what | value |") && !report.contains("| | |"), "{report}");
    common::browser_check(&lean.join("REPORT.html"), "report-lean");
    let o = common::bin().current_dir(repo()).arg("report").arg("--renders").arg(&lean).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut n = 0;
    for e in std::fs::read_dir(full.join("images")).unwrap().flatten() {
        let again = std::fs::read(lean.join("images").join(e.file_name())).unwrap();
        assert!(again == std::fs::read(e.path()).unwrap(), "{:?} differs", e.file_name());
        n += 1;
    }
    assert!(n >= 8, "{n} images");
    assert!(!std::fs::read_to_string(lean.join("REPORT.md")).unwrap().contains("(not kept)"));
    // Counters this build does not reproduce: refused, with the cell and the counter.
    std::fs::remove_dir_all(lean.join("images")).unwrap();
    common::edit_summary(&lean, "distance", "object_tests", "12345");
    let o = common::bin().current_dir(repo()).arg("report").arg("--renders").arg(&lean).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("distance") && e.contains("object_tests"), "{e}");
}
