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
use std::path::Path;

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
    /// sha256 (first 16 hex digits) of the cell's image pixels.
    pub image_sha: String,
    pub counters_changed: bool,
    pub image_changed: bool,
    /// How the binary is known to be the commit's (embedded, clean-rebuild).
    pub proof: String,
    /// Why it did not run.
    pub message: String,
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
    pub ratio_changes: Vec<ChangePoint>,
    pub time_changes: Vec<ChangePoint>,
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

fn image_sha(run_dir: &Path, rel: &str) -> String {
    use sha2::Digest;
    if rel.is_empty() || !crate::results::rows::is_safe_image_path(rel) {
        return String::new();
    }
    match crate::results::input::read_image(run_dir, rel) {
        Ok(img) => sha2::Sha256::digest(img.as_raw()).iter().take(8).map(|b| format!("{b:02x}")).collect(),
        Err(_) => String::new(),
    }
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
            image_sha: image_sha(dir, get("image")),
            ..base.clone()
        });
    }
    Ok(out)
}

/// Reads one machine folder.
fn read_machine(dir: &Path, fingerprint: Fingerprint, repo: Option<&Path>) -> Result<Machine> {
    let id = dir.file_name().and_then(|s| s.to_str()).unwrap_or("").to_string();
    let mut builds = store::stored_builds(dir)?;
    order(&mut builds, repo);
    let mut experiments: Vec<String> = Vec::new();
    for b in &builds {
        for e in std::fs::read_dir(dir.join(&b.commit.id)).into_iter().flatten().flatten() {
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
        let cdir = dir.join(&b.commit.id);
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
            match store::stored_run(&cdir, e)? {
                Some(r) if r.status == RunStatus::Ok => {
                    // The run folder itself must be the store's, not a link to some other folder.
                    crate::results::input::check_no_links(dir, &Path::new(&b.commit.id).join(e))?;
                    let cells = cell_points(&Point { status: "ok".into(), ..base }, &cdir.join(e))?;
                    points.extend(cells);
                }
                Some(r) => points.push(Point { status: "run-failed".into(), message: r.message.clone(), ..base }),
                None => {}
            }
        }
    }
    let commits = builds.into_iter().map(|b| b.commit).collect();
    let series = make_series(&id, &mut points);
    Ok(Machine { id, fingerprint, commits, points, series })
}

/// Groups the points into series, marks counter and image changes, finds change points.
fn make_series(machine: &str, points: &mut [Point]) -> Vec<Series> {
    let mut groups: BTreeMap<(String, String, String), Vec<usize>> = BTreeMap::new();
    for (i, p) in points.iter().enumerate() {
        if p.status == "ok" {
            groups.entry((p.experiment.clone(), p.mesh.clone(), p.mode.clone())).or_default().push(i);
        }
    }
    let mut out = Vec::new();
    for ((experiment, mesh, mode), idx) in groups {
        for w in idx.windows(2) {
            let (a, b) = (&points[w[0]], &points[w[1]]);
            let counters_changed = a.counters != b.counters && common_counters_differ(&a.counters, &b.counters);
            let image_changed = !a.image_sha.is_empty() && !b.image_sha.is_empty() && a.image_sha != b.image_sha;
            points[w[1]].counters_changed = counters_changed;
            points[w[1]].image_changed = image_changed;
        }
        let is_reference = idx.iter().all(|&i| points[i].mode == points[i].reference);
        let logs = |f: &dyn Fn(&Point) -> Option<f64>| -> (Vec<usize>, Vec<f64>) {
            idx.iter().filter_map(|&i| f(&points[i]).filter(|v| *v > 0.0).map(|v| (i, v.ln()))).unzip()
        };
        let remap = |at: &[usize], cps: Vec<ChangePoint>| -> Vec<ChangePoint> {
            cps.into_iter().map(|c| ChangePoint { index: at[c.index], ..c }).collect()
        };
        let (ra, rv) = logs(&|p| p.ratio_vs_ref);
        let (ta, tv) = logs(&|p| p.time_median_s);
        out.push(Series {
            machine: machine.into(),
            ratio_changes: if is_reference { Vec::new() } else { remap(&ra, changepoint::detect(&rv, MIN_EFFECT)) },
            time_changes: remap(&ta, changepoint::detect(&tv, MIN_EFFECT)),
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

/// Writes `history.csv`: every point of every machine.
pub fn write_csv(machines: &[Machine], path: &Path) -> Result<()> {
    let rows: Vec<&Point> = machines.iter().flat_map(|m| &m.points).collect();
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("history.csv: {e}"))?;
    crate::results::write_atomic(path, &crate::results::folders::escape_csv(&bytes)?)
}
