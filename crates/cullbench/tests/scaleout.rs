//! Scale-out on real engines (issue 14): `run --shards N --engine E` hands one shard per task to
//! this machine, GNU parallel or a Slurm job array, then merges; the gathered run must equal a
//! one-machine run in counters and images. GNU parallel needs `parallel` (Debian package) and
//! Slurm a running cluster (`scripts/slurm-local.sh start`); without them these two tests say so
//! and pass, unless CULLBENCH_REQUIRE_SCALEOUT=1 (CI sets it), where a missing engine fails.

mod common;
use common::{bin, read_rows, repo, tmpdir};
use cullbench::results::rows::COUNTER_NAMES;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Besides the counters, the columns that must not depend on where a shard ran.
const EXACT: &[&str] = &["pixels_differing", "hit_id_mismatches"];

fn experiment(dir: &Path) -> PathBuf {
    let m = repo().join("meshes");
    let text = format!(
        "meshes = [\"{}\", \"{}\", \"{}\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\n\
         width = 24\nheight = 18\nrepetitions = 1\nwarmup = 0\n",
        m.join("dolphin.obj").display(),
        m.join("apel.obj").display(),
        m.join("teapot.obj").display()
    );
    let p = dir.join("three.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}:\n{}", String::from_utf8_lossy(&o.stderr));
}

fn assert_same(one: &Path, gathered: &Path) {
    let (a, b) = (read_rows(&one.join("summary.csv")), read_rows(&gathered.join("summary.csv")));
    assert_eq!(a.len(), b.len());
    for r in &a {
        let s = b.iter().find(|s| s["mesh"] == r["mesh"] && s["mode"] == r["mode"]).expect("the cell was gathered");
        for k in COUNTER_NAMES.iter().chain(EXACT) {
            assert_eq!(r[*k], s[*k], "{} {} {k}", r["mesh"], r["mode"]);
        }
        let (ia, ib) = (image::open(one.join(&r["image"])).unwrap(), image::open(gathered.join(&s["image"])).unwrap());
        assert_eq!(ia.to_rgb8().as_raw(), ib.to_rgb8().as_raw(), "{} {} image", r["mesh"], r["mode"]);
    }
    assert!(!gathered.with_file_name(format!("{}.shards", gathered.file_name().unwrap().to_string_lossy())).exists());
}

fn required() -> bool {
    std::env::var("CULLBENCH_REQUIRE_SCALEOUT").is_ok_and(|v| v == "1")
}

fn check(engine: &str, available: bool, name: &str) {
    if !available {
        assert!(!required(), "engine {engine} is not available, and CULLBENCH_REQUIRE_SCALEOUT=1");
        eprintln!("skipped: engine {engine} is not available on this machine (see the file's comment)");
        return;
    }
    let d = tmpdir(name);
    let exp = experiment(&d);
    let e = exp.to_str().unwrap();
    // The output's name holds what a shell or an engine would act on (issue 29): a `;` command,
    // `$(...)`, a space, quotes, a backtick, a `%` (Slurm's patterns) and a literal `{i}` (the
    // task index of the engine's old command template). All of it is only a name.
    let (one, gathered) = (d.join("one"), d.join("out E;touch PWNED;{i} $(touch PWNED2) `touch PWNED3` 'q\" %a%j"));
    run(&["run", e, "--out", one.to_str().unwrap()]);
    run(&["run", e, "--out", gathered.to_str().unwrap(), "--shards", "3", "--engine", engine, "--jobs", "2"]);
    assert_same(&one, &gathered);
    let pwned: Vec<_> = walk(&d)
        .into_iter()
        .chain(walk(&std::env::current_dir().unwrap()))
        .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("PWNED")))
        .collect();
    assert!(pwned.is_empty(), "a name ran as a command: {pwned:?}");
}

/// Every path below `dir` (not following links).
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            if e.file_type().is_ok_and(|t| t.is_dir()) && !e.file_name().to_string_lossy().starts_with("target") {
                stack.push(e.path());
            }
            out.push(e.path());
        }
    }
    out
}

#[test]
fn local_engine_gathers_what_one_run_makes() {
    check("local", true, "local");
}

#[test]
fn gnu_parallel_gathers_what_one_run_makes() {
    let ok = Command::new("parallel").arg("--version").output().is_ok_and(|o| o.status.success());
    check("parallel", ok, "parallel");
}

#[test]
fn slurm_job_array_gathers_what_one_run_makes() {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).lines().any(|l| matches!(l.trim(), "idle" | "mixed")));
    check("slurm", up, "slurm");
}

#[test]
fn a_failing_shard_is_an_error_that_names_it_and_keeps_the_others() {
    let d = tmpdir("failing");
    let exp = d.join("bad.toml");
    let m = repo().join("meshes");
    // The second mesh is missing.
    std::fs::write(
        &exp,
        format!(
            "meshes = [\"{}\", \"{}\"]\nmodes = [{{ mode = \"none\" }}]\nwidth = 8\nheight = 6\nrepetitions = \
             1\nwarmup = 0\n",
            m.join("dolphin.obj").display(),
            d.join("gone.obj").display()
        ),
    )
    .unwrap();
    let out = d.join("out");
    let o =
        bin().args(["run", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--shards", "2"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    // Exit 2 naming the mesh, whether the experiment's check or the failing shard's log says it.
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("gone.obj"), "{err}");
    assert!(!out.exists());
}
