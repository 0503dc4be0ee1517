//! The store read back: one [`Point`] per commit x cell (`history.csv`), grouped into each
//! cell's series, with change points (`analysis::changepoint`) on its ratio and its time, and
//! markers where its counters or its image changed.
//!
//! Run folders of every commit are read by column name, so the summary.csv of an older binary
//! (fewer columns) is read as well as today's; a missing column is an empty value.

use super::store::{self, BuildRecord, BuildStatus, RunStatus};
use super::{Commit, git};
use crate::analysis::changepoint::{self, ChangePoint};
use crate::results::manifest::Fingerprint;
use crate::results::rows::COUNTER_NAMES;
use anyhow::Result;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One row of history.csv: a commit x cell, or a commit x experiment that did not run (empty cell).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Point {
    pub machine: String,
    /// The commit's position in the history (0 = oldest stored).
    pub position: usize,
    pub commit: String,
    pub date: String,
    pub subject: String,
    pub experiment: String,
    /// ok, build-failed or run-failed.
    pub status: String,
    pub mesh: String,
    pub mode: String,
    pub reference: String,
    pub time_median_s: Option<f64>,
    pub ratio_vs_ref: Option<f64>,
    pub ratio_ci_low: Option<f64>,
    pub ratio_ci_high: Option<f64>,
    pub rays_total: Option<u64>,
    pub triangle_tests: Option<u64>,
    pub cull_tests: Option<u64>,
    /// The counters this binary records, `name=value;...` (compared between commits).
    pub counters: String,
    /// The first 16 hex digits of the cell's render digest (size and pixels; [`image_sha`]).
    pub image_sha: String,
    pub counters_changed: bool,
    pub image_changed: bool,
    /// How the binary is known to be the commit's (embedded, clean-rebuild).
    pub proof: String,
    /// Why it did not run.
    pub message: String,
    /// How many rounds of `history run` the values combine (time and ratio: the geometric mean
    /// over rounds; the ratio's interval: Student-t over the rounds' log ratios from 2 rounds,
    /// else the run's own bootstrap interval).
    pub rounds: usize,
    /// Each round's median time and ratio, `;`-separated, in round order.
    pub round_times_s: String,
    pub round_ratios: String,
    /// For status `same-code`: the measured commit whose values these are (`history::code`).
    pub same_code_as: String,
    /// The cell's render counted by callgrind (`history run --metric instructions`).
    pub instructions: Option<u64>,
}

/// A cell's series in one machine folder.
#[derive(Clone, Debug)]
pub struct Series {
    pub machine: String,
    pub experiment: String,
    pub mesh: String,
    pub mode: String,
    pub is_reference: bool,
    /// Indices into the machine's points, oldest first.
    pub points: Vec<usize>,
    /// Steps the fit found on the measured points (candidates), each with what `history confirm`
    /// (an `ab` of the commits on either side) said of it.
    pub ratio_changes: Vec<Step>,
    pub time_changes: Vec<Step>,
    /// Consecutive measured commits whose instruction counts differ by more than
    /// [`MIN_EFFECT_INSTRUCTIONS`]. Counts are exact, so every such change is listed; whether it
    /// moved the clock is what `history confirm`'s ab of the two commits said of the cell's time.
    pub instruction_changes: Vec<WorkStep>,
}

#[derive(Clone, Debug)]
pub struct WorkStep {
    /// Points (indices into the machine's points) after and before.
    pub index: usize,
    pub before: usize,
    /// Count after over count before.
    pub factor: f64,
    /// The ab's time verdict: confirmed when the clock moved the way the count did.
    pub clock: Check,
}

/// The smallest change of an instruction count listed (0.1 %, as `compare` and `ab` judge counts).
pub const MIN_EFFECT_INSTRUCTIONS: f64 = crate::analysis::compare::DEFAULT_MIN_EFFECT_INSTRUCTIONS;

/// A change point the fit found, with its confirmation.
#[derive(Clone, Debug)]
pub struct Step {
    pub cp: ChangePoint,
    /// The point (index into the machine's points) of the measured commit before the step.
    pub before: usize,
    pub check: Check,
}

/// What an `ab` of the two commits around a step said of the cell.
#[derive(Clone, Debug, PartialEq)]
pub enum Check {
    /// No `ab` of the two commits is stored (`history confirm` makes it).
    NotChecked,
    /// The `ab` found the change in the step's direction: its factor (head over base) and 95 %
    /// interval, and its rounds, are the step's size.
    Confirmed { factor: f64, low: f64, high: f64, rounds: usize },
    /// The `ab` did not: its verdict (same, inconclusive, or the other direction) and numbers.
    NotConfirmed { verdict: String, factor: f64, low: f64, high: f64, rounds: usize },
}

impl Step {
    pub fn is_confirmed(&self) -> bool {
        matches!(self.check, Check::Confirmed { .. })
    }
}

/// One machine folder of the store.
pub struct Machine {
    pub id: String,
    pub fingerprint: Fingerprint,
    pub commits: Vec<Commit>,
    pub points: Vec<Point>,
    pub series: Vec<Series>,
}

/// The smallest step the dashboard lists (relative): below the noise our runs show between
/// A/A pairs on a quiet machine, above it on a shared one (see the statistics page).
pub const MIN_EFFECT: f64 = 0.05;

/// A CSV file of a run folder (summary.csv, raw.csv of any version) read by column name, without
/// following links (`results::input::read_in_folder`).
pub fn read_table(dir: &Path, name: &str) -> Result<Vec<BTreeMap<String, String>>> {
    use crate::results::input::{MAX_TABLE_BYTES, read_in_folder};
    let bytes = read_in_folder(dir, name, "table", MAX_TABLE_BYTES)?;
    let (headers, records) = crate::results::folders::csv_records(&dir.join(name), &bytes)?;
    Ok(records
        .iter()
        .map(|rec| headers.iter().zip(rec.iter()).map(|(h, v)| (h.to_string(), v.to_string())).collect())
        .collect())
}

/// The first 16 hex digits of a cell's render digest (`analysis::image_diff::digest`, size and
/// pixels): its PNG's, as `compare` prefers it, else summary.csv's `image_sha256` where the run
/// recorded one (a stored run that keeps no renders); empty without either.
fn image_sha(run_dir: &Path, rel: &str, recorded: &str) -> String {
    let png = (!rel.is_empty() && crate::results::rows::is_safe_image_path(rel))
        .then(|| crate::analysis::image_diff::png_digest(run_dir, rel))
        .flatten();
    let digest = png.or_else(|| crate::results::rows::is_digest(recorded).then(|| recorded.to_string()));
    digest.map(|d| d[..16].to_string()).unwrap_or_default()
}

/// The stored commits in history order: git's (oldest first) when `repo` knows them, else by date.
fn order(builds: &mut [BuildRecord], repo: Option<&Path>) {
    builds.sort_by(|a, b| a.commit.date.cmp(&b.commit.date));
    let Some(repo) = repo else { return };
    let ids: Vec<&str> = builds.iter().map(|b| b.commit.id.as_str()).collect();
    // The ids were checked to be hex when the store was read (store::stored_builds).
    let mut args = vec!["rev-list", "--topo-order", "--reverse", "--end-of-options"];
    args.extend(ids.iter().copied());
    if let Ok(out) = git(repo, &args) {
        let pos: BTreeMap<&str, usize> = out.lines().enumerate().map(|(i, l)| (l, i)).collect();
        if ids.iter().all(|i| pos.contains_key(i)) {
            builds.sort_by_key(|b| pos[b.commit.id.as_str()]);
        }
    }
}

fn cell_points(base: &Point, dir: &Path) -> Result<Vec<Point>> {
    let mut out = Vec::new();
    for row in read_table(dir, "summary.csv")? {
        let get = |k: &str| row.get(k).map(String::as_str).unwrap_or("");
        let num = |k: &str| get(k).parse::<f64>().ok().filter(|v| v.is_finite());
        let int = |k: &str| get(k).parse::<u64>().ok();
        let counters: Vec<String> =
            COUNTER_NAMES.iter().filter(|c| row.contains_key(**c)).map(|c| format!("{c}={}", get(c))).collect();
        out.push(Point {
            mesh: get("mesh").into(),
            mode: get("mode").into(),
            reference: get("reference").into(),
            time_median_s: num("time_median_s"),
            ratio_vs_ref: num("ratio_vs_ref"),
            ratio_ci_low: num("ratio_ci_low"),
            ratio_ci_high: num("ratio_ci_high"),
            rays_total: int("rays_total"),
            triangle_tests: int("triangle_tests"),
            cull_tests: int("cull_tests"),
            counters: counters.join(";"),
            image_sha: image_sha(dir, get("image"), get("image_sha256")),
            ..base.clone()
        });
    }
    Ok(out)
}

/// The points of a commit's rounds (each a run folder) combined into one per cell: the first
/// round's cells, counters and image, the time and ratio averaged over the rounds that have the
/// cell (geometric means), the ratio's interval from the rounds' spread when there are two or more.
fn combine_rounds(rounds: Vec<Vec<Point>>) -> Vec<Point> {
    let mut it = rounds.into_iter();
    let Some(first) = it.next() else { return Vec::new() };
    let rest: Vec<Vec<Point>> = it.collect();
    first
        .into_iter()
        .map(|p| {
            let same: Vec<&Point> = std::iter::once(&p)
                .chain(rest.iter().filter_map(|r| r.iter().find(|q| q.mesh == p.mesh && q.mode == p.mode)))
                .collect();
            let logs = |f: &dyn Fn(&Point) -> Option<f64>| -> Vec<f64> {
                same.iter().filter_map(|q| f(q)).filter(|v| *v > 0.0).map(f64::ln).collect()
            };
            let list = |f: &dyn Fn(&Point) -> Option<f64>| -> String {
                same.iter().map(|q| f(q).map(|v| format!("{v:.6e}")).unwrap_or_default()).collect::<Vec<_>>().join(";")
            };
            let mean = |v: &[f64]| (!v.is_empty()).then(|| (v.iter().sum::<f64>() / v.len() as f64).exp());
            let (lt, lr) = (logs(&|q| q.time_median_s), logs(&|q| q.ratio_vs_ref));
            let (ci_low, ci_high) = match crate::analysis::ab::paired(&lr) {
                Some((_, lo, hi, _, _)) if lr.len() >= 2 => (Some(lo.exp()), Some(hi.exp())),
                _ => (p.ratio_ci_low, p.ratio_ci_high),
            };
            Point {
                time_median_s: mean(&lt),
                ratio_vs_ref: mean(&lr),
                ratio_ci_low: ci_low,
                ratio_ci_high: ci_high,
                rounds: same.len(),
                round_times_s: list(&|q| q.time_median_s),
                round_ratios: list(&|q| q.ratio_vs_ref),
                ..p.clone()
            }
        })
        .collect()
}

/// A measured commit's points of one experiment: every stored round that ran, combined.
fn commit_points(machine_dir: &Path, commit: &str, experiment: &str, base: &Point) -> Result<Option<Vec<Point>>> {
    let cdir = machine_dir.join(commit);
    let mut rounds = Vec::new();
    for round in 0.. {
        let rel = if round == 0 { PathBuf::new() } else { Path::new("rounds").join(round.to_string()) };
        let rdir = cdir.join(&rel);
        let Some(r) = store::stored_run(&rdir, experiment)? else { break };
        if r.status != RunStatus::Ok {
            if round == 0 {
                return Ok(Some(vec![Point {
                    status: "run-failed".into(),
                    message: r.message.clone(),
                    ..base.clone()
                }]));
            }
            continue;
        }
        // The run folder itself must be the store's, not a link to some other folder.
        crate::results::input::check_no_links(machine_dir, &Path::new(commit).join(&rel).join(experiment))?;
        rounds.push(cell_points(&Point { status: "ok".into(), ..base.clone() }, &rdir.join(experiment))?);
    }
    Ok((!rounds.is_empty()).then(|| combine_rounds(rounds)))
}

/// `points` (a commit's timed points of one experiment, if any) with the cell counts of its
/// counted run; a commit counted but not timed gets its points (counters, image) from the counted
/// run's folder, without times.
fn with_counts(
    machine_dir: &Path,
    commit: &str,
    experiment: &str,
    base: &Point,
    points: Option<Vec<Point>>,
) -> Result<Option<Vec<Point>>> {
    let rel = Path::new(commit).join("instructions");
    let rec_path = machine_dir.join(&rel).join(format!("{experiment}.json"));
    if !machine_dir.join(&rel).is_dir() || crate::results::input::check_no_links(machine_dir, &rel).is_err() {
        return Ok(points);
    }
    let Some(rec) = store::read_record::<super::execute::CountRecord>(&rec_path)? else { return Ok(points) };
    if rec.status != "ok" {
        return Ok(points);
    }
    let mut points = match points {
        Some(p) => p,
        None => {
            crate::results::input::check_no_links(machine_dir, &rel.join(experiment))?;
            let ok = Point { status: "ok".into(), ..base.clone() };
            cell_points(&ok, &machine_dir.join(&rel).join(experiment))?
                .into_iter()
                .map(|p| Point {
                    time_median_s: None,
                    ratio_vs_ref: None,
                    ratio_ci_low: None,
                    ratio_ci_high: None,
                    ..p
                })
                .collect()
        }
    };
    for p in &mut points {
        p.instructions = rec.counts.get(&format!("{}/{}", p.mesh, p.mode)).copied();
    }
    Ok(Some(points))
}

/// Reads one machine folder.
fn read_machine(dir: &Path, fingerprint: Fingerprint, repo: Option<&Path>) -> Result<Machine> {
    let id = dir.file_name().and_then(|s| s.to_str()).unwrap_or("").to_string();
    let mut builds = store::stored_builds(dir)?;
    order(&mut builds, repo);
    let mut experiments: Vec<String> = Vec::new();
    // Experiments of the timed runs (`<commit>/<exp>.json`) and of the counted ones
    // (`<commit>/instructions/<exp>.json`).
    let folders = builds.iter().flat_map(|b| [dir.join(&b.commit.id), dir.join(&b.commit.id).join("instructions")]);
    for f in folders.filter(|f| std::fs::symlink_metadata(f).is_ok_and(|m| m.is_dir())) {
        for e in std::fs::read_dir(f).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(stem) = name.strip_suffix(".json").filter(|s| *s != "build")
                && crate::results::labels::check_experiment_name(stem).is_ok()
                && !experiments.iter().any(|x| x == stem)
            {
                experiments.push(stem.to_string());
            }
        }
    }
    experiments.sort();
    let mut points = Vec::new();
    for (position, b) in builds.iter().enumerate() {
        let base = Point {
            machine: id.clone(),
            position,
            commit: b.commit.id.clone(),
            date: b.commit.date.clone(),
            subject: b.commit.subject.clone(),
            proof: b.proof.as_ref().map(|p| format!("{p:?}").to_lowercase()).unwrap_or_default(),
            ..Point::default()
        };
        for e in &experiments {
            let base = Point { experiment: e.clone(), ..base.clone() };
            if b.status == BuildStatus::BuildFailed {
                points.push(Point { status: "build-failed".into(), message: b.message.clone(), ..base });
                continue;
            }
            if b.status == BuildStatus::SameCode {
                let of = b.same_code_as.clone().unwrap_or_default();
                let theirs: Vec<Point> = points
                    .iter()
                    .filter(|p: &&Point| p.commit == of && &p.experiment == e && p.status == "ok")
                    .cloned()
                    .collect();
                let mine =
                    Point { status: "same-code".into(), same_code_as: of.clone(), message: b.message.clone(), ..base };
                if theirs.is_empty() {
                    points.push(mine.clone());
                }
                for t in theirs {
                    points.push(Point {
                        position: mine.position,
                        commit: mine.commit.clone(),
                        date: mine.date.clone(),
                        subject: mine.subject.clone(),
                        status: mine.status.clone(),
                        proof: String::new(),
                        message: mine.message.clone(),
                        same_code_as: mine.same_code_as.clone(),
                        ..t
                    });
                }
                continue;
            }
            if let Some(ps) = with_counts(dir, &b.commit.id, e, &base, commit_points(dir, &b.commit.id, e, &base)?)? {
                points.extend(ps);
            }
        }
    }
    let commits = builds.into_iter().map(|b| b.commit).collect();
    let series = make_series(&id, dir, &mut points);
    Ok(Machine { id, fingerprint, commits, points, series })
}

/// Groups the points into series (a same-code commit shows its measured commit's values), marks
/// counter and image changes, finds change points on the measured points only (a same-code
/// commit can carry none) and looks up each one's confirmation in `machine_dir`.
fn make_series(machine: &str, machine_dir: &Path, points: &mut [Point]) -> Vec<Series> {
    let mut groups: BTreeMap<(String, String, String), Vec<usize>> = BTreeMap::new();
    for (i, p) in points.iter().enumerate() {
        if p.status == "ok" || (p.status == "same-code" && !p.mesh.is_empty()) {
            groups.entry((p.experiment.clone(), p.mesh.clone(), p.mode.clone())).or_default().push(i);
        }
    }
    let mut out = Vec::new();
    for ((experiment, mesh, mode), idx) in groups {
        let measured: Vec<usize> = idx.iter().copied().filter(|&i| points[i].status == "ok").collect();
        for w in measured.windows(2) {
            let (a, b) = (&points[w[0]], &points[w[1]]);
            let counters_changed = a.counters != b.counters && common_counters_differ(&a.counters, &b.counters);
            let image_changed = !a.image_sha.is_empty() && !b.image_sha.is_empty() && a.image_sha != b.image_sha;
            points[w[1]].counters_changed = counters_changed;
            points[w[1]].image_changed = image_changed;
        }
        let is_reference = idx.iter().all(|&i| points[i].mode == points[i].reference);
        let logs = |f: &dyn Fn(&Point) -> Option<f64>| -> (Vec<usize>, Vec<f64>) {
            measured.iter().filter_map(|&i| f(&points[i]).filter(|v| *v > 0.0).map(|v| (i, v.ln()))).unzip()
        };
        let steps = |at: &[usize], cps: Vec<ChangePoint>, metric: &str| -> Vec<Step> {
            cps.into_iter()
                .map(|c| {
                    let (head, before) = (at[c.index], at[c.index - 1]);
                    let check = super::confirm::check(
                        machine_dir,
                        &experiment,
                        (&points[before].commit, &points[head].commit),
                        (&mesh, &mode),
                        metric,
                        c.factor,
                    );
                    Step { cp: ChangePoint { index: head, ..c }, before, check }
                })
                .collect()
        };
        let (ra, rv) = logs(&|p| p.ratio_vs_ref);
        let (ta, tv) = logs(&|p| p.time_median_s);
        let ratio_changes =
            if is_reference { Vec::new() } else { steps(&ra, changepoint::detect(&rv, MIN_EFFECT), "ratio") };
        let time_changes = steps(&ta, changepoint::detect(&tv, MIN_EFFECT), "time");
        let counted: Vec<(usize, u64)> =
            measured.iter().filter_map(|&i| points[i].instructions.filter(|n| *n > 0).map(|n| (i, n))).collect();
        let instruction_changes = counted
            .windows(2)
            .map(|w| (w[1].0, w[0].0, w[1].1 as f64 / w[0].1 as f64))
            .filter(|(_, _, f)| (f - 1.0).abs() > MIN_EFFECT_INSTRUCTIONS)
            .map(|(index, before, factor)| {
                let commits = (points[before].commit.as_str(), points[index].commit.as_str());
                let clock = super::confirm::check(machine_dir, &experiment, commits, (&mesh, &mode), "time", factor);
                WorkStep { index, before, factor, clock }
            })
            .collect();
        out.push(Series {
            machine: machine.into(),
            ratio_changes,
            time_changes,
            instruction_changes,
            experiment,
            mesh,
            mode,
            is_reference,
            points: idx,
        });
    }
    out
}

/// Whether two `name=value;...` lists differ in a counter both have.
fn common_counters_differ(a: &str, b: &str) -> bool {
    let parse = |s: &str| -> BTreeMap<String, String> {
        s.split(';').filter_map(|kv| kv.split_once('=')).map(|(k, v)| (k.to_string(), v.to_string())).collect()
    };
    let (a, b) = (parse(a), parse(b));
    a.iter().any(|(k, v)| b.get(k).is_some_and(|w| w != v))
}

/// Every machine folder of the store.
pub fn read_store(root: &Path, repo: Option<&Path>) -> Result<Vec<Machine>> {
    let mut out = Vec::new();
    for (dir, fp) in store::machines(root)? {
        out.push(read_machine(&dir, fp, repo)?);
    }
    Ok(out)
}

/// Writes `history.csv`: every point of every machine. A table for people, never read back:
/// formulas quoted, and the store's text (subjects, dates, messages) with its control characters
/// shown (`\u{1b}`), so `cat history.csv` cannot clear a screen or plant a link.
pub fn write_csv(machines: &[Machine], path: &Path) -> Result<()> {
    let rows: Vec<&Point> = machines.iter().flat_map(|m| &m.points).collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("history.csv: {e}"))?;
    let bytes = crate::results::folders::escape_csv(&bytes)?;
    let text = crate::results::escape::terminal(&String::from_utf8_lossy(&bytes)).into_owned();
    crate::results::write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::image_sha;

    #[test]
    fn a_cells_image_digest_is_the_recorded_one_else_its_renders() {
        let dir = std::env::temp_dir().join(format!("cullbench-series-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("images")).unwrap();
        let recorded = "ab".repeat(32);
        // Recorded in summary.csv: no render needed (a stored run that keeps none).
        assert_eq!(image_sha(&dir, "images/x.png", &recorded), "abababababababab");
        // Not a digest (upper case is not one either), and no render: none, not a made-up one.
        assert_eq!(image_sha(&dir, "images/x.png", "not-a-digest"), "");
        assert_eq!(image_sha(&dir, "images/x.png", &recorded.to_uppercase()), "");
        // A render: its digest, the one compare and summary.csv use (size and pixels), before a
        // recorded one (which a stale or edited summary.csv could make anything).
        let img = image::RgbImage::from_pixel(3, 2, image::Rgb([1, 2, 3]));
        img.save(dir.join("images/x.png")).unwrap();
        let full = crate::analysis::image_diff::png_digest(&dir, "images/x.png").unwrap();
        assert_eq!(image_sha(&dir, "images/x.png", ""), full[..16]);
        assert_eq!(image_sha(&dir, "images/x.png", &recorded), full[..16]);
        // A path outside the folder is not read.
        assert_eq!(image_sha(&dir, "../x.png", ""), "");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
