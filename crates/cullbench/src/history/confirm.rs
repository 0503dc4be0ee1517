//! Confirmation of change points: `history confirm` runs an `ab` (paired, interleaved rounds in
//! fresh processes, `commands::ab`) of the two measured commits around each step the fit found,
//! and keeps what it said of every cell:
//! ```text
//! STORE/<fp>/confirm/<base>-<head>/<experiment>.json   a [`Confirmation`]
//! STORE/<fp>/confirm/<base>-<head>/<experiment>/       the ab's folder (ab.md, ab.csv, ab.json, rounds)
//! ```
//! A step is listed by `history report` only when its `ab` found the change in the step's
//! direction (slower or faster, significant at the ab's false discovery rate and beyond its
//! margin); its size and interval are then the `ab`'s. A ratio step is judged on the rounds'
//! paired differences of the cell's log ratio to its reference (head minus base), a time step on
//! those of its log time.

use super::series::Check;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What the `ab` said of one cell in one metric.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Judged {
    /// slower, faster, same or inconclusive (`analysis::ab::Verdict`).
    pub verdict: String,
    /// Head over base, and its 95 % interval.
    pub factor: f64,
    pub low: f64,
    pub high: f64,
    pub rounds: usize,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ConfirmedCell {
    pub mesh: String,
    pub mode: String,
    pub time: Option<Judged>,
    /// `None` for a reference cell.
    pub ratio: Option<Judged>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Confirmation {
    pub experiment: String,
    pub experiment_sha256: String,
    pub base: String,
    pub head: String,
    pub rounds: usize,
    pub seconds: f64,
    pub cells: Vec<ConfirmedCell>,
}

/// The folder of one confirmation (both ids checked hex by the caller's store).
pub fn dir(machine_dir: &Path, base: &str, head: &str) -> PathBuf {
    machine_dir.join("confirm").join(format!("{base}-{head}"))
}

/// The stored confirmation of `experiment` between two commits, if any (read without following
/// a link, as every record of a store is).
pub fn load(machine_dir: &Path, experiment: &str, base: &str, head: &str) -> Option<Confirmation> {
    use crate::results::input::{MAX_TABLE_BYTES, read_in_folder};
    let ok = |s: &str| super::store::is_commit_id(s);
    if !(ok(base) && ok(head)) || crate::results::labels::check_experiment_name(experiment).is_err() {
        return None;
    }
    let rel = Path::new("confirm").join(format!("{base}-{head}"));
    crate::results::input::check_no_links(machine_dir, &rel).ok()?;
    let bytes =
        read_in_folder(&machine_dir.join(&rel), &format!("{experiment}.json"), "record", MAX_TABLE_BYTES).ok()?;
    let c: Confirmation = serde_json::from_slice(&bytes).ok()?;
    (c.base == base && c.head == head && c.experiment == experiment).then_some(c)
}

/// What the stored confirmation says of a step of `factor` (after over before) in `metric`
/// ("ratio" or "time") of cell `mesh/mode` between `commits` (before, after).
pub fn check(
    machine_dir: &Path,
    experiment: &str,
    commits: (&str, &str),
    cell: (&str, &str),
    metric: &str,
    factor: f64,
) -> Check {
    let Some(c) = load(machine_dir, experiment, commits.0, commits.1) else { return Check::NotChecked };
    let unjudged = |verdict: &str| Check::NotConfirmed {
        verdict: verdict.into(),
        factor: f64::NAN,
        low: f64::NAN,
        high: f64::NAN,
        rounds: 0,
    };
    let Some(cell) = c.cells.iter().find(|x| x.mesh == cell.0 && x.mode == cell.1) else {
        return unjudged("not in the ab");
    };
    let j = if metric == "ratio" { cell.ratio.as_ref() } else { cell.time.as_ref() };
    let Some(j) = j else { return unjudged("not judged") };
    // The record is the store's: its numbers count only when they could be an ab's (finite and
    // positive, the factor inside its interval and on the verdict's side of 1, rounds within
    // ab's cap); a "slower" record of factor 0.5 was listed as a confirmed "2.00x faster".
    let sane = j.factor.is_finite()
        && j.low.is_finite()
        && j.high.is_finite()
        && 0.0 < j.low
        && j.low <= j.factor
        && j.factor <= j.high
        && (1..=1000).contains(&j.rounds)
        && match j.verdict.as_str() {
            "slower" => j.factor > 1.0,
            "faster" => j.factor < 1.0,
            _ => true,
        };
    if !sane {
        return unjudged("unreadable");
    }
    let along = (j.verdict == "slower" && factor > 1.0) || (j.verdict == "faster" && factor < 1.0);
    if along {
        Check::Confirmed { factor: j.factor, low: j.low, high: j.high, rounds: j.rounds }
    } else {
        // The record is the store's (someone else's): a verdict is one of ab's words, else it
        // is not taken as one (its text reached the terminal and the dashboard).
        let known = ["slower", "faster", "same", "inconclusive", "not judged"];
        let verdict = if known.contains(&j.verdict.as_str()) { j.verdict.clone() } else { "unreadable".into() };
        Check::NotConfirmed { verdict, factor: j.factor, low: j.low, high: j.high, rounds: j.rounds }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn store_with(c: &Confirmation) -> PathBuf {
        let t = std::env::temp_dir().join(format!("cullbench-confirm-{}", std::process::id()));
        let d = dir(&t, &c.base, &c.head);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(format!("{}.json", c.experiment)), serde_json::to_string(c).unwrap()).unwrap();
        t
    }

    #[test]
    fn a_step_is_confirmed_only_by_an_ab_that_found_it_in_its_direction() {
        let (a, b) = ("a".repeat(40), "b".repeat(40));
        let judged =
            |v: &str, f: f64| Some(Judged { verdict: v.into(), factor: f, low: f * 0.99, high: f * 1.01, rounds: 6 });
        let c = Confirmation {
            experiment: "smoke".into(),
            experiment_sha256: String::new(),
            base: a.clone(),
            head: b.clone(),
            rounds: 6,
            seconds: 1.0,
            cells: vec![
                ConfirmedCell {
                    mesh: "m".into(),
                    mode: "slow".into(),
                    time: judged("slower", 1.1),
                    ratio: judged("same", 1.0),
                },
                ConfirmedCell { mesh: "m".into(), mode: "none".into(), time: judged("faster", 0.9), ratio: None },
                // A record's verdict is the store's text: only ab's own words are taken.
                ConfirmedCell { mesh: "m".into(), mode: "liar".into(), time: judged("slower", 0.5), ratio: None },
                ConfirmedCell {
                    mesh: "m".into(),
                    mode: "odd".into(),
                    time: judged("\u{1b}]0;PWNED\u{7}\u{1b}[2J", 1.1),
                    ratio: None,
                },
            ],
        };
        let t = store_with(&c);
        let check = |mode: &str, metric: &str, f: f64| super::check(&t, "smoke", (&a, &b), ("m", mode), metric, f);
        assert!(matches!(check("slow", "time", 1.08), Check::Confirmed { factor, .. } if factor == 1.1));
        // The other direction, a same verdict, a reference's ratio, a missing cell: not confirmed.
        assert!(matches!(check("slow", "time", 0.9), Check::NotConfirmed { .. }));
        assert!(matches!(check("slow", "ratio", 1.08), Check::NotConfirmed { ref verdict, .. } if verdict == "same"));
        assert!(matches!(check("none", "ratio", 0.9), Check::NotConfirmed { .. }));
        assert!(matches!(check("gone", "time", 1.2), Check::NotConfirmed { .. }));
        assert!(matches!(check("none", "time", 0.9), Check::Confirmed { .. }));
        assert!(
            matches!(check("odd", "time", 1.08), Check::NotConfirmed { ref verdict, .. } if verdict == "unreadable")
        );
        // A "slower" record whose factor says faster: not a confirmation of anything.
        assert!(
            matches!(check("liar", "time", 1.08), Check::NotConfirmed { ref verdict, .. } if verdict == "unreadable")
        );
        // Another pair of commits, another experiment: not checked.
        assert_eq!(super::check(&t, "smoke", (&b, &a), ("m", "slow"), "time", 1.08), Check::NotChecked);
        assert_eq!(super::check(&t, "table2", (&a, &b), ("m", "slow"), "time", 1.08), Check::NotChecked);
        std::fs::remove_dir_all(&t).unwrap();
    }
}
