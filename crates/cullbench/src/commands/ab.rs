//! `cullbench ab --base REV --head REV EXPERIMENT...`: two builds measured in alternating
//! rounds (A B, B A, A B, ...), each round a fresh process per build running every cell once
//! (the experiment with `repetitions = 1`), until every cell's interval is within `--precision`
//! or `--budget-s` is spent (past `--min-rounds`). A REV is a binary, or a commit or ref of this
//! checkout, built through `history`'s store (`--store`) with its proofs. Per cell: the paired
//! change of its time (or, with `--metric instructions`, of its render's instruction count under
//! callgrind), a verdict (`analysis::ab`), and its counters and image compared as `compare` does.
//! Output md, csv or json (also written into `--out` as ab.md, ab.csv, ab.json); exit 1 on a
//! slower cell or a changed counter or image, 2 on an error.

use crate::analysis::ab::{AbCell, AbReport, Change, Metric, Side, judge_all};
use crate::analysis::compare::{changed_counters, png_pixels_differing};
use crate::cli::AbArgs;
use crate::history::execute::ExperimentFile;
use crate::history::sample::{Sample, round_experiment, run_one};
// Every line printed here is one line (`one_line`: a line feed in a name cannot forge another).
use crate::results::escape::one_line as terminal;
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;

use crate::analysis::ab::FDR;

/// A REV as a binary: a file given as such, or a commit built through the store.
fn resolve(rev: &str, store: Option<&Path>) -> Result<Side> {
    let p = Path::new(rev);
    if p.is_file() {
        let binary = std::path::absolute(p).with_context(|| format!("{rev}: cannot resolve"))?;
        let commit = crate::history::build::build_info(&binary).map(|b| b.commit);
        return Ok(Side { rev: rev.to_string(), commit, binary });
    }
    if rev.starts_with('-') {
        bail!("{rev:?}: a revision or a binary, not an option");
    }
    let Some(root) = store else {
        bail!("{rev:?} is not a file; to build commit {rev:?} give --store DIR (a history store)");
    };
    let repo = super::history::repo()?;
    let commit = crate::history::describe(&repo, rev).with_context(|| format!("{rev:?}: not a commit"))?;
    let store = super::history::open_store(root)?;
    let _lock = crate::results::lock::lock_exclusive(&store.root)?;
    eprintln!("cullbench ab: {} ({}): building", terminal(rev), commit.short());
    let r = crate::history::build::ensure_built(&store, &repo, &commit)?;
    if r.status != crate::history::store::BuildStatus::Built {
        bail!("{rev:?} ({}) does not build: {}", commit.short(), terminal(r.message.lines().last().unwrap_or("")));
    }
    let (binary, _) = store.trusted_binary(&commit.id)?;
    Ok(Side { rev: rev.to_string(), commit: Some(commit.id), binary })
}

/// Per cell (experiment, mesh, mode): each round's (base, head) values.
pub type Pairs = BTreeMap<(String, String, String), Vec<(f64, f64)>>;

pub fn changes(pairs: &Pairs, margin: f64) -> Vec<Option<Change>> {
    let d: Vec<Option<Vec<f64>>> = pairs
        .values()
        .map(|v| {
            let d: Vec<f64> = v.iter().filter(|(a, b)| *a > 0.0 && *b > 0.0).map(|(a, b)| (b / a).ln()).collect();
            (!d.is_empty()).then_some(d)
        })
        .collect();
    judge_all(&d, FDR, margin)
}

fn median(v: impl Iterator<Item = f64>) -> Option<f64> {
    let mut v: Vec<f64> = v.collect();
    v.sort_by(f64::total_cmp);
    (!v.is_empty()).then(|| crate::analysis::timing::median(&v))
}

/// How `measure` runs: the metric, the verdicts' margin, when to stop adding rounds.
pub struct Options {
    pub metric: Metric,
    pub margin: f64,
    pub precision: f64,
    pub min_rounds: usize,
    pub max_rounds: usize,
    pub budget_s: f64,
    pub quick: bool,
}

/// An `ab` measured: the report, and each cell's per-round (base, head) values (rounds in the
/// same order for every cell of an experiment).
pub struct Measured {
    pub report: AbReport,
    pub pairs: Pairs,
}

/// Measures `base` against `head` on `exps` in alternating rounds, written into `out` (its
/// `experiments/` and `rounds/`); `out` must be checked and locked by the caller.
pub fn measure(
    base: Side,
    head: Side,
    exps: &[ExperimentFile],
    out: &Path,
    o: &Options,
    log: &dyn Fn(&str),
) -> Result<Measured> {
    let work = out.join("experiments");
    crate::results::atomic::create_dir(&work)?;
    let copies =
        exps.iter().map(|e| round_experiment(&e.path, &work, o.metric, o.quick)).collect::<Result<Vec<_>>>()?;
    let t0 = std::time::Instant::now();
    let mut pairs = Pairs::new();
    let mut first: BTreeMap<String, (Sample, Sample)> = BTreeMap::new();
    let mut rounds = 0;
    while rounds < o.max_rounds {
        let order = if rounds % 2 == 0 { [&base, &head] } else { [&head, &base] };
        for (e, copy) in exps.iter().zip(&copies) {
            let mut got: Vec<Sample> = Vec::new();
            for side in order {
                let tag = if std::ptr::eq(side, &base) { "A" } else { "B" };
                let dir = out.join("rounds").join(format!("{rounds:03}-{tag}")).join(&e.name);
                got.push(run_one(side, copy, &dir, o.metric)?);
            }
            if rounds % 2 == 1 {
                got.reverse();
            }
            let (sa, sb) = (got.remove(0), got.remove(0));
            for (k, va) in &sa.values {
                if let Some(vb) = sb.values.get(k) {
                    pairs.entry((e.name.clone(), k.0.clone(), k.1.clone())).or_default().push((*va, *vb));
                }
            }
            first.entry(e.name.clone()).or_insert((sa, sb));
        }
        rounds += 1;
        let ch = changes(&pairs, o.margin);
        let widest = ch.iter().flatten().map(|c| c.half_width()).fold(0.0f64, f64::max);
        log(&format!(
            "round {rounds} ({}): widest interval +-{:.2} %, {:.0} s",
            if rounds % 2 == 1 { "A B" } else { "B A" },
            100.0 * widest.exp_m1(),
            t0.elapsed().as_secs_f64()
        ));
        if rounds >= o.min_rounds && (widest <= o.precision.ln_1p() || t0.elapsed().as_secs_f64() > o.budget_s) {
            break;
        }
    }
    let report =
        assemble(base, head, o.metric, o.margin, o.precision, rounds, t0.elapsed().as_secs_f64(), &pairs, &first);
    Ok(Measured { report, pairs })
}

/// Paired per-round changes of each judged cell's log ratio to `reference(mesh, mode)` (head
/// minus base), judged as `ab` judges times; `None` for a reference cell or a cell whose
/// reference is missing. In `pairs`' order.
pub fn ratio_changes(
    pairs: &Pairs,
    reference: &dyn Fn(&str, &str, &str) -> Option<String>,
    margin: f64,
) -> Vec<Option<Change>> {
    let d: Vec<Option<Vec<f64>>> = pairs
        .iter()
        .map(|((exp, mesh, mode), v)| {
            let r = reference(exp, mesh, mode).filter(|r| r != mode)?;
            let w = pairs.get(&(exp.clone(), mesh.clone(), r))?;
            let d: Vec<f64> = v
                .iter()
                .zip(w)
                .filter(|((a, b), (c, e))| [*a, *b, *c, *e].iter().all(|x| *x > 0.0))
                .map(|((a, b), (c, e))| (b / a).ln() - (e / c).ln())
                .collect();
            (!d.is_empty()).then_some(d)
        })
        .collect();
    judge_all(&d, FDR, margin)
}

pub fn run(a: &AbArgs) -> Result<ExitCode> {
    let metric = match a.metric.as_str() {
        "time" => Metric::Time,
        "instructions" => Metric::Instructions,
        m => bail!("--metric {:?}: time or instructions", crate::results::escape::excerpt(m, 20)),
    };
    if !["md", "csv", "json"].contains(&a.format.as_str()) {
        bail!("--format {:?}: md, csv or json", crate::results::escape::excerpt(&a.format, 20));
    }
    let margin = a.margin.unwrap_or(if metric == Metric::Time { 0.02 } else { 0.001 });
    if !((0.0..1.0).contains(&margin) && a.precision > 0.0 && a.precision < 1.0) {
        bail!("--margin and --precision: in (0, 1) (0.01: 1 %)");
    }
    let min_rounds = a.min_rounds.unwrap_or(if metric == Metric::Time { 6 } else { 2 }).max(2);
    if a.max_rounds < min_rounds || a.max_rounds > 1000 {
        bail!("--max-rounds {}: at least --min-rounds ({min_rounds}) and at most 1000", a.max_rounds);
    }
    let exps =
        a.experiments.iter().map(|p| crate::history::execute::ExperimentFile::open(p)).collect::<Result<Vec<_>>>()?;
    let base = resolve(&a.base, a.store.as_deref())?;
    let head = resolve(&a.head, a.store.as_deref())?;
    crate::results::atomic::check_output_folders(&a.out)?;
    let _lock = crate::results::lock::lock_exclusive(&a.out)?;
    let o = Options {
        metric,
        margin,
        precision: a.precision,
        min_rounds,
        max_rounds: a.max_rounds,
        budget_s: a.budget_s,
        quick: a.quick,
    };
    let report = measure(base, head, &exps, &a.out, &o, &|m| eprintln!("cullbench ab: {m}"))?.report;
    let (md, csv, json) =
        (crate::report::ab::markdown(&report), crate::report::ab::csv(&report)?, crate::report::ab::json(&report));
    crate::results::write_atomic(&a.out.join("ab.md"), md.as_bytes())?;
    crate::results::write_atomic(&a.out.join("ab.csv"), &csv)?;
    crate::results::write_atomic(&a.out.join("ab.json"), json.as_bytes())?;
    match a.format.as_str() {
        "md" => print!("{md}"),
        "json" => println!("{json}"),
        _ => print!("{}", crate::results::escape::terminal(&String::from_utf8_lossy(&csv))),
    }
    eprintln!("cullbench ab: {}", crate::report::ab::tally(&report));
    Ok(if report.difference { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    base: Side,
    head: Side,
    metric: Metric,
    margin: f64,
    precision: f64,
    rounds: usize,
    seconds: f64,
    pairs: &Pairs,
    first: &BTreeMap<String, (Sample, Sample)>,
) -> AbReport {
    let ch = changes(pairs, margin);
    let mut cells = Vec::new();
    for (((exp, mesh, mode), v), c) in pairs.iter().zip(ch) {
        let rows = first.get(exp).and_then(|(sa, sb)| {
            let ra = sa.rows.iter().find(|r| &r.mesh == mesh && &r.mode == mode)?;
            let rb = sb.rows.iter().find(|r| &r.mesh == mesh && &r.mode == mode)?;
            Some((sa, ra, sb, rb))
        });
        let (counters_changed, image_pixels_differing) = match rows {
            Some((sa, ra, sb, rb)) => {
                (changed_counters(ra, rb), png_pixels_differing((&sa.dir, &ra.image), (&sb.dir, &rb.image)))
            }
            None => (vec!["the cell is missing from one build's run".into()], None),
        };
        let pct = |x: f64| Change::pct(x);
        let work_changed = !counters_changed.is_empty() || image_pixels_differing.is_some_and(|n| n > 0);
        let verdict = match &c {
            Some(c) => c.verdict.word().to_string(),
            None => "not judged (no values)".into(),
        };
        cells.push(AbCell {
            experiment: exp.clone(),
            mesh: mesh.clone(),
            mode: mode.clone(),
            verdict: if work_changed { format!("{verdict}; WORK CHANGED") } else { verdict },
            base_value: median(v.iter().map(|x| x.0)),
            head_value: median(v.iter().map(|x| x.1)),
            change_pct: c.as_ref().map(|c| pct(c.d)),
            low_pct: c.as_ref().map(|c| pct(c.low)),
            high_pct: c.as_ref().map(|c| pct(c.high)),
            p_adjusted: c.as_ref().map(|c| c.p_adjusted),
            spread_pct: c.as_ref().map(|c| 100.0 * c.sd),
            rounds: v.len(),
            counters_changed,
            image_pixels_differing,
        });
    }
    let difference = cells.iter().any(|c| c.verdict.starts_with("slower") || c.verdict.contains("WORK CHANGED"));
    AbReport { base, head, metric, margin, precision, false_discovery_rate: FDR, rounds, seconds, cells, difference }
}
