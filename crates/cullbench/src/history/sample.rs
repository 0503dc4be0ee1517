//! One sample of a build on an experiment, as `ab` and `history bisect --metric instructions`
//! take it: the experiment rewritten for one round (`round_experiment`), then one fresh process
//! of the build on it (`run_one`), timed or counted under Valgrind's callgrind.

use crate::analysis::ab::{Metric, Side, parse_callgrind};
use crate::results::SummaryRow;
use crate::results::escape::terminal;
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The experiment as one round runs it, written into `dir` under the same file name: one
/// repetition, no added rounds; paths made absolute (they were relative to the file's folder);
/// for instructions one thread (a deterministic split of the work), no warm-up and no batching;
/// with `quick`, the image size of the file's `[quick]` section (or `--quick`'s 64x48), the rest
/// as above.
pub fn round_experiment(src: &Path, dir: &Path, metric: Metric, quick: bool) -> Result<PathBuf> {
    use crate::results::input::{MAX_CONFIG_BYTES, read_text};
    let text = read_text(src, "experiment file", MAX_CONFIG_BYTES)?;
    let mut t: toml::Table = toml::from_str(&text).with_context(|| format!("{}: not TOML", src.display()))?;
    let base = std::path::absolute(crate::results::input::folder_of(src))?;
    let abs = |v: &mut toml::Value| {
        if let toml::Value::String(s) = v
            && !s.starts_with(crate::mesh::source::GENERATED_PREFIX)
            && Path::new(s.as_str()).is_relative()
        {
            *s = base.join(s.as_str()).display().to_string();
        }
    };
    if let Some(toml::Value::Array(a)) = t.get_mut("meshes") {
        a.iter_mut().for_each(abs);
    }
    for k in ["scene", "paper"] {
        if let Some(v) = t.get_mut(k) {
            abs(v);
        }
    }
    if let Some(toml::Value::Array(cs)) = t.get_mut("conditions") {
        for c in cs.iter_mut() {
            if let Some(v) = c.get_mut("scene") {
                abs(v);
            }
        }
    }
    let q = t.remove("quick");
    if quick {
        let q = match q {
            Some(toml::Value::Table(q)) => q,
            _ => toml::Table::new(),
        };
        let d = crate::config::experiment::QUICK_DEFAULT;
        for (k, default) in [("width", d.width), ("height", d.height)] {
            if let Some(v) = q.get(k).cloned().or(default.map(|x| toml::Value::Integer(x.into()))) {
                t.insert(k.into(), v);
            }
        }
    }
    t.insert("repetitions".into(), toml::Value::Integer(1));
    for k in ["precision", "max_repetitions", "time_budget_s"] {
        t.remove(k);
    }
    if metric == Metric::Instructions {
        t.insert("threads".into(), toml::Value::Integer(1));
        t.insert("warmup".into(), toml::Value::Integer(0));
        t.insert("min_sample_s".into(), toml::Value::Float(0.0));
        // One pass (the default, and a key older builds do not know): instructions do not vary.
        t.remove("passes");
    }
    let name = src.file_name().context("an experiment file has a name")?;
    let out = dir.join(name);
    crate::results::write_atomic(&out, toml::to_string(&t)?.as_bytes())?;
    Ok(out)
}

/// One process of one build on one experiment: its summary rows and each cell's value.
pub struct Sample {
    pub dir: PathBuf,
    pub rows: Vec<SummaryRow>,
    pub values: BTreeMap<(String, String), f64>,
}

pub fn run_one(side: &Side, exp: &Path, out: &Path, metric: Metric) -> Result<Sample> {
    if out.symlink_metadata().is_ok() {
        crate::results::atomic::remove_dir(out)?;
    }
    let cg = out.with_extension("callgrind");
    let mut c = match metric {
        Metric::Time => Command::new(&side.binary),
        Metric::Instructions => {
            if cg.symlink_metadata().is_ok() {
                crate::results::atomic::remove_dir(&cg)?;
            }
            crate::results::atomic::create_dir(&cg)?;
            let mut c = Command::new("valgrind");
            c.arg("--tool=callgrind").arg("--instr-atstart=no").arg("--dump-instr=no");
            c.arg(format!("--callgrind-out-file={}", cg.join("cg.out").display()));
            c.env(crate::run::instructions::ENV, "1").arg(&side.binary);
            c
        }
    };
    c.env(crate::run::SAMPLE_ONLY_ENV, "1").arg("run").arg(exp).arg("--out").arg(out);
    let o = crate::run::child::output(&mut c)
        .with_context(|| format!("{}: cannot start", if metric == Metric::Time { "the build" } else { "valgrind" }))?;
    if !(matches!(o.status.code(), Some(0 | 1)) && out.join("summary.csv").is_file()) {
        let err = String::from_utf8_lossy(&o.stderr);
        let tail: Vec<&str> = err.lines().rev().take(3).collect();
        bail!("{} on {}: failed ({}): {}", side.rev, exp.display(), o.status, terminal(&tail.join(" / ")));
    }
    let rows = crate::results::folders::read_finished(out)?;
    let mut values = BTreeMap::new();
    match metric {
        Metric::Time => {
            for r in &rows {
                values.insert((r.mesh.clone(), r.mode.clone()), r.time_median_s);
            }
        }
        Metric::Instructions => {
            for e in std::fs::read_dir(&cg)?.flatten() {
                let text = std::fs::read_to_string(e.path()).unwrap_or_default();
                if let Some((mesh, mode, ir)) = parse_callgrind(&text) {
                    values.insert((mesh, mode), ir as f64);
                }
            }
            if values.is_empty() {
                bail!(
                    "{}: no instruction counts: its build predates counting (issue 31), or Valgrind could not run it",
                    side.rev
                );
            }
        }
    }
    Ok(Sample { dir: out.to_path_buf(), rows, values })
}
