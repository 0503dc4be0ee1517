//! Rules of the codebase's shape, checked on the sources of both crates (ARCHITECTURE.md):
//! - the `cullbench` crate's top-level modules depend one way, down the layers below, and `cli`
//!   imports nothing of the crate;
//! - no import cycle between the top-level modules of either crate;
//! - no source line over 120 columns (rustfmt's `max_width`, which it silently gives up on inside
//!   long strings and macros);
//! - no function over 100 lines in `cullbench`, 150 in the tracer.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers of `cullbench`, top first; a module may use only modules of a later (lower) entry.
const LAYERS: [&[&str]; 8] =
    [&["commands"], &["cli"], &["history"], &["run", "report"], &["config", "analysis"], &["mesh"], &["results"], &[]];

fn rs_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else { return out };
    let mut entries: Vec<PathBuf> = rd.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            out.extend(rs_files(&p));
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
    out
}

/// The top-level module a source file belongs to (`src/run/plan.rs` -> `run`); `None` for the
/// crate root files.
fn top_module(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.trim_end_matches(".rs").to_string();
    (!matches!(name.as_str(), "lib" | "main")).then_some(name)
}

/// Identifiers at the start of each path after `crate::` in a line of code, including the
/// members of `crate::{a, b::c}`.
fn crate_refs(line: &str) -> Vec<String> {
    let code = line.split("//").next().unwrap_or("");
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().last();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // `mycrate::`, not `crate::`
        }
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for item in group[..end].split(',') {
                let id: String = item.trim().chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                if !id.is_empty() {
                    out.push(id);
                }
            }
        } else {
            let id: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if !id.is_empty() {
                out.push(id);
            }
        }
    }
    out
}

/// Module -> the other top-level modules it refers to.
fn dependencies(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut deps: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in rs_files(src) {
        let Some(m) = top_module(src, &f) else { continue };
        let entry = deps.entry(m.clone()).or_default();
        for line in std::fs::read_to_string(&f).unwrap().lines() {
            for r in crate_refs(line) {
                if r != m {
                    entry.insert(r);
                }
            }
        }
    }
    deps
}

/// A cycle in the module graph, if any, as a path `a -> b -> ... -> a`.
fn find_cycle(deps: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        deps: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = stack.iter().position(|s| s == n) {
            let mut c = stack[i..].to_vec();
            c.push(n.to_string());
            return Some(c);
        }
        if done.contains(n) {
            return None;
        }
        stack.push(n.to_string());
        for d in deps.get(n).into_iter().flatten() {
            if deps.contains_key(d)
                && let Some(c) = visit(d, deps, stack, done)
            {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    deps.keys().find_map(|n| visit(n, deps, &mut Vec::new(), &mut done))
}

fn crate_dir(name: &str) -> PathBuf {
    common::repo().join("crates").join(name)
}

#[test]
fn cullbench_layers_depend_one_way() {
    let deps = dependencies(&crate_dir("cullbench").join("src"));
    let rank = |m: &str| LAYERS.iter().position(|l| l.contains(&m));
    let mut bad = Vec::new();
    for (m, ds) in &deps {
        let Some(rm) = rank(m) else {
            bad.push(format!("module `{m}` is in no layer (add it to LAYERS and ARCHITECTURE.md)"));
            continue;
        };
        for d in ds {
            if m == "cli" {
                bad.push(format!("`cli` uses `{d}`: it must import nothing of the crate"));
            } else if rank(d).is_none_or(|rd| rd <= rm) {
                bad.push(format!("`{m}` uses `{d}`, which is not in a lower layer"));
            }
        }
    }
    assert!(bad.is_empty(), "layer violations:\n{}", bad.join("\n"));
    assert!(deps.contains_key("results") && deps.contains_key("commands"), "{deps:?}");
}

#[test]
fn no_import_cycle_between_top_level_modules() {
    for krate in ["cullbench", "tracer"] {
        let deps = dependencies(&crate_dir(krate).join("src"));
        assert!(deps.len() > 5, "{krate}: found only {deps:?}");
        if let Some(c) = find_cycle(&deps) {
            panic!("{krate}: import cycle {}", c.join(" -> "));
        }
    }
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.insert("a".into(), ["b".to_string()].into());
    g.insert("b".into(), ["c".to_string()].into());
    g.insert("c".into(), ["a".to_string()].into());
    assert_eq!(find_cycle(&g).unwrap(), ["a", "b", "c", "a"]);
    g.insert("c".into(), BTreeSet::new());
    assert_eq!(find_cycle(&g), None);
    assert_eq!(crate_refs("use crate::{a, b::c}; x(crate::d::e) // crate::f"), ["a", "b", "d"]);
}

fn sources(krate: &str) -> Vec<PathBuf> {
    ["src", "tests", "benches"].iter().flat_map(|d| rs_files(&crate_dir(krate).join(d))).collect()
}

#[test]
fn no_line_over_120_columns() {
    let mut bad = Vec::new();
    for krate in ["cullbench", "tracer"] {
        for f in sources(krate) {
            for (i, line) in std::fs::read_to_string(&f).unwrap().lines().enumerate() {
                let cols = line.chars().count();
                if cols > 120 {
                    bad.push(format!("{}:{}: {cols} columns", f.display(), i + 1));
                }
            }
        }
    }
    assert!(bad.is_empty(), "lines over 120 columns:\n{}", bad.join("\n"));
}

/// Functions longer than `limit` lines, from the `fn` line to the closing brace at the same
/// indentation (the layout rustfmt gives).
fn long_functions(file: &Path, limit: usize) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let indent = l.len() - t.len();
        let is_fn = ["fn ", "pub fn ", "pub(crate) fn ", "unsafe fn ", "pub unsafe fn ", "const fn ", "pub const fn "]
            .iter()
            .any(|p| t.starts_with(p));
        if !is_fn || t.ends_with(';') {
            continue;
        }
        let close = format!("{}}}", " ".repeat(indent));
        if let Some(end) = lines[i..].iter().position(|x| *x == close || x.starts_with(&format!("{close} ")))
            && end + 1 > limit
        {
            let name: String = t.split("fn ").nth(1).unwrap_or("").chars().take_while(|c| *c != '(').collect();
            out.push(format!("{}:{}: fn {name} is {} lines", file.display(), i + 1, end + 1));
        }
    }
    out
}

#[test]
fn no_function_over_the_limit() {
    let mut bad = Vec::new();
    for (krate, limit) in [("cullbench", 100), ("tracer", 150)] {
        for f in rs_files(&crate_dir(krate).join("src")) {
            bad.extend(long_functions(&f, limit));
        }
    }
    assert!(bad.is_empty(), "functions over the limit:\n{}", bad.join("\n"));
}
