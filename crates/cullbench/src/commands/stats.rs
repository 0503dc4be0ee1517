//! `cullbench stats`: the mesh properties of OBJ files and generated specs.

use crate::cli::StatsArgs;
use crate::mesh::properties::MeshProperties;
use crate::mesh::source;
use crate::results::escape::terminal;
use anyhow::Result;
use std::fmt::Write as _;
use std::process::ExitCode;

pub fn run(a: &StatsArgs) -> Result<ExitCode> {
    let mut all = Vec::new();
    for f in &a.files {
        let (mesh, st) = source::load_with_properties(f)?;
        for w in &mesh.warnings {
            eprintln!("cullbench: warning: {}", crate::results::escape::one_line(w));
        }
        all.push(st);
    }
    if a.json {
        println!("{}", crate::results::escape::json(&all));
    } else {
        print!("{}", terminal(&stats_table(&all)));
    }
    Ok(ExitCode::SUCCESS)
}

/// A readable fixed-width table of mesh statistics.
pub fn stats_table(all: &[MeshProperties]) -> String {
    let mut s = String::new();
    // Names on one line each (a line feed in a file name would split its row), padded by what shows.
    let names: Vec<String> = all.iter().map(|m| crate::results::escape::one_line(&m.file).into_owned()).collect();
    let w = names.iter().map(|n| n.chars().count()).max().unwrap_or(4).max(4);
    let _ = writeln!(
        s,
        "{:<w$}  {:>9}  {:>9}  {:>16}  {:>13}  {:>10}  {:>12}  {:>10}  bbox",
        "file",
        "triangles",
        "vertices",
        "longest_side_avg",
        "neighbors_avg",
        "degenerate",
        "unreferenced",
        "duplicates"
    );
    for (m, name) in all.iter().zip(&names) {
        let _ = writeln!(
            s,
            "{:<w$}  {:>9}  {:>9}  {:>16.6}  {:>13.6}  {:>10}  {:>12}  {:>10}  [{:.4}, {:.4}, {:.4}] .. [{:.4}, \
             {:.4}, {:.4}]",
            name,
            m.triangles,
            m.vertices,
            m.longest_side_avg,
            m.neighbors_avg,
            m.degenerate,
            m.unreferenced,
            m.duplicate_positions,
            m.bbox_min[0],
            m.bbox_min[1],
            m.bbox_min[2],
            m.bbox_max[0],
            m.bbox_max[1],
            m.bbox_max[2],
        );
    }
    s
}
