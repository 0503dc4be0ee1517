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
            let path = t.split('#').next().unwrap_or("").replace("%20", " ");
            !file.parent().unwrap().join(&path).exists()
        })
        .map(|t| format!("{}: {t}", file.strip_prefix(repo()).unwrap_or(file).display()))
        .collect()
}

fn markdown_files() -> Vec<PathBuf> {
    let root = repo();
    let mut files = vec![root.join("README.md"), root.join("results/README.md"), root.join("ARCHITECTURE.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap().flatten() {
        if e.path().extension().is_some_and(|x| x == "md") {
            files.push(e.path());
        }
    }
    files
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
    std::fs::write(&f, "[ok](page.md) [gone](missing.md#x) [web](https://x.org) `[code](nope)`\n").unwrap();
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
