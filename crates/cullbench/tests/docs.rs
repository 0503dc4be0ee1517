//! The front door and the committed results: the README stays short, every relative link in the
//! README, `docs/` and the results index resolves, and every committed run is current (its
//! manifest's experiment hash matches the experiment file, no experiment has two committed runs,
//! and the index names every run folder).

mod common;
use common::repo;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Markdown and HTML link targets in `text`: `](target)` and `src="..."` / `href="..."`.
fn targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (open, close) in [("](", ')'), ("src=\"", '"'), ("href=\"", '"')] {
        let mut rest = text;
        while let Some(i) = rest.find(open) {
            rest = &rest[i + open.len()..];
            let end = rest.find(close).unwrap_or(rest.len());
            // `[text](target "title")`: the target ends at the first space.
            out.push(rest[..end].split(' ').next().unwrap_or("").to_string());
        }
    }
    out
}

fn is_external(t: &str) -> bool {
    t.is_empty() || t.starts_with('#') || t.contains("://") || t.starts_with("mailto:")
}

/// Every relative link of one Markdown file that does not resolve, as `file: target`.
fn broken_links(file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    // Code blocks and spans hold examples, not links.
    let mut prose = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            let unspanned: String = line.split('`').step_by(2).collect::<Vec<_>>().join(" ");
            prose.push_str(&unspanned);
            prose.push('\n');
        }
    }
    targets(&prose)
        .into_iter()
        .filter(|t| !is_external(t))
        .filter(|t| {
            let path = percent_decoded(t.split('#').next().unwrap_or(""));
            !file.parent().unwrap().join(&path).exists()
        })
        .map(|t| format!("{}: {t}", file.strip_prefix(repo()).unwrap_or(file).display()))
        .collect()
}

/// A link target with its `%XX` escapes decoded (a report escapes `@` and spaces in names).
fn percent_decoded(t: &str) -> String {
    let b = t.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(std::str::from_utf8(h).ok()?, 16).ok());
        match (b[i], hex) {
            (b'%', Some(v)) => {
                out.push(v);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn markdown_files() -> Vec<PathBuf> {
    let root = repo();
    let mut files = vec![root.join("README.md"), root.join("results/README.md"), root.join("ARCHITECTURE.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap().flatten() {
        if e.path().extension().is_some_and(|x| x == "md") {
            files.push(e.path());
        }
    }
    reports(&root.join("results"), &mut files);
    files
}

/// Every committed REPORT.md under `dir` (a lean copy must link only what it keeps).
fn reports(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() && !p.is_symlink() {
            reports(&p, out);
        } else if p.file_name().is_some_and(|n| n == "REPORT.md") {
            out.push(p);
        }
    }
}

#[test]
fn readme_is_short_and_every_relative_link_resolves() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(lines <= 150, "README.md has {lines} lines; details belong in docs/");
    let files = markdown_files();
    assert!(files.len() >= 6, "README, results index, ARCHITECTURE and the docs pages: {files:?}");
    let broken: Vec<String> = files.iter().flat_map(|f| broken_links(f)).collect();
    assert!(broken.is_empty(), "links that do not resolve:\n{}", broken.join("\n"));
}

#[test]
fn every_docs_page_starts_with_what_it_answers() {
    for f in markdown_files().into_iter().filter(|f| f.parent().unwrap().ends_with("docs")) {
        let text = std::fs::read_to_string(&f).unwrap();
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        assert!(lines.next().is_some_and(|l| l.starts_with("# ")), "{}: a title first", f.display());
        let first = lines.next().unwrap_or("");
        assert!(first.starts_with("*Answers:"), "{}: the first paragraph says what it answers: {first}", f.display());
    }
}

#[test]
fn the_link_checker_sees_a_broken_link() {
    let d = common::tmpdir("links");
    let f = d.join("page.md");
    let text = "[ok](page.md) [enc](pa%67e.md) [gone](missing.md#x) [web](https://x.org) `[code](nope)`\n";
    std::fs::write(&f, text).unwrap();
    assert_eq!(broken_links(&f).len(), 1, "{:?}", broken_links(&f));
}

/// Every `manifest.toml` under `results/`.
fn manifests(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            manifests(&p, out);
        } else if p.file_name().is_some_and(|n| n == "manifest.toml") {
            out.push(p);
        }
    }
}

#[test]
fn committed_runs_are_current_and_indexed() {
    let root = repo();
    let mut found = Vec::new();
    manifests(&root.join("results"), &mut found);
    assert!(found.len() >= 4, "{found:?}");
    let index = std::fs::read_to_string(root.join("results/README.md")).unwrap();
    let mut by_file: std::collections::HashMap<String, Vec<PathBuf>> = Default::default();
    for m in &found {
        let t: toml::Table = toml::from_str(&std::fs::read_to_string(m).unwrap()).unwrap();
        let file = t["experiment_file"].as_str().unwrap().to_string();
        let want = t["experiment_sha256"].as_str().unwrap();
        let bytes = std::fs::read(root.join(&file)).unwrap_or_else(|e| panic!("{}: {file}: {e}", m.display()));
        let got: String = Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(got, want, "{}: run of an older {file}; redo the run", m.display());
        let run = m.parent().unwrap().strip_prefix(root.join("results")).unwrap();
        let top = run.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
        assert!(index.contains(&format!("`{top}/")), "results/README.md does not name {top}/");
        by_file.entry(file).or_default().push(m.clone());
    }
    // A measurement session in rounds (`anchors/rounds-<commit>/r1`, `r2`, ...; scripts/anchor-session.sh)
    // runs each experiment once per round by design: its rounds count as one run.
    let session = |m: &PathBuf| -> PathBuf {
        let mut folder = PathBuf::new();
        for c in m.components() {
            folder.push(c);
            if c.as_os_str().to_string_lossy().starts_with("rounds-") {
                return folder;
            }
        }
        m.clone()
    };
    for (file, runs) in by_file {
        let mut runs: Vec<_> =
            runs.iter().filter(|m| !m.to_string_lossy().contains("/baseline/")).map(session).collect();
        runs.sort();
        runs.dedup();
        assert!(runs.len() <= 1, "{file} has {} committed runs (superseded ones go): {runs:?}", runs.len());
    }
}

/// A clone without `../shared/anchors` still gets the project's own yardstick from a session:
/// anchor-ratios.py on rounds holding only cullbench's runs (no brute.txt, no embree.txt) prints
/// the BVH against Embree in the same renderer, as the full session's table does.
#[test]
fn anchor_ratios_without_the_anchors_give_the_ratios_inside_cullbench() {
    let src = repo().join("results/anchors/rounds-275e560");
    let d = common::tmpdir("no-anchors");
    for r in ["r1", "r2"] {
        for run in ["bvh", "embree", "kernels-320", "kernels-640"] {
            let to = d.join(r).join(run);
            std::fs::create_dir_all(&to).unwrap();
            std::fs::copy(src.join(r).join(run).join("summary.csv"), to.join("summary.csv")).unwrap();
        }
    }
    let o = std::process::Command::new("python3")
        .arg(repo().join("scripts/anchor-ratios.py"))
        .arg(&d)
        .output()
        .expect("python3 runs");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("2 rounds without the anchors"), "{out}");
    let row = out.lines().find(|l| l.starts_with("| BVH / Embree, both in cullbench")).expect("the BVH row");
    // Five sizes, each a median with its range, none missing.
    assert_eq!(row.matches("x [").count(), 5, "{row}");
    assert!(!out.contains("/ C "), "no C kernel rows without the anchors: {out}");
}
