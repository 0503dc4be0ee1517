//! `cullbench merge`: the run folders of shards into one.

use crate::report::{self, Group};
use crate::results::{Manifest, RawRow, SummaryRow, read_csv, write_csv};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

pub fn run(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    if dirs.is_empty() {
        bail!("merge: give at least one run folder");
    }
    std::fs::create_dir_all(out.join("images")).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut rows: Vec<SummaryRow> = Vec::new();
    let mut raw: Vec<RawRow> = Vec::new();
    let mut manifests: Vec<Manifest> = Vec::new();
    for d in dirs {
        let m = Manifest::read(d)?;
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
    m.write(out)?;
    let name = m.experiment.clone();
    let g = Group { name: &name, description: "", rows: &rows, prefix: String::new() };
    report::write_outputs(out, &format!("cullbench: {name} (merged from {} folders)", dirs.len()), &[g], &manifests)?;
    eprintln!("cullbench: merged {} cells into {}", rows.len(), out.display());
    let bad = rows.iter().any(SummaryRow::conservative_failure);
    Ok(if bad { ExitCode::from(1) } else { ExitCode::SUCCESS })
}
