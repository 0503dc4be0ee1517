//! `cullbench run`, `cullbench reproduce` and `cullbench merge`.

use crate::experiment::Experiment;
use crate::manifest::Manifest;
use crate::mesh_cmds::write_atomic;
use crate::outputs::{self, Group};
use crate::runner::{self, RawRow, RunOptions, SummaryRow, read_csv, write_csv};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (k, n) = s.split_once('/').with_context(|| format!("--shard {s}: the form is K/N, e.g. 1/4"))?;
    let (k, n): (usize, usize) = (
        k.parse().with_context(|| format!("--shard {s}: K is not a whole number"))?,
        n.parse().with_context(|| format!("--shard {s}: N is not a whole number"))?,
    );
    if n == 0 || k == 0 || k > n {
        bail!("--shard {s}: needs 1 <= K <= N");
    }
    Ok((k, n))
}

fn report_outcome(name: &str, out: &Path, o: &runner::RunOutcome) -> ExitCode {
    eprintln!("cullbench: {name}: {} cells in {}", o.rows.len(), out.display());
    if o.conservative_failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        for f in &o.conservative_failures {
            eprintln!("cullbench: DIFFERENCE: conservative mode changed the image: {f}");
        }
        ExitCode::from(1)
    }
}

/// `cullbench run`; with `baseline` (a folder and a time tolerance), the finished run is then
/// compared with it (exit 1 if either the run or the comparison found a difference).
pub fn run(
    file: &Path,
    out: Option<PathBuf>,
    resume: bool,
    quick: bool,
    shard: Option<&str>,
    baseline: Option<(&Path, f64)>,
) -> Result<ExitCode> {
    let exp = Experiment::load(file, quick)?;
    let shard = shard.map(parse_shard).transpose()?;
    let out = out.unwrap_or_else(|| PathBuf::from("results/latest").join(&exp.name));
    let o = runner::run(&exp, &RunOptions { out: out.clone(), resume, quick, shard })?;
    let code = report_outcome(&exp.name, &out, &o);
    match baseline {
        None => Ok(code),
        Some((base, tol)) => {
            let cmp = crate::compare::run(base, &out, tol, "md")?;
            Ok(if code != ExitCode::SUCCESS { code } else { cmp })
        }
    }
}

/// The experiments `reproduce` runs: the paper's Table 1 and Table 2.
pub const PAPER_EXPERIMENTS: [&str; 2] = ["table1.toml", "table2.toml"];

fn experiments_dir() -> Result<PathBuf> {
    let here = PathBuf::from("experiments");
    if here.join(PAPER_EXPERIMENTS[0]).is_file() {
        return Ok(here);
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments");
    if src.join(PAPER_EXPERIMENTS[0]).is_file() {
        return Ok(src);
    }
    bail!("experiments/{}: not found; run reproduce from the cullbench checkout", PAPER_EXPERIMENTS[0])
}

pub fn reproduce(out: Option<PathBuf>, quick: bool, resume: bool) -> Result<ExitCode> {
    let out = out.unwrap_or_else(|| PathBuf::from("results/latest"));
    let dir = experiments_dir()?;
    let mut code = ExitCode::SUCCESS;
    let mut exps = Vec::new();
    for f in PAPER_EXPERIMENTS {
        let exp = Experiment::load(&dir.join(f), quick)?;
        let sub = out.join(&exp.name);
        let o = runner::run(&exp, &RunOptions { out: sub.clone(), resume, quick, shard: None })?;
        if report_outcome(&exp.name, &sub, &o) != ExitCode::SUCCESS {
            code = ExitCode::from(1);
        }
        exps.push((exp, o.rows));
    }
    let manifests: Vec<Manifest> = exps
        .iter()
        .map(|(e, _)| {
            let p = out.join(&e.name).join("manifest.toml");
            std::fs::read_to_string(&p).ok().and_then(|s| toml::from_str(&s).ok()).unwrap_or_default()
        })
        .collect();
    let groups: Vec<Group> = exps
        .iter()
        .map(|(e, rows)| Group { name: &e.name, description: &e.description, rows, prefix: format!("{}/", e.name) })
        .collect();
    outputs::write_outputs(&out, "cullbench: the paper's Tables 1 and 2 reproduced", &groups, &manifests)?;
    let all: Vec<SummaryRow> = exps.iter().flat_map(|(_, r)| r.iter().cloned()).collect();
    write_csv(&out.join("summary.csv"), &all)?;
    eprintln!("cullbench: report in {}", out.join("REPORT.md").display());
    Ok(code)
}

pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    if dirs.is_empty() {
        bail!("merge: give at least one run folder");
    }
    std::fs::create_dir_all(out.join("images")).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut rows: Vec<SummaryRow> = Vec::new();
    let mut raw: Vec<RawRow> = Vec::new();
    let mut manifests: Vec<Manifest> = Vec::new();
    for d in dirs {
        let mp = d.join("manifest.toml");
        let m: Manifest =
            toml::from_str(&std::fs::read_to_string(&mp).with_context(|| format!("{}: cannot read", mp.display()))?)
                .with_context(|| format!("{}: malformed manifest", mp.display()))?;
        if let Some(first) = manifests.first()
            && (first.experiment_sha256 != m.experiment_sha256 || first.quick != m.quick)
        {
            bail!("{}: a run of another experiment file (or --quick setting) than {}", d.display(), dirs[0].display());
        }
        manifests.push(m);
        for r in read_csv::<SummaryRow>(&d.join("summary.csv"))? {
            match rows.iter().find(|x| x.mesh == r.mesh && x.mode == r.mode) {
                Some(x) if x == &r => continue,
                Some(_) => {
                    bail!("{}: cell {} {} is also in another folder with other results", d.display(), r.mesh, r.mode)
                }
                None => {}
            }
            for img in [&r.image, &r.diff_image, &r.tests_image] {
                if !img.is_empty() {
                    std::fs::copy(d.join(img), out.join(img))
                        .with_context(|| format!("{}: cannot copy", d.join(img).display()))?;
                }
            }
            rows.push(r);
        }
        for r in read_csv::<RawRow>(&d.join("raw.csv"))? {
            if !raw.contains(&r) {
                raw.push(r);
            }
        }
    }
    write_csv(&out.join("summary.csv"), &rows)?;
    write_csv(&out.join("raw.csv"), &raw)?;
    let mut m = manifests[0].clone();
    m.shard = manifests
        .iter()
        .map(|m| if m.shard.is_empty() { "all".to_string() } else { m.shard.clone() })
        .collect::<Vec<_>>()
        .join(", ");
    m.finished = manifests.iter().map(|m| m.finished.clone()).max().unwrap_or_default();
    write_atomic(&out.join("manifest.toml"), toml::to_string(&m)?.as_bytes())?;
    let name = m.experiment.clone();
    let g = Group { name: &name, description: "", rows: &rows, prefix: String::new() };
    outputs::write_outputs(out, &format!("cullbench: {name} (merged from {} folders)", dirs.len()), &[g], &manifests)?;
    eprintln!("cullbench: merged {} cells into {}", rows.len(), out.display());
    let bad = rows.iter().any(|r| r.conservative && (r.pixels_differing > 0 || r.hit_id_mismatches > 0));
    Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

/// The run folders in `dir`: `dir` itself when it is one (a `manifest.toml` and a `summary.csv`),
/// else its sub-folders that are (a reproduce folder), the paper's experiments first.
pub fn run_folders(dir: &Path) -> Result<Vec<PathBuf>> {
    let is_run = |p: &Path| p.join("manifest.toml").is_file() && p.join("summary.csv").is_file();
    if is_run(dir) {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot read", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_run(p))
        .collect();
    if subs.is_empty() {
        bail!("{}: no manifest.toml and summary.csv here or in a sub-folder: not a run folder", dir.display());
    }
    subs.sort_by_key(|p| {
        let n = p.file_name().and_then(|s| s.to_str()).unwrap_or("").to_string();
        (PAPER_EXPERIMENTS.iter().position(|e| e.trim_end_matches(".toml") == n).unwrap_or(usize::MAX), n)
    });
    Ok(subs)
}

fn read_manifest(dir: &Path) -> Result<Manifest> {
    let p = dir.join("manifest.toml");
    toml::from_str(&std::fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?)
        .with_context(|| format!("{}: malformed manifest", p.display()))
}

/// Rewrites the outputs of a run folder (or of a reproduce folder, whose experiments are its
/// sub-folders) from the CSVs and manifests, without running anything.
pub fn report(dir: &Path) -> Result<ExitCode> {
    // A run folder's manifest, rows and experiment description (empty if the file moved).
    let load = |s: &Path| -> Result<(Manifest, Vec<SummaryRow>, String)> {
        let m = read_manifest(s)?;
        let rows: Vec<SummaryRow> = read_csv(&s.join("summary.csv"))?;
        let description = crate::experiment::Experiment::load(Path::new(&m.experiment_file), m.quick)
            .map(|e| e.description)
            .unwrap_or_default();
        Ok((m, rows, description))
    };
    if dir.join("manifest.toml").is_file() {
        let (m, rows, description) = load(dir)?;
        outputs::write_experiment_outputs(dir, &m.experiment, &description, &rows, &m)?;
        eprintln!("cullbench: rewrote {}", dir.join("REPORT.md").display());
        return Ok(ExitCode::SUCCESS);
    }
    let mut data = Vec::new();
    for s in run_folders(dir)? {
        let (m, rows, description) = load(&s)?;
        let prefix = format!("{}/", s.file_name().and_then(|x| x.to_str()).unwrap_or(""));
        data.push((m, rows, description, prefix));
    }
    let groups: Vec<Group> = data
        .iter()
        .map(|(m, rows, d, p)| Group { name: &m.experiment, description: d, rows, prefix: p.clone() })
        .collect();
    let manifests: Vec<Manifest> = data.iter().map(|d| d.0.clone()).collect();
    outputs::write_outputs(dir, "cullbench: the paper's Tables 1 and 2 reproduced", &groups, &manifests)?;
    eprintln!("cullbench: rewrote {}", dir.join("REPORT.md").display());
    Ok(ExitCode::SUCCESS)
}
