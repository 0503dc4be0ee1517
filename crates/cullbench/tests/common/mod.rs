//! Helpers shared by the CLI's integration tests (each test file is its own crate and uses only
//! some of them).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The `cullbench` binary under test: the one cargo built for these tests, or the one
/// `CULLBENCH_TEST_BIN` names (an older commit's build, to show that a test fails on it).
pub fn bin_path() -> PathBuf {
    std::env::var_os("CULLBENCH_TEST_BIN").map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_cullbench")), PathBuf::from)
}

/// A command of [`bin_path`].
pub fn bin() -> Command {
    Command::new(bin_path())
}

/// The workspace root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// A fresh, empty temporary folder for one test, named after the test file (this crate) and
/// `name` (tests run in parallel, so no two may share a folder).
pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cullbench-{}-{}-{name}", env!("CARGO_CRATE_NAME"), std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cullbench args` and asserts that it fails as bad input does: exit 2, a message on stderr
/// that says each of `words`, no panic, no JSON on stdout. Returns the message.
pub fn expect_exit_2(args: &[&str], words: &[&str]) -> String {
    let o = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?} should exit 2:\n{err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: the message should say {w:?}:\n{err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!String::from_utf8_lossy(&o.stdout).contains('{'), "{args:?}: JSON on stdout despite the error");
    err
}

/// Rewrites one cell's column in a summary.csv.
pub fn edit_summary(dir: &Path, mode: &str, column: &str, value: &str) {
    let p = dir.join("summary.csv");
    let mut r = csv::Reader::from_path(&p).unwrap();
    let headers = r.headers().unwrap().clone();
    let col = headers.iter().position(|h| h == column).unwrap();
    let mode_col = headers.iter().position(|h| h == "mode").unwrap();
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&headers).unwrap();
    for rec in r.records() {
        let rec = rec.unwrap();
        let mut v: Vec<String> = rec.iter().map(str::to_string).collect();
        if v[mode_col] == mode {
            v[col] = value.to_string();
        }
        w.write_record(&v).unwrap();
    }
    std::fs::write(&p, w.into_inner().unwrap()).unwrap();
}

/// A CSV file (summary.csv, raw.csv) as rows of column name -> value.
pub fn read_rows(p: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    r.deserialize().map(|x| x.unwrap()).collect()
}

/// The page in a real browser (scripts/browser-check.sh, headless chromium), when chromium is
/// installed; required when CULLBENCH_REQUIRE_BROWSER=1 (CI). The screenshot is kept in
/// CULLBENCH_ARTIFACTS (CI) or the temp folder.
pub fn browser_check(page: &Path, name: &str) {
    let has = Command::new("sh")
        .args(["-c", "command -v chromium || command -v chromium-browser"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has {
        let required = std::env::var("CULLBENCH_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
        assert!(!required, "no chromium, and CULLBENCH_REQUIRE_BROWSER=1");
        eprintln!("skipped the browser check: no chromium");
        return;
    }
    let dir = std::env::var("CULLBENCH_ARTIFACTS").map(PathBuf::from).unwrap_or_else(|_| std::env::temp_dir());
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join(format!("{name}.png"));
    let o = Command::new(repo().join("scripts/browser-check.sh")).arg(page).arg(&shot).output().unwrap();
    assert!(
        o.status.success(),
        "browser check failed:\n{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(std::fs::metadata(&shot).unwrap().len() > 1000);
}

/// A build record as a store holds it, sealed with this machine's key (what `history` builds
/// write), from its JSON.
pub fn sealed_record(json: serde_json::Value) -> String {
    let mut r: cullbench::history::store::BuildRecord = serde_json::from_value(json).unwrap();
    r.seal = cullbench::history::store::seal(&r);
    serde_json::to_string(&r).unwrap()
}

/// Held by a test that judges times for its whole body: the tests of one test binary run in
/// parallel, and a run beside another test's renders reads its rounds as busy (another
/// process's load, `run::yardstick::LoadMeter`) and rightly calls them inconclusive. Test
/// binaries themselves run one after another.
#[allow(dead_code)]
pub fn timing_lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// Multiplies the raw samples (`raw.csv`) of the modes `pick` chooses by `factor`: a
/// constant-factor slowdown of those cells. The yardstick is never scaled (the machine did not
/// change).
#[allow(dead_code)]
pub fn scale_raw(dir: &Path, pick: &dyn Fn(&str) -> bool, factor: f64) {
    let p = dir.join("raw.csv");
    let mut r = csv::Reader::from_path(&p).unwrap();
    let h = r.headers().unwrap().clone();
    let (mc, tc) = (h.iter().position(|c| c == "mode").unwrap(), h.iter().position(|c| c == "time_s").unwrap());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&h).unwrap();
    for rec in r.records() {
        let mut v: Vec<String> = rec.unwrap().iter().map(str::to_string).collect();
        if v[mc] != "yardstick" && pick(&v[mc]) {
            v[tc] = (v[tc].parse::<f64>().unwrap() * factor).to_string();
        }
        w.write_record(&v).unwrap();
    }
    std::fs::write(&p, w.into_inner().unwrap()).unwrap();
}

/// A copy of run folder `a` as `d/name` (`cullbench merge`) with [`scale_raw`] applied.
#[allow(dead_code)]
pub fn slowed_copy(d: &Path, a: &Path, name: &str, pick: &dyn Fn(&str) -> bool, factor: f64) -> PathBuf {
    let out = d.join(name);
    assert!(bin().arg("merge").arg(a).arg("--out").arg(&out).status().unwrap().success());
    scale_raw(&out, pick, factor);
    out
}

/// `(mode, verdict)` of every cell of a `compare` or `ab` JSON report.
#[allow(dead_code)]
pub fn verdicts(v: &serde_json::Value) -> Vec<(String, String)> {
    v["cells"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["mode"].as_str().unwrap().to_string(), c["verdict"].as_str().unwrap().to_string()))
        .collect()
}

/// Whether Valgrind can run here; without it a test that needs it is skipped (returns false),
/// unless CULLBENCH_REQUIRE_VALGRIND is set (CI), which makes its absence a failure.
#[allow(dead_code)]
pub fn have_valgrind() -> bool {
    let have = std::process::Command::new("valgrind").arg("--version").output().is_ok_and(|o| o.status.success());
    if !have {
        assert!(std::env::var_os("CULLBENCH_REQUIRE_VALGRIND").is_none(), "valgrind is required and missing");
        eprintln!("valgrind is not installed: skipped (CI installs it and sets CULLBENCH_REQUIRE_VALGRIND)");
    }
    have
}

/// The output of `cmd` (its stdout and stderr piped), killing it after `limit`: a command that
/// hangs fails the test instead of stalling it.
#[allow(dead_code)]
pub fn output_within(cmd: &mut Command, limit: std::time::Duration) -> std::process::Output {
    use std::process::Stdio;
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} did not finish within {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// `cullbench args` killed after `limit` ([`output_within`]).
#[allow(dead_code)]
pub fn bounded(args: &[&str], limit: std::time::Duration) -> std::process::Output {
    output_within(bin().args(args), limit)
}
