//! Untrusted input (issue 29), the second round of its classes: variants a hostile review found
//! after the first fixes (tests/untrusted.rs). Each test is a class, each input one example:
//! links planted in a folder cullbench *writes* (an engine's work folder, an `ab` folder, a
//! store), files with another name or of another kind than theirs, what a foreign binary says
//! of itself, a lock released before the run is done, runs paired that were measured
//! differently, numbers printed too coarse to carry their verdict, machine-readable output on
//! an error, and option values that are not numbers.
//!
//! `CULLBENCH_TEST_BIN=path` runs these against another build (an older commit's).

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const OCTAHEDRON: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
                          f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).output().unwrap()
}

fn ok_in(dir: &Path, args: &[&str]) -> Output {
    let o = run_in(dir, args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// `d/NAME.toml` over `d/octa.obj` (and `d/octb.obj` when `two`), modes none and distance,
/// 8x6, one repetition, with `extra` appended.
fn experiment(d: &Path, name: &str, two: bool, extra: &str) -> PathBuf {
    std::fs::write(d.join("octa.obj"), OCTAHEDRON).unwrap();
    std::fs::write(d.join("octb.obj"), OCTAHEDRON).unwrap();
    let meshes = if two { "[\"octa.obj\", \"octb.obj\"]" } else { "[\"octa.obj\"]" };
    let p = d.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        format!(
            "meshes = {meshes}\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\nwidth = 8\nheight = 6\n\
             repetitions = 1\nwarmup = 0\nmin_sample_s = 0\n{extra}"
        ),
    )
    .unwrap();
    p
}

fn victim(d: &Path, name: &str) -> PathBuf {
    let v = d.join(name);
    std::fs::write(&v, "precious").unwrap();
    v
}

fn assert_intact(v: &Path) {
    assert_eq!(std::fs::read_to_string(v).unwrap(), "precious", "{} was written through a link", v.display());
}

fn have(tool: &str) -> bool {
    let have = Command::new(tool).arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok();
    assert!(have || std::env::var("CULLBENCH_REQUIRE_SCALEOUT").is_err(), "{tool} is required and missing");
    have
}

/// A script that answers `version --json` with `json` and runs the real binary otherwise.
fn fake_binary(d: &Path, name: &str, json: &str) -> PathBuf {
    let p = d.join(name);
    let json_file = d.join(format!("{name}.json"));
    std::fs::write(&json_file, json).unwrap();
    std::fs::write(
        &p,
        format!(
            "#!/bin/sh\nif [ \"$1\" = version ]; then cat '{}'; exit 0; fi\nexec '{}' \"$@\"\n",
            s(&json_file),
            s(&bin_path())
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn head() -> String {
    let o = Command::new("git").current_dir(repo()).args(["rev-parse", "HEAD"]).output().unwrap();
    String::from_utf8(o.stdout).unwrap().trim().to_string()
}

fn no_control(o: &Output, what: &str) {
    for (name, bytes) in [("stdout", &o.stdout), ("stderr", &o.stderr)] {
        let text = String::from_utf8_lossy(bytes);
        let raw =
            text.chars().any(|c| (c.is_control() && c != '\n' && c != '\t') || ('\u{202a}'..='\u{202e}').contains(&c));
        assert!(!raw, "{what}: a control character reached {name}: {text:?}");
    }
}

#[test]
fn links_in_a_folder_cullbench_writes_are_never_written_through() {
    let d = tmpdir("write-links");
    let two = experiment(&d, "two", true, "");
    // An engine's work folder beside --out: a linked task log and a linked heartbeat.
    let mut engines = vec!["local"];
    if have("parallel") {
        engines.push("parallel");
    }
    for engine in engines {
        let (log, beat) = (victim(&d, &format!("{engine}-log")), victim(&d, &format!("{engine}-beat")));
        let work = d.join(format!("{engine}.shards"));
        std::fs::create_dir_all(&work).unwrap();
        std::os::unix::fs::symlink(&log, work.join("task-1.log")).unwrap();
        std::os::unix::fs::symlink(&beat, work.join("heartbeat")).unwrap();
        let out = d.join(engine);
        ok_in(&d, &["run", s(&two), "--shards", "2", "--engine", engine, "--out", s(&out)]);
        assert_intact(&log);
        assert_intact(&beat);
    }
    // A linked shard folder in the work folder is refused before any shard runs.
    let work = d.join("linked.shards");
    std::fs::create_dir_all(&work).unwrap();
    let elsewhere = d.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, work.join("1")).unwrap();
    expect_exit_2(&["run", s(&two), "--shards", "2", "--out", s(&d.join("linked"))], &["symbolic link"]);
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    // An ab folder whose rounds/ and experiments/ are links: refused, nothing removed or written.
    let one = experiment(&d, "one", false, "");
    let abo = d.join("abo");
    let (rounds, exps) = (d.join("rounds-elsewhere"), d.join("exps-elsewhere"));
    std::fs::create_dir_all(rounds.join("000-A/one")).unwrap();
    let kept = victim(&rounds.join("000-A/one"), "kept");
    std::fs::create_dir_all(&exps).unwrap();
    std::fs::create_dir_all(&abo).unwrap();
    std::os::unix::fs::symlink(&rounds, abo.join("rounds")).unwrap();
    std::os::unix::fs::symlink(&exps, abo.join("experiments")).unwrap();
    let b = s(&bin_path()).to_string();
    let args = ["ab", "--base", &b, "--head", &b, s(&one), "--out", s(&abo), "--min-rounds", "2", "--max-rounds", "2"];
    expect_exit_2(&args, &["symbolic link"]);
    assert_intact(&kept);
    assert_eq!(std::fs::read_dir(&exps).unwrap().count(), 0, "the experiment copy went through the link");
    // A store whose commit folder holds links at the binary's names: the copy never follows one.
    let id = head();
    let info = serde_json::json!({ "version": "0.1.0", "commit": id, "dirty": false, "tracer_commit": id,
        "tracer_dirty": false, "rustc": "rustc 1.0", "profile": "release" });
    let fake = fake_binary(&d, "fake", &info.to_string());
    let st = d.join("store");
    let e3 = experiment(&d, "e3", false, "");
    // A first call makes the store's machine folder (and fails on the missing binary).
    let _ = run_in(&repo(), &["history", "run", s(&e3), "--commits", &id, "--store", s(&st), "--binary", "/no/such"]);
    let machine = std::fs::read_dir(&st).unwrap().flatten().find(|e| e.path().join("fingerprint.toml").is_file());
    let commit_dir = machine.expect("the store's machine folder").path().join(&id);
    std::fs::create_dir_all(&commit_dir).unwrap();
    let (tmp_v, bin_v) = (victim(&d, "tmp-victim"), victim(&d, "bin-victim"));
    std::os::unix::fs::symlink(&tmp_v, commit_dir.join("cullbench.tmp")).unwrap();
    std::os::unix::fs::symlink(&bin_v, commit_dir.join("cullbench")).unwrap();
    let o = run_in(&repo(), &["history", "run", s(&e3), "--commits", &id, "--store", s(&st), "--binary", s(&fake)]);
    assert_intact(&tmp_v);
    assert_intact(&bin_v);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"), "{o:?}");
}

#[test]
fn files_with_another_name_or_of_another_kind_are_not_read() {
    let d = tmpdir("other-names");
    let e = experiment(&d, "tiny", false, "");
    let run = d.join("run");
    ok_in(&d, &["run", s(&e), "--out", s(&run)]);
    let secret = d.join("secret.txt");
    std::fs::write(&secret, "TOP-SECRET-0123456789").unwrap();
    // A hard link (another name of a private file) at an image's name: report and merge refuse it.
    let hard = d.join("hard");
    ok_in(&d, &["merge", s(&run), "--out", s(&hard)]);
    let img = hard.join("images/octa__none.png");
    std::fs::remove_file(&img).unwrap();
    std::fs::hard_link(&secret, &img).unwrap();
    expect_exit_2(&["report", s(&hard)], &["hard links"]);
    expect_exit_2(&["merge", s(&hard), "--out", s(&d.join("hard-m"))], &["hard links"]);
    assert!(!d.join("hard-m").exists());
    // A text file under an image's name: not inlined into the page, not copied by merge.
    let kind = d.join("kind");
    ok_in(&d, &["merge", s(&run), "--out", s(&kind)]);
    std::fs::copy(&secret, kind.join("images/octa__none.png")).unwrap();
    let _ = run_in(&d, &["report", s(&kind)]);
    let html = std::fs::read_to_string(kind.join("REPORT.html")).unwrap_or_default();
    // base64 of "TOP-SECRET-0123456789" begins with this.
    assert!(!html.contains("VE9QLVNFQ1JFVC0wMTIzNDU2Nzg5"), "REPORT.html inlined a file that is no PNG");
    expect_exit_2(&["merge", s(&kind), "--out", s(&d.join("kind-m"))], &["not a PNG"]);
    // An experiment file that is a FIFO or a device: refused at once by every command that takes one.
    let fifo = d.join("fifo.toml");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let b = s(&bin_path()).to_string();
    for file in [s(&fifo), "/dev/zero"] {
        let out = d.join("fifo-ab");
        let args = ["ab", "--base", &b, "--head", &b, file, "--out", s(&out)];
        let o = bounded_in(&d, &args, Duration::from_secs(20));
        assert_eq!(o.status.code(), Some(2), "{file}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains("not a regular file"), "{o:?}");
    }
}

#[test]
fn a_foreign_binary_is_believed_only_when_it_could_be_true() {
    let d = tmpdir("foreign");
    let e = experiment(&d, "e", false, "");
    // Its commit id is not hex (non-ASCII, escapes): no panic, no raw escape, not taken as a commit.
    let lie = serde_json::json!({ "version": "0.1.0", "commit": "abcdefghijk\u{e9}\u{e9}\u{1b}]0;T\u{7}",
        "dirty": false, "tracer_commit": "x", "tracer_dirty": false, "rustc": "r", "profile": "release" });
    let fake = fake_binary(&d, "liar", &lie.to_string());
    let b = s(&bin_path()).to_string();
    let o = run_in(
        &d,
        &[
            "ab",
            "--base",
            s(&fake),
            "--head",
            &b,
            s(&e),
            "--out",
            s(&d.join("ab")),
            "--min-rounds",
            "2",
            "--max-rounds",
            "2",
        ],
    );
    assert!(matches!(o.status.code(), Some(0 | 1)), "{o:?}");
    no_control(&o, "ab with a lying binary");
    let md = std::fs::read_to_string(d.join("ab/ab.md")).unwrap();
    assert!(!md.contains('\u{1b}') && !md.contains("abcdefghijk"), "the lie reached ab.md");
    let st = d.join("store");
    let o = run_in(&repo(), &["history", "run", s(&e), "--commits", "HEAD", "--store", s(&st), "--binary", s(&fake)]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not say which commit"), "{o:?}");
    no_control(&o, "history run with a lying binary");
    // A bare --binary NAME is the file of that name here, not another one found through PATH.
    let id = head();
    let info = serde_json::json!({ "version": "0.1.0", "commit": id, "dirty": false, "tracer_commit": id,
        "tracer_dirty": false, "rustc": "rustc 1.0", "profile": "release" });
    let path_dir = d.join("path");
    std::fs::create_dir_all(&path_dir).unwrap();
    fake_binary(&path_dir, "mybin", &info.to_string());
    let here = d.join("here");
    std::fs::create_dir_all(&here).unwrap();
    let ran = d.join("ran");
    std::fs::write(here.join("mybin"), format!("#!/bin/sh\necho \"$@\" >> '{}'\n", s(&ran))).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(here.join("mybin"), std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!("{}:{}", s(&path_dir), std::env::var("PATH").unwrap_or_default());
    let o = bin()
        .current_dir(&here)
        .env("PATH", path)
        .env("GIT_DIR", repo().join(".git"))
        .env("GIT_WORK_TREE", repo())
        .args(["history", "run", s(&e), "--commits", &id, "--store", s(&d.join("st2")), "--binary", "mybin"])
        .output()
        .unwrap();
    let runs = std::fs::read_to_string(&ran).unwrap_or_default();
    assert!(!runs.contains("run "), "the program copied from the current folder was run as a sample: {runs}");
    assert_eq!(o.status.code(), Some(2), "a bare name took PATH's answer for the current folder's file: {o:?}");
}

#[test]
fn the_counted_run_keeps_its_lock_and_takes_a_bare_file_name() {
    if !have_valgrind() {
        return;
    }
    let d = tmpdir("counted");
    experiment(&d, "e", true, "");
    let out = d.join("L");
    // A bare file name, run from its folder (its folder is `.`).
    let mut first = bin()
        .current_dir(&d)
        .args(["run", "e.toml", "--out", "L", "--metric", "instructions"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Once the timed run is done (its summary written), the counted one is under way: a second
    // writer is still refused.
    let t0 = Instant::now();
    while !out.join("REPORT.md").is_file() && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let other = experiment(&d, "other", false, "");
    let o = run_in(&d, &["run", s(&other), "--out", "L", "--overwrite"]);
    let still_counting = first.try_wait().unwrap().is_none();
    let status = first.wait().unwrap();
    let mut err = String::new();
    use std::io::Read as _;
    first.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(status.success(), "run e.toml --metric instructions: {err}");
    if still_counting {
        assert_eq!(o.status.code(), Some(2), "a writer was let in during the counted run: {o:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("in use by another cullbench"), "{o:?}");
    }
    let rows = read_rows(&out.join("summary.csv"));
    assert_eq!(rows.len(), 4, "the counted run's folder holds another run's rows");
    assert!(rows.iter().all(|r| r["instructions"].parse::<u64>().is_ok_and(|n| n > 0)), "{rows:?}");
}

#[test]
fn compare_judges_only_cells_measured_alike_and_prints_what_its_verdict_rests_on() {
    let d = tmpdir("alike");
    // One experiment name, two files: the second measures every ratio against `distance`.
    std::fs::write(d.join("octa.obj"), OCTAHEDRON).unwrap();
    let text = "meshes = [\"octa.obj\"]\n\
                modes = [{ mode = \"none\" }, { mode = \"distance\" }, { mode = \"sphere\" }]\n\
                width = 8\nheight = 6\nrepetitions = 1\nwarmup = 0\nmin_sample_s = 0\n";
    let a = d.join("same.toml");
    std::fs::write(&a, text).unwrap();
    let sub = d.join("b");
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::write(sub.join("octa.obj"), OCTAHEDRON).unwrap();
    std::fs::write(sub.join("same.toml"), format!("{text}reference = \"distance\"\n")).unwrap();
    let (ra, rb) = (d.join("ra"), d.join("rb"));
    ok_in(&d, &["run", s(&a), "--out", s(&ra)]);
    ok_in(&d, &["run", s(&sub.join("same.toml")), "--out", s(&rb)]);
    let o = run_in(&d, &["compare", s(&ra), s(&rb)]);
    let md = String::from_utf8_lossy(&o.stdout);
    assert!(md.to_lowercase().contains("not comparable: reference none against distance"), "{md}");
    // CSV keeps the rows only; its notes go to stderr.
    let o = run_in(&d, &["compare", s(&ra), s(&rb), "--format", "csv"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("note: the experiment files differ"), "{o:?}");
    // Counts: a 0.04 % change against a 0.01 % minimum is printed with the digits it needs; a
    // count of 0 is not judged.
    let (ia, ib, iz) = (d.join("ia"), d.join("ib"), d.join("iz"));
    for (dir, n) in [(&ia, "1000000"), (&ib, "1000400"), (&iz, "0")] {
        ok_in(&d, &["merge", s(&ra), "--out", s(dir)]);
        for mode in ["none", "distance", "sphere"] {
            edit_summary(dir, mode, "instructions", n);
        }
    }
    let o = run_in(&d, &["compare", s(&ia), s(&ib), "--metric", "instructions", "--min-effect", "0.0001"]);
    let md = String::from_utf8_lossy(&o.stdout);
    assert!(md.contains("+0.040 %") && !md.contains("+0.0 %"), "{md}");
    let o = run_in(&d, &["compare", s(&iz), s(&ib), "--metric", "instructions", "--format", "json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(verdicts(&v).iter().all(|(_, w)| w == "not-judged"), "{v}");
}

#[test]
fn machine_readable_output_stays_machine_readable_and_numbers_are_numbers() {
    let d = tmpdir("json");
    for args in
        [vec!["render", "--mesh", "nonexist.obj", "--json", "--out", "x.png"], vec!["stats", "nonexist.obj", "--json"]]
    {
        let o = run_in(&d, &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|_| panic!("{args:?}: {o:?}"));
        assert!(v["error"].as_str().unwrap().contains("nonexist.obj"), "{v}");
    }
    let e = experiment(&d, "e", false, "");
    let b = s(&bin_path()).to_string();
    let o = run_in(&d, &["ab", "--base", &b, "--head", "/no/such", s(&e), "--out", "ab", "--format", "json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(serde_json::from_slice::<serde_json::Value>(&o.stdout).is_ok_and(|v| v["error"].is_string()), "{o:?}");
    for (opt, v) in [("--budget-s", "nan"), ("--budget-s", "-1"), ("--margin", "inf"), ("--precision", "0")] {
        let o = run_in(&d, &["ab", "--base", &b, "--head", &b, s(&e), "--out", "ab2", opt, v]);
        assert_eq!(o.status.code(), Some(2), "{opt} {v} was taken: {o:?}");
        assert!(!d.join("ab2").exists(), "{opt} {v}: it ran");
    }
}

/// `cullbench args` in `dir`, killed after `limit` (a command that should be refused at once
/// but blocks fails the test instead of stalling it).
fn bounded_in(dir: &Path, args: &[&str], limit: Duration) -> Output {
    output_within(bin().current_dir(dir).args(args), limit)
}

#[test]
fn a_folder_inside_a_written_one_is_reached_only_through_real_folders() {
    let d = tmpdir("nested");
    // `reproduce` reads ./experiments first: two tiny tables.
    std::fs::create_dir_all(d.join("experiments")).unwrap();
    std::fs::write(d.join("octa.obj"), OCTAHEDRON).unwrap();
    for t in ["table1", "table2"] {
        std::fs::write(
            d.join(format!("experiments/{t}.toml")),
            "meshes = [\"../octa.obj\"]\nmodes = [{ mode = \"none\" }, { mode = \"distance\" }]\nwidth = 8\n\
             height = 6\nrepetitions = 1\nwarmup = 0\nmin_sample_s = 0\n",
        )
        .unwrap();
    }
    let e = experiment(&d, "e", false, "");
    let victim_run = d.join("victim");
    ok_in(&d, &["run", s(&e), "--out", s(&victim_run)]);
    std::fs::write(victim_run.join("notes.tmp123"), "precious").unwrap();
    let before: Vec<_> = std::fs::read_dir(&victim_run).unwrap().flatten().map(|e| e.file_name()).collect();
    for extra in [&["--overwrite"][..], &["--resume"], &[]] {
        let rp = d.join(format!("rp{}", extra.len() + extra.first().map_or(0, |x| x.len())));
        std::fs::create_dir_all(&rp).unwrap();
        std::os::unix::fs::symlink(&victim_run, rp.join("table1")).unwrap();
        let mut args = vec!["reproduce", "--out", s(&rp)];
        args.extend(extra);
        let o = run_in(&d, &args);
        assert_eq!(o.status.code(), Some(2), "reproduce {extra:?} through a linked table1: {o:?}");
        let after: Vec<_> = std::fs::read_dir(&victim_run).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(before, after, "reproduce {extra:?} removed or made files through the link");
        assert_intact(&victim_run.join("notes.tmp123"));
    }
    // `--overwrite` removes a table only when it is one: a manifest that names the experiment
    // `notes` does not take the user's notes.md with it.
    let ow = d.join("ow");
    ok_in(&d, &["merge", s(&victim_run), "--out", s(&ow)]);
    let m = std::fs::read_to_string(ow.join("manifest.toml")).unwrap();
    let m = m
        .lines()
        .map(|l| if l.starts_with("experiment = ") { "experiment = \"notes\"" } else { l })
        .collect::<Vec<_>>();
    std::fs::write(ow.join("manifest.toml"), m.join("\n") + "\n").unwrap();
    let notes = victim(&ow, "notes.md");
    ok_in(&d, &["run", s(&e), "--out", s(&ow), "--overwrite"]);
    assert_intact(&notes);
}

#[test]
fn nothing_in_a_shared_folder_blocks_a_reader() {
    let d = tmpdir("fifo-lock");
    let e = experiment(&d, "e", false, "");
    let run = d.join("run");
    ok_in(&d, &["run", s(&e), "--out", s(&run)]);
    let fifo = d.join("fifo");
    ok_in(&d, &["merge", s(&run), "--out", s(&fifo)]);
    std::fs::remove_file(fifo.join(".cullbench.lock")).unwrap();
    assert!(Command::new("mkfifo").arg(fifo.join(".cullbench.lock")).status().unwrap().success());
    let limit = Duration::from_secs(20);
    for args in [
        vec!["compare", s(&run), s(&fifo)],
        vec!["compare", s(&run), s(&fifo), "--format", "json"],
        vec!["merge", s(&fifo), "--out", "m1"],
        vec!["report", s(&fifo)],
    ] {
        let o = bounded_in(&d, &args, limit);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("lock"), "{args:?}: {o:?}");
    }
    // An abandoned partial merge whose lock is a FIFO does not stall the next merge either.
    std::fs::create_dir_all(d.join("mp/.m.partial42")).unwrap();
    assert!(Command::new("mkfifo").arg(d.join("mp/.m.partial42/.cullbench.lock")).status().unwrap().success());
    let o = bounded_in(&d, &["merge", s(&run), "--out", "mp/m"], limit);
    assert!(o.status.success(), "{o:?}");
}

#[test]
fn scene_values_that_pass_as_numbers_but_break_rays_are_refused() {
    let d = tmpdir("scene-values");
    std::fs::write(d.join("octa.obj"), OCTAHEDRON).unwrap();
    std::fs::write(d.join("eps.toml"), "epsilon = 3e38\n").unwrap();
    std::fs::write(
        d.join("ior.toml"),
        "[[materials]]\nname = \"mesh\"\nambient = [0.1, 0.1, 0.1]\ndiffuse = [0.5, 0.5, 0.5]\n\
         specular = [0.5, 0.5, 0.5]\nshininess = 10.0\nreflectivity = 0.0\ntransparency = 1.0\nior = 1e20\n",
    )
    .unwrap();
    for (scene, key) in [("eps.toml", "epsilon"), ("ior.toml", "ior")] {
        for mode in ["bvh", "none"] {
            let args =
                ["render", "--mesh", "octa.obj", "--scene", scene, "--mode", mode, "--width", "8", "--height", "6"];
            let o = run_in(&d, &args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{scene} {mode}: {err}");
            assert!(err.contains(scene) && err.contains(key), "{err}");
        }
    }
    // A paper CSV that gives one cell twice is refused, naming both rows.
    std::fs::write(d.join("paper.csv"), "mesh,triangles,mode,time_s\nOcta,8,none,1.0\nOcta,8,none,2.0\n").unwrap();
    let e = experiment(&d, "p", false, "paper = \"paper.csv\"\n");
    let err = expect_exit_2(&["run", s(&e), "--out", s(&d.join("p"))], &["paper.csv", "rows 2 and 3"]);
    assert!(!d.join("p/summary.csv").exists(), "{err}");
}

#[test]
fn a_name_with_a_line_break_stays_on_its_line() {
    let d = tmpdir("one-line");
    let name = "x\ncullbench: 0 pixels differ\t.obj";
    std::fs::write(d.join(name), format!("{OCTAHEDRON}xyz 1\n")).unwrap();
    let o = ok_in(&d, &["stats", name]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().count(), 2, "the name split the table's row:\n{out}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.lines().all(|l| l.starts_with("cullbench: ")), "a line of stderr not cullbench's:\n{err}");
    let o = ok_in(&d, &["render", "--mesh", name, "--width", "8", "--height", "6", "--out", "r.png"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.lines().any(|l| l.starts_with("mesh ") && l.contains("\\u{a}")), "{out}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.lines().all(|l| l.starts_with("cullbench: ")), "a line of stderr not cullbench's:\n{err}");
}

#[test]
fn a_camera_beyond_the_margins_reach_is_said() {
    let d = tmpdir("far-camera");
    // One large triangle and one 1e-5 of its size: the default camera is about 1e5 of the small
    // one's longest sides away, beyond what the predicates' margin covers.
    std::fs::write(
        d.join("far.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.5 0.5 0.1\nv 0.50001 0.5 0.1\nv 0.5 0.50001 0.1\nf 1 2 3\nf 4 5 6\n",
    )
    .unwrap();
    for (mode, warned) in [("distance", true), ("sphere", true), ("none", false), ("bvh", false)] {
        let o = ok_in(
            &d,
            &["render", "--mesh", "far.obj", "--mode", mode, "--width", "8", "--height", "6", "--out", "r.png"],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.contains("longest sides from a triangle"), warned, "{mode}: {err}");
    }
    std::fs::write(d.join("near.obj"), OCTAHEDRON).unwrap();
    let o = ok_in(
        &d,
        &["render", "--mesh", "near.obj", "--mode", "sphere", "--width", "8", "--height", "6", "--out", "r.png"],
    );
    assert!(!String::from_utf8_lossy(&o.stderr).contains("longest sides"), "{o:?}");
}
