//! Regression tracking (issue 14): the build commit a binary embeds, the dashboard and
//! history.csv of a store, and history's errors. The builds themselves (a worktree per commit,
//! the proof of each binary) run for real in CI (`.ci/run`), which builds HEAD in a store; they
//! take a minute each, too long for this suite.

mod common;
use common::{bin, browser_check, edit_summary, expect_exit_2, repo, tmpdir};
use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").arg("-C").arg(repo()).args(args).output().ok()?;
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

#[test]
fn the_binary_names_the_commit_it_was_built_from() {
    let o = bin().args(["version", "--json"]).output().unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let Some(head) = git(&["rev-parse", "HEAD"]) else {
        assert_eq!(v["commit"], "unknown", "outside a git checkout the commit is unknown");
        return;
    };
    assert_eq!(v["commit"], head.as_str(), "{v}");
    assert_eq!(v["tracer_commit"], head.as_str(), "{v}");
    let dirty = git(&["status", "--porcelain", "--", ":/crates", ":/Cargo.toml", ":/Cargo.lock"]).unwrap();
    assert_eq!(v["dirty"], !dirty.is_empty(), "{v}\n{dirty}");
    let text = String::from_utf8(bin().arg("version").output().unwrap().stdout).unwrap();
    assert!(text.contains(&head[..12]), "{text}");
}

#[test]
fn a_run_records_the_build_commit_and_the_checkout_head_apart() {
    let out = tmpdir("manifest");
    let exp = repo().join("experiments/smoke.toml");
    // Run from a folder outside any checkout: the build commit is still known.
    let o = bin()
        .current_dir(std::env::temp_dir())
        .args(["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quick"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: toml::Value = toml::from_str(&std::fs::read_to_string(out.join("manifest.toml")).unwrap()).unwrap();
    let v: serde_json::Value =
        serde_json::from_slice(&bin().args(["version", "--json"]).output().unwrap().stdout).unwrap();
    assert_eq!(m["commit"].as_str(), v["commit"].as_str());
    assert_eq!(m["checkout_head"].as_str(), Some(""), "the temp folder is no checkout");
}

const FINGERPRINT: &str = "cpu_model = \"test\"\ncpu_flags_sha = \"0\"\nmicrocode = \"\"\ncores = 2\nkernel = \"k\"\n\
                           rustc = \"r\"\ngovernor = \"\"\nbuild = \"b\"\n";

fn commit_record(dir: &Path, id: &str, date: &str, built: bool) {
    std::fs::create_dir_all(dir).unwrap();
    let status = if built { "built" } else { "build-failed" };
    let rec = serde_json::json!({
        "commit": { "id": id, "subject": format!("subject of {}", &id[..7]), "date": date },
        "status": status, "proof": if built { Some("embedded") } else { None },
        "build_info": null, "binary_sha256": "", "seconds": 1.0,
        "message": if built { "" } else { "cargo build failed:\nerror[E0425]: cannot find value" },
    });
    std::fs::write(dir.join("build.json"), rec.to_string()).unwrap();
}

fn run_record(dir: &Path, id: &str) {
    let rec = serde_json::json!({
        "commit": id, "experiment": "smoke", "experiment_sha256": "x", "binary_sha256": "", "status": "ok",
        "exit_code": 0, "seconds": 1.0, "started": "2026-12-16T00:00:00Z", "message": "",
    });
    std::fs::write(dir.join("smoke.json"), rec.to_string()).unwrap();
}

/// A store with three commits: two with real smoke runs (the second with one counter changed),
/// one that did not build. The records are written here; the run folders are real runs.
fn make_store(root: &Path) -> std::path::PathBuf {
    let machine = root.join("abcdef012345");
    std::fs::create_dir_all(&machine).unwrap();
    std::fs::write(machine.join("fingerprint.toml"), FINGERPRINT).unwrap();
    let exp = repo().join("experiments/smoke.toml");
    let ids = ["a".repeat(40), "b".repeat(40), "c".repeat(40)];
    for (k, id) in ids.iter().enumerate() {
        let dir = machine.join(id);
        commit_record(&dir, id, &format!("2026-12-1{}T00:00:00Z", k + 1), k < 2);
        if k < 2 {
            let out = dir.join("smoke");
            let o =
                bin().args(["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quick"]).output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            run_record(&dir, id);
        }
    }
    let second = machine.join(&ids[1]).join("smoke");
    let rows = std::fs::read_to_string(second.join("summary.csv")).unwrap();
    let tests = rows.lines().find(|l| l.contains(",distance,")).unwrap().split(',').count();
    assert!(tests > 0);
    edit_summary(&second, "distance", "triangle_tests", "12345");
    // Counted runs (`history run --metric instructions`): the second commit does 1.2 % more
    // work in dolphin/none, the same in dolphin/distance.
    for (id, none) in [(&ids[0], 1_000_000u64), (&ids[1], 1_012_000)] {
        let dir = machine.join(id).join("instructions");
        std::fs::create_dir_all(&dir).unwrap();
        let rec = serde_json::json!({
            "commit": id, "experiment": "smoke", "experiment_sha256": "x", "binary_sha256": "", "status": "ok",
            "message": "", "seconds": 1.0, "counts": { "dolphin/none": none, "dolphin/distance": 777 },
        });
        std::fs::write(dir.join("smoke.json"), rec.to_string()).unwrap();
        // An experiment only counted, never timed: its points come from the counted run's folder.
        let rec = serde_json::json!({
            "commit": id, "experiment": "counted", "experiment_sha256": "x", "binary_sha256": "", "status": "ok",
            "message": "", "seconds": 1.0, "counts": { "dolphin/none": none },
        });
        std::fs::write(dir.join("counted.json"), rec.to_string()).unwrap();
        assert!(
            Command::new("cp")
                .arg("-r")
                .arg(machine.join(&ids[0]).join("smoke"))
                .arg(dir.join("counted"))
                .status()
                .unwrap()
                .success()
        );
    }
    // A fourth commit that changed no measured code: recorded as the second's.
    let same = "d".repeat(40);
    std::fs::create_dir_all(machine.join(&same)).unwrap();
    let rec = serde_json::json!({
        "commit": { "id": same, "subject": "docs only", "date": "2026-12-14T00:00:00Z" }, "status": "same-code",
        "proof": null, "build_info": null, "binary_sha256": "", "seconds": 0.0, "message": "not built",
        "same_code_as": ids[1],
    });
    std::fs::write(machine.join(&same).join("build.json"), rec.to_string()).unwrap();
    machine
}

#[test]
fn the_dashboard_and_history_csv_of_a_store() {
    let d = tmpdir("dashboard");
    make_store(&d.join("store"));
    let site = d.join("site");
    let o = bin()
        .args(["history", "report", "--store", d.join("store").to_str().unwrap(), "--out", site.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("dolphin/none instructions +1.20 % at bbbbbbb"), "{out}");
    assert!(out.contains("counted: dolphin/none instructions +1.20 % at bbbbbbb"), "{out}");
    assert_eq!(out.matches(" instructions ").count(), 2, "only the counts that changed: {out}");
    let html = std::fs::read_to_string(site.join("index.html")).unwrap();
    for must in [
        "Change points, confirmed (0)",
        "Instruction counts changed (2)",
        "same-code",
        "Counters or images changed (1)",
        "build-failed",
        "subject of bbbbbbb",
        "<svg class=\"chart\"",
    ] {
        assert!(html.contains(must), "index.html lacks {must:?}");
    }
    assert!(!html.contains("http://") || !html.contains("src=\"http"), "the page must not load anything");
    let mut r = csv::Reader::from_path(site.join("history.csv")).unwrap();
    let rows: Vec<std::collections::BTreeMap<String, String>> = r.deserialize().map(|x| x.unwrap()).collect();
    let cells = rows.iter().filter(|r| r["commit"] == "a".repeat(40)).count();
    assert!(cells >= 4, "one row per cell of the first commit: {cells}");
    assert_eq!(rows.iter().filter(|r| r["commit"] == "c".repeat(40)).count(), 2, "a row per experiment");
    let none = |c: &str| {
        rows.iter()
            .find(|r| r["commit"] == c.repeat(40) && r["mode"] == "none" && r["experiment"] == "smoke")
            .unwrap()
            .clone()
    };
    assert_eq!((none("a")["instructions"].as_str(), none("b")["instructions"].as_str()), ("1000000", "1012000"));
    // The same-code commit shows the second commit's values, and says so.
    let (b, d) = (none("b"), none("d"));
    assert_eq!((d["status"].as_str(), d["same_code_as"].as_str()), ("same-code", b["commit"].as_str()));
    assert_eq!((&d["time_median_s"], &d["instructions"]), (&b["time_median_s"], &b["instructions"]));
    assert_eq!(rows.iter().find(|r| r["commit"] == "c".repeat(40)).unwrap()["status"], "build-failed");
    let changed: Vec<_> =
        rows.iter().filter(|r| r["counters_changed"] == "true").map(|r| (&r["commit"][..1], &r["mode"])).collect();
    assert_eq!(changed, vec![("b", &"distance".to_string())]);
    browser_check(&site.join("index.html"), "history-dashboard");
}

#[test]
fn history_errors_name_what_is_wrong() {
    let d = tmpdir("errors");
    let s = d.join("store");
    let smoke = repo().join("experiments/smoke.toml");
    let (e, st) = (smoke.to_str().unwrap(), s.to_str().unwrap());
    expect_exit_2(&["history", "run", e, "--commits", "no-such-revision", "--store", st], &["no-such-revision"]);
    expect_exit_2(&["history", "run", "/no/such.toml", "--commits", "HEAD", "--store", st], &["/no/such.toml"]);
    expect_exit_2(&["history", "run", e, "--commits", "HEAD", "--store", st, "--engine", "k8s"], &["k8s"]);
    expect_exit_2(&["history", "report", "--store", d.join("empty").to_str().unwrap(), "--out", st], &["empty"]);
    expect_exit_2(
        &["history", "bisect", e, "--good", "HEAD", "--bad", "HEAD", "--cell", "nocell", "--store", st],
        &["--cell", "MESH/MODE"],
    );
    expect_exit_2(
        &[
            "history", "bisect", e, "--good", "HEAD", "--bad", "HEAD", "--cell", "a/b", "--store", st, "--metric",
            "speed",
        ],
        &["speed"],
    );
    expect_exit_2(&["run", e, "--engine", "parallel"], &["--shards"]);
    // A binary given for a commit must prove to be that commit's build: this one is HEAD's (or a
    // working tree's), never HEAD~1's; a file that is no cullbench cannot say.
    let me = common::bin_path();
    let me = me.to_str().unwrap();
    expect_exit_2(
        &["history", "run", e, "--commits", "HEAD~1", "--store", st, "--binary", me],
        &["--binary", "not a clean build of any of --commits"],
    );
    expect_exit_2(
        &["history", "run", e, "--commits", "HEAD", "--store", st, "--binary", "/no/such/binary"],
        &["/no/such/binary", "not a file"],
    );
}

fn sha256(p: &Path) -> String {
    use std::fmt::Write;
    let o = Command::new("sha256sum").arg(p).output().unwrap();
    let s = String::from_utf8_lossy(&o.stdout);
    let mut out = String::new();
    let _ = write!(out, "{}", s.split_whitespace().next().unwrap());
    out
}

/// `history task` with a store whose commit's binary is this build's (copied in, with its build
/// record): the run is stored, a second task skips it, an interrupted one (record `running`) is
/// resumed, and an experiment the binary cannot run is recorded as run-failed without failing.
#[test]
fn history_tasks_store_skip_resume_and_record_failures() {
    let d = tmpdir("tasks");
    let store = d.join("store");
    // The store's machine folder is named by this machine's fingerprint: the first task makes it.
    let id = "d".repeat(40);
    let plan = |exps: &[&Path]| {
        let files: Vec<serde_json::Value> = exps
            .iter()
            .map(|p| {
                let name = p.file_stem().unwrap().to_str().unwrap().to_string();
                serde_json::json!({ "path": p, "name": name, "sha256": sha256(p) })
            })
            .collect();
        let p = d.join("plan.json");
        let units = serde_json::json!([{ "round": 0, "commit": id }, { "round": 1, "commit": id }]);
        let plan =
            serde_json::json!({ "commits": [id], "experiments": files, "quick": true, "rounds": 2, "units": units });
        std::fs::write(&p, plan.to_string()).unwrap();
        p
    };
    let task_at = |plan: &Path, index: &str| {
        let o = bin()
            .args([
                "history",
                "task",
                "--store",
                store.to_str().unwrap(),
                "--plan",
                plan.to_str().unwrap(),
                "--index",
                index,
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let task = |plan: &Path| task_at(plan, "0");
    // A first task with no build record is an error that names the commit.
    let smoke = repo().join("experiments/smoke.toml");
    let p = plan(&[&smoke]);
    let o = bin()
        .args(["history", "task", "--store", store.to_str().unwrap(), "--plan", p.to_str().unwrap(), "--index", "0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(&id[..7]));
    let machine = std::fs::read_dir(&store)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.join("fingerprint.toml").is_file())
        .unwrap();
    let cdir = machine.join(&id);
    std::fs::create_dir_all(&cdir).unwrap();
    std::fs::copy(env!("CARGO_BIN_EXE_cullbench"), cdir.join("cullbench")).unwrap();
    let rec = serde_json::json!({
        "commit": { "id": id, "subject": "this build", "date": "2026-12-16T00:00:00Z" }, "status": "built",
        "proof": "embedded", "build_info": null, "binary_sha256": sha256(&cdir.join("cullbench")),
        "seconds": 1.0, "message": "",
    });
    std::fs::write(cdir.join("build.json"), common::sealed_record(rec)).unwrap();
    task(&p);
    let record = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(cdir.join("smoke.json")).unwrap()).unwrap()
    };
    assert_eq!(record()["status"], "ok");
    let summary = cdir.join("smoke/summary.csv");
    let first = std::fs::metadata(&summary).unwrap().modified().unwrap();
    task(&p);
    assert_eq!(std::fs::metadata(&summary).unwrap().modified().unwrap(), first, "a stored run is skipped");
    // Interrupted: the record says running. The next task resumes it and marks it ok.
    let mut r = record();
    r["status"] = "running".into();
    std::fs::write(cdir.join("smoke.json"), r.to_string()).unwrap();
    task(&p);
    assert_eq!(record()["status"], "ok");
    // The plan's second unit is the commit's second round, in its own folder.
    let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
    task_at(&p, "1");
    let second: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cdir.join("rounds/1/smoke.json")).unwrap()).unwrap();
    assert_eq!((second["status"].as_str(), second["round"].as_u64()), (Some("ok"), Some(1)));
    assert!(cdir.join("rounds/1/smoke/summary.csv").is_file());
    assert_eq!(std::fs::metadata(&summary).unwrap().modified().unwrap(), before, "round 0 untouched");
    // An experiment this binary cannot run (an unknown key) is recorded, not fatal.
    let bad = d.join("future.toml");
    std::fs::write(&bad, std::fs::read_to_string(&smoke).unwrap() + "\nkey_from_the_future = 1\n").unwrap();
    task(&plan(&[&smoke, &bad]));
    let f: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cdir.join("future.json")).unwrap()).unwrap();
    assert_eq!(f["status"], "run-failed");
    assert!(f["message"].as_str().unwrap().contains("key_from_the_future"), "{f}");
}

/// A store of six commits whose series hold two steps the fit finds: every cell's time doubles at
/// the fourth commit, whose "binary" renders every experiment at twice its width and height (four
/// times the work: a slowdown no load of the machine hides, as one core against two can),
/// and the distance cell's ratio rises 1.5x at the third, whose binary is the same as the
/// second's (a step of the data, not of the code). Before `history confirm` neither is listed;
/// after it, the time steps are, with the ab's sizes, and the ratio step is not.
#[test]
fn change_points_are_listed_only_when_an_ab_confirms_them() {
    let _t = common::timing_lock();
    let d = tmpdir("confirm");
    let root = d.join("store");
    let machine = cullbench::commands::history::open_store(&root).unwrap().machine_dir();
    let smoke = repo().join("experiments/smoke.toml");
    let run = d.join("run");
    let o = bin().args(["run", smoke.to_str().unwrap(), "--out", run.to_str().unwrap()]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let me = common::bin_path();
    let slow = d.join("four-times.sh");
    let script = format!(
        "#!/bin/sh\nif [ \"$1\" = run ]; then\n  big=\"${{2%.toml}}-big.toml\"\n  sed -e 's/^width = .*/width = 128/' \
         -e 's/^height = .*/height = 96/' \"$2\" > \"$big\"\n  shift 2\n  exec '{0}' run \"$big\" \"$@\"\nfi\n\
         exec '{0}' \"$@\"\n",
        me.display()
    );
    std::fs::write(&slow, script).unwrap();
    std::process::Command::new("chmod").arg("+x").arg(&slow).status().unwrap();
    let rows = common::read_rows(&run.join("summary.csv"));
    let ids: Vec<String> = "abcdef".chars().map(|c| c.to_string().repeat(40)).collect();
    for (k, id) in ids.iter().enumerate() {
        let cdir = machine.join(id);
        std::fs::create_dir_all(&cdir).unwrap();
        std::fs::copy(if k < 3 { &me } else { &slow }, cdir.join("cullbench")).unwrap();
        let rec = serde_json::json!({
            "commit": {
                "id": id, "subject": format!("subject of {}", &id[..7]), "date": format!("2026-12-1{k}T00:00:00Z"),
            },
            "status": "built", "proof": "embedded", "build_info": null,
            "binary_sha256": sha256(&cdir.join("cullbench")), "seconds": 1.0, "message": "",
        });
        std::fs::write(cdir.join("build.json"), common::sealed_record(rec)).unwrap();
        let out = cdir.join("smoke");
        assert!(Command::new("cp").arg("-r").arg(&run).arg(&out).status().unwrap().success());
        run_record(&cdir, id);
        for r in &rows {
            let num = |c: &str| r[c].parse::<f64>().unwrap();
            if k >= 3 {
                common::edit_summary(&out, &r["mode"], "time_median_s", &format!("{}", 2.0 * num("time_median_s")));
            }
            if k >= 2 && r["mode"] == "distance" {
                common::edit_summary(&out, "distance", "ratio_vs_ref", &format!("{}", 1.5 * num("ratio_vs_ref")));
            }
        }
    }
    let st = root.to_str().unwrap();
    let report = || {
        let site = d.join("site");
        let o = bin().args(["history", "report", "--store", st, "--out", site.to_str().unwrap()]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let html = std::fs::read_to_string(site.join("index.html")).unwrap();
        (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned(), html)
    };
    let (out, err, html) = report();
    assert_eq!(out, "", "nothing is a change point before its ab");
    assert!(err.contains("not yet checked"), "{err}");
    assert!(html.contains("Change points, confirmed (0)"), "the dashboard says none is confirmed");
    let o = bin()
        .args(["history", "confirm", smoke.to_str().unwrap(), "--store", st])
        .args(["--min-rounds", "5", "--max-rounds", "8", "--precision", "0.05", "--budget-s", "30"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (out, err, html) = report();
    // Every cell's time step at the fourth commit is listed, slower, sized by its ab; the ratio
    // step, between two identical binaries, is not.
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), rows.len(), "confirmed time steps:\n{out}\n{err}");
    for l in &lines {
        assert!(l.contains(" time ") && l.contains("slower (ab x") && l.contains(&ids[3][..7]), "{l}");
    }
    let not = rows.len() + 1 - lines.len();
    assert!(err.contains(&format!("{not} steps of the fit that their ab did not confirm, 0 not yet checked")), "{err}");
    assert!(html.contains(&format!("Change points, confirmed ({})", lines.len())), "the dashboard lists them");
    assert!(html.contains(&format!("Steps of the fit not confirmed ({not})")));
}
