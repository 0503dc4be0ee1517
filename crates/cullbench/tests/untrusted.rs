//! Untrusted input (issue 29): nothing a file, a name, a commit or a path holds may run, leak or
//! overwrite. One test per class of fault; each input is an example of its class, the fix is for
//! the class. (Shell and engine injection through names: tests/scaleout.rs runs every engine on
//! an output folder whose name holds `;`, `$(...)`, quotes, `%a` and `{i}`.)
//!
//! `CULLBENCH_TEST_BIN=path` runs these against another build (an older commit's), to show which
//! classes it gets wrong.

mod common;
use common::*;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const OCTAHEDRON: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n\
                          f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

/// What a hostile colleague writes into every string a run folder, a store or a file holds:
/// markup for Markdown and HTML, a script address, emphasis, a table pipe, terminal escapes.
const PAYLOAD: &str = "<script>document.title='PWNED'</script><img src=x onerror=alert(1)> \
                       [click](javascript:alert(2)) *em* _u_ | `tick` &lt;b&gt; \u{1b}]0;PWNED\u{7}\u{1b}[2J";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(args: &[&str]) -> Output {
    let o = bin().args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// [`expect_exit_2`], killed after `limit` (a command that should be refused at once but runs
/// instead fails the test without stalling it).
fn refused_within(args: &[&str], words: &[&str], limit: Duration) -> String {
    let o = bounded(args, limit);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?} should exit 2:\n{err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: the message should say {w:?}:\n{err}");
    }
    err
}

/// A child killed when dropped: a failing assertion leaves nothing running.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Kills every process whose command line contains `needle` (what a failed test left running).
fn kill_all(needle: &str) {
    for (pid, _) in processes(needle) {
        let _ = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
    }
}

/// A tiny experiment `d/NAME.toml` over the octahedron (modes none and distance), with `extra`
/// keys appended.
fn experiment(d: &Path, name: &str, extra: &str) -> PathBuf {
    std::fs::write(d.join("octa.obj"), OCTAHEDRON).unwrap();
    let p = d.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        format!(
            "meshes = [\"octa.obj\"]\nmodes = [{{ mode = \"none\" }}, {{ mode = \"distance\" }}]\nwidth = 16\n\
             height = 12\nrepetitions = 2\nwarmup = 0\n{extra}"
        ),
    )
    .unwrap();
    p
}

/// A finished run of the tiny experiment in `d/out`.
fn tiny_run(d: &Path, out: &str) -> PathBuf {
    let exp = experiment(d, "tiny", "");
    let dir = d.join(out);
    ok(&["run", s(&exp), "--out", s(&dir)]);
    dir
}

/// Rewrites every value of `column` in a CSV of the folder.
fn set_column(dir: &Path, file: &str, column: &str, value: &str) {
    let p = dir.join(file);
    let mut r = csv::Reader::from_path(&p).unwrap();
    let headers = r.headers().unwrap().clone();
    let col = headers.iter().position(|h| h == column).unwrap_or_else(|| panic!("{file} has no {column}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&headers).unwrap();
    for rec in r.records() {
        let mut v: Vec<String> = rec.unwrap().iter().map(str::to_string).collect();
        v[col] = value.to_string();
        w.write_record(&v).unwrap();
    }
    std::fs::write(&p, w.into_inner().unwrap()).unwrap();
}

/// Every process whose command line contains `needle`, as (pid, command line).
fn processes(needle: &str) -> Vec<(u32, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        let cmd = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
        if cmd.contains(needle) && pid != std::process::id() {
            out.push((pid, cmd));
        }
    }
    out
}

/// Waits up to `limit` for `f` to hold.
fn eventually(limit: Duration, f: impl Fn() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    f()
}

fn fingerprint_toml(cpu: &str) -> String {
    let mut t = toml::Table::new();
    for k in ["cpu_model", "cpu_flags_sha", "microcode", "kernel", "rustc", "governor", "build"] {
        t.insert(k.into(), toml::Value::String(if k == "cpu_model" { cpu.into() } else { format!("{k}-x") }));
    }
    t.insert("cores".into(), toml::Value::Integer(2));
    toml::to_string(&t).unwrap()
}

/// A store by hand: one machine folder (fingerprint with `cpu`), one commit folder per
/// (folder name, record commit id, subject), each with a built record and, when `run` is given,
/// a stored run of experiment `tiny` copied from that folder.
fn store(d: &Path, cpu: &str, commits: &[(&str, &str, &str)], run: Option<&Path>) -> PathBuf {
    let root = d.join("store");
    let machine = root.join("m0");
    std::fs::create_dir_all(&machine).unwrap();
    std::fs::write(machine.join("fingerprint.toml"), fingerprint_toml(cpu)).unwrap();
    for (folder, id, subject) in commits {
        let c = machine.join(folder);
        std::fs::create_dir_all(&c).unwrap();
        let rec = serde_json::json!({
            "commit": { "id": id, "subject": subject, "date": "2026-12-20T00:00:00Z" }, "status": "built",
            "proof": "embedded", "build_info": null, "binary_sha256": "", "seconds": 1.0, "message": subject,
        });
        std::fs::write(c.join("build.json"), rec.to_string()).unwrap();
        if let Some(src) = run {
            let run = serde_json::json!({
                "commit": id, "experiment": "tiny", "experiment_sha256": "", "binary_sha256": "", "status": "ok",
                "exit_code": 0, "seconds": 1.0, "started": "", "message": subject,
            });
            std::fs::write(c.join("tiny.json"), run.to_string()).unwrap();
            copy_dir(src, &c.join("tiny"));
        }
    }
    root
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let t = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), t).unwrap();
        }
    }
}

#[test]
fn git_takes_no_option_from_a_value_or_a_store() {
    let d = tmpdir("git");
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let smoke = repo().join("experiments/smoke.toml");
    let st = d.join("s");
    for commits in [format!("--output={}", s(&victim)), format!("HEAD~1..--output={}", s(&victim))] {
        let o = bin()
            .current_dir(repo())
            .args(["history", "run", s(&smoke), "--store", s(&st)])
            .arg(format!("--commits={commits}"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious", "{commits}: git wrote the file");
        assert_eq!(o.status.code(), Some(2), "{commits}: {err}");
        assert!(err.contains("may not start with `-`"), "{err}");
    }
    // A store's record whose commit id is an option, or not the commit of its folder: refused.
    let bad = format!("--output={}", s(&victim));
    let root = store(&d, "cpu", &[("f", &bad, "x")], None);
    let o = bin()
        .current_dir(repo())
        .args(["history", "report", "--store", s(&root), "--out", s(&d.join("site"))])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is not a commit id"), "{err}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    let d2 = tmpdir("git-folder");
    let root = store(&d2, "cpu", &[(&"a".repeat(40), &"b".repeat(40), "x")], None);
    let o = bin().args(["history", "report", "--store", s(&root), "--out", s(&d2.join("site"))]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("not of its folder"), "{o:?}");
}

#[test]
fn run_folders_and_stores_are_read_without_following_links() {
    let d = tmpdir("links");
    let a = tiny_run(&d, "a");
    let secret = d.join("private.key");
    std::fs::write(&secret, "SECRET-KEY-MATERIAL-0123456789").unwrap();
    let b64 = |bytes: &[u8]| {
        use std::fmt::Write as _;
        // The secret's base64 (of its first 24 bytes, a multiple of 3), as REPORT.html would inline it.
        const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in bytes[..24].chunks(3) {
            let n = (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
            for k in (0..4).rev() {
                let _ = write!(out, "{}", T[(n >> (6 * k) & 63) as usize] as char);
            }
        }
        out
    };
    let image = a.join("images/octa__none.png");
    std::fs::remove_file(&image).unwrap();
    std::os::unix::fs::symlink(&secret, &image).unwrap();
    let err = expect_exit_2(&["report", s(&a)], &["symbolic link"]);
    assert!(err.contains("octa__none.png"), "{err}");
    let html = std::fs::read_to_string(a.join("REPORT.html")).unwrap_or_default();
    assert!(!html.contains(&b64(b"SECRET-KEY-MATERIAL-0123456789")), "REPORT.html inlined the private file");
    let merged = d.join("merged");
    expect_exit_2(&["merge", s(&a), "--out", s(&merged)], &["symbolic link"]);
    assert!(!merged.exists(), "merge copied through a link");
    // A linked summary.csv is not read either.
    let b = tiny_run(&d, "b");
    std::fs::rename(b.join("summary.csv"), d.join("elsewhere.csv")).unwrap();
    std::os::unix::fs::symlink(d.join("elsewhere.csv"), b.join("summary.csv")).unwrap();
    expect_exit_2(&["report", s(&b)], &["symbolic link"]);
    // A linked images/ never receives the renders of a run (it wrote every one outside --out).
    let c = tiny_run(&d, "c");
    let outside = d.join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::remove_dir_all(c.join("images")).unwrap();
    std::os::unix::fs::symlink(&outside, c.join("images")).unwrap();
    let exp = d.join("tiny.toml");
    expect_exit_2(&["run", s(&exp), "--out", s(&c), "--overwrite"], &["images", "symbolic link"]);
    assert_eq!(std::fs::read_dir(&outside).unwrap().count(), 0, "a render was written through the link");
    // A store's linked commit folder is not read.
    let d2 = tmpdir("links-store");
    let real = d2.join("real");
    copy_dir(&tiny_run(&d2, "run"), &real.join("tiny"));
    let root = store(&d2, "cpu", &[("c".repeat(40).as_str(), "c".repeat(40).as_str(), "ok")], Some(&real.join("tiny")));
    let linked = root.join("m0").join("e".repeat(40));
    std::os::unix::fs::symlink(root.join("m0").join("c".repeat(40)), &linked).unwrap();
    let site = d2.join("site");
    ok(&["history", "report", "--store", s(&root), "--out", s(&site)]);
    let csv = std::fs::read_to_string(site.join("history.csv")).unwrap();
    assert!(!csv.contains(&"e".repeat(40)), "the linked commit folder was read:\n{csv}");
}

/// Every Markdown file of `dir` holds no live markup: no raw HTML but `<br>`, no link or image
/// to a script address, and `PAYLOAD`'s words come out as text.
fn assert_inert_markdown(path: &Path) {
    use pulldown_cmark::{Event, Options, Parser, Tag};
    let md = std::fs::read_to_string(path).unwrap();
    let mut text = String::new();
    for e in Parser::new_ext(&md, Options::ENABLE_TABLES | Options::ENABLE_STRIKETHROUGH) {
        match e {
            Event::Html(h) | Event::InlineHtml(h) => {
                assert!(h.trim() == "<br>", "{}: raw HTML {h:?}", path.display())
            }
            Event::Start(Tag::Link { dest_url, .. } | Tag::Image { dest_url, .. }) => {
                assert!(!dest_url.to_lowercase().contains("javascript"), "{}: {dest_url}", path.display())
            }
            Event::Text(t) | Event::Code(t) => text.push_str(&t),
            _ => {}
        }
    }
    assert!(!md.contains('\u{1b}') && !md.contains('\u{7}'), "{}: terminal escapes", path.display());
    if md.contains("PWNED") {
        assert!(
            text.contains("<script>document.title='PWNED'</script>"),
            "{}: the payload is not text",
            path.display()
        );
    }
}

/// An HTML page with no script but its own two and no handler attribute outside text.
fn assert_inert_html(page: &Path) {
    let html = std::fs::read_to_string(page).unwrap();
    assert_eq!(html.matches("<script").count(), 2, "{}: a script element was injected", page.display());
    // Inside every tag (text holds no `<`: it is escaped), no handler attribute and no value
    // that is a script address.
    for tag in html.split('<').skip(1).map(|t| t.split('>').next().unwrap_or("").to_lowercase()) {
        for (name, value) in attributes(&tag) {
            assert!(!name.starts_with("on"), "{}: a handler {name} in <{tag}>", page.display());
            assert!(!value.trim_start().starts_with("javascript:"), "{}: a script address in <{tag}>", page.display());
        }
    }
    assert!(!html.contains('\u{1b}'), "{}: a terminal escape", page.display());
}

/// The attributes of a tag's text (`img src="a" alt='b c'`), quoted values whole.
fn attributes(tag: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut chars = tag.chars().skip_while(|c| !c.is_whitespace()).peekable();
    loop {
        while chars.next_if(|c| c.is_whitespace() || *c == '/').is_some() {}
        let name: String = std::iter::from_fn(|| chars.next_if(|c| !c.is_whitespace() && *c != '=')).collect();
        if name.is_empty() {
            return out;
        }
        let mut value = String::new();
        if chars.next_if_eq(&'=').is_some() {
            match chars.next_if(|c| *c == '"' || *c == '\'') {
                Some(q) => {
                    value = std::iter::from_fn(|| chars.next_if(|c| *c != q)).collect();
                    chars.next();
                }
                None => value = std::iter::from_fn(|| chars.next_if(|c| !c.is_whitespace())).collect(),
            }
        }
        out.push((name, value));
    }
}

/// The payload in every string a run folder holds: the experiment's description, a paper CSV
/// mesh name (matched by triangle count), the output folder's name (a backtick), then the
/// summary's and the manifest's strings rewritten as a shared folder may have them.
fn hostile_run(d: &Path) -> PathBuf {
    let paper = d.join("paper.csv");
    std::fs::write(&paper, format!("mesh,triangles,mode,time_s\n\"{}\",8,none,1.0\n", PAYLOAD.replace('"', "'")))
        .unwrap();
    let desc =
        PAYLOAD.replace('\\', "\\\\").replace('"', "\\\"").replace('\u{1b}', "\\u001b").replace('\u{7}', "\\u0007");
    let exp = experiment(d, "tiny", &format!("description = \"{desc}\"\npaper = \"paper.csv\"\n"));
    let out = d.join("run `x` <b>");
    ok(&["run", s(&exp), "--out", s(&out)]);
    // The description and the paper's mesh name reach the report the run writes.
    let table = std::fs::read_to_string(out.join("tiny.md")).unwrap();
    assert!(table.matches("PWNED").count() >= 2, "{table}");
    assert_inert_markdown(&out.join("tiny.md"));
    assert_inert_markdown(&out.join("REPORT.md"));
    for col in ["mesh_spec", "warnings", "condition", "paper_mesh"] {
        set_column(&out, "summary.csv", col, PAYLOAD);
    }
    for file in ["summary.csv", "raw.csv"] {
        set_column(&out, file, "mesh", &format!("m{PAYLOAD}"));
    }
    let p = out.join("manifest.toml");
    let mut m: toml::Table = toml::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    fn poison(v: &mut toml::Value, key: &str) {
        match v {
            toml::Value::String(s) if !["experiment", "experiment_sha256"].contains(&key) => *s = PAYLOAD.into(),
            toml::Value::Table(t) => t.iter_mut().for_each(|(k, v)| poison(v, k)),
            toml::Value::Array(a) => a.iter_mut().for_each(|v| poison(v, key)),
            _ => {}
        }
    }
    m.iter_mut().for_each(|(k, v)| poison(v, k));
    std::fs::write(&p, toml::to_string(&m).unwrap()).unwrap();
    out
}

#[test]
fn reports_and_the_dashboard_hold_no_live_markup() {
    let d = tmpdir("markup");
    let out = hostile_run(&d);
    ok(&["report", s(&out)]);
    for f in ["REPORT.md", "tiny.md", "claims.md"] {
        assert_inert_markdown(&out.join(f));
    }
    assert!(
        std::fs::read_to_string(out.join("REPORT.md")).unwrap().contains("PWNED"),
        "the payload reached the report"
    );
    assert_inert_html(&out.join("REPORT.html"));
    browser_check(&out.join("REPORT.html"), "untrusted-report");
    // compare prints Markdown to a terminal: the same rules.
    let o = bin().args(["compare", s(&out), s(&out), "--no-timing"]).output().unwrap();
    let cmp = d.join("compare.md");
    std::fs::write(&cmp, &o.stdout).unwrap();
    assert_inert_markdown(&cmp);
    // The dashboard of a store whose every string holds the payload.
    let id = "a".repeat(40);
    let root = store(&d, PAYLOAD, &[(&id, &id, PAYLOAD)], Some(&out));
    let site = d.join("site");
    let o = ok(&["history", "report", "--store", s(&root), "--out", s(&site)]);
    let printed = [o.stdout, o.stderr].concat();
    assert!(!printed.contains(&0x1b) && !printed.contains(&0x07), "history report printed a terminal escape");
    assert_inert_html(&site.join("index.html"));
    // history.csv is for people (never read back): no control character of the store's text.
    let csv = std::fs::read_to_string(site.join("history.csv")).unwrap();
    assert!(!csv.contains('\u{1b}') && !csv.contains('\u{7}') && csv.contains("PWNED"), "history.csv: {csv}");
    browser_check(&site.join("index.html"), "untrusted-dashboard");
}

#[test]
fn the_page_self_check_fails_on_injected_markup() {
    // If a string ever got through unescaped, the policy blocks it and the self-check says so:
    // a page with a script, a handler and a script link injected must fail the browser check.
    let d = tmpdir("selfcheck");
    let out = tiny_run(&d, "run");
    ok(&["report", s(&out)]);
    let page = out.join("REPORT.html");
    let html = std::fs::read_to_string(&page).unwrap();
    let evil = html.replacen("<h2", "<script>window.x=1</script><img src=x onerror=\"window.y=1\"><h2", 1);
    std::fs::write(&page, evil).unwrap();
    let has = Command::new("sh").args(["-c", "command -v chromium"]).output().is_ok_and(|o| o.status.success());
    if !has {
        assert!(std::env::var("CULLBENCH_REQUIRE_BROWSER").is_err(), "no chromium, and CULLBENCH_REQUIRE_BROWSER=1");
        eprintln!("skipped: no chromium");
        return;
    }
    let shot = d.join("shot.png");
    let o = Command::new(repo().join("scripts/browser-check.sh")).arg(&page).arg(&shot).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the self-check passed a page with injected markup");
    assert!(err.contains("content security policy") || err.contains("script elements"), "{err}");
}

#[test]
fn a_run_folder_is_locked_while_it_is_written() {
    let d = tmpdir("lock");
    let exp = experiment(&d, "slow", "");
    let text = std::fs::read_to_string(&exp).unwrap();
    let m = repo().join("meshes/teapot.obj");
    let text = text.replace("\"octa.obj\"", &format!("\"{}\"", s(&m))).replace("width = 16", "width = 160");
    std::fs::write(&exp, text.replace("height = 12", "height = 120").replace("repetitions = 2", "repetitions = 200"))
        .unwrap();
    let out = d.join("out");
    let mut first = Killed(bin().args(["run", s(&exp), "--out", s(&out)]).stderr(Stdio::null()).spawn().unwrap());
    assert!(eventually(Duration::from_secs(30), || out.join("manifest.toml").is_file()), "the run did not start");
    let other = experiment(&d, "other", "");
    for args in [
        vec!["run", s(&exp), "--out", s(&out), "--resume"],
        vec!["run", s(&other), "--out", s(&out), "--overwrite"],
        vec!["report", s(&out)],
    ] {
        let err = refused_within(&args, &["in use by another cullbench"], Duration::from_secs(20));
        assert!(err.contains(&format!("pid {}", first.0.id())), "{err}");
    }
    let o = bin().args(["compare", s(&out), s(&out)]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("being written"), "{o:?}");
    // Killed, the run holds no lock; its folder is an unfinished run, which report refuses.
    first.0.kill().unwrap();
    first.0.wait().unwrap();
    let err = expect_exit_2(&["report", s(&out)], &["run --resume"]);
    assert!(err.contains("did not finish") || err.contains("holds no cells"), "{err}");
}

#[test]
fn children_end_with_their_parent() {
    let d = tmpdir("children");
    let m = repo().join("meshes");
    let exp = d.join("two.toml");
    std::fs::write(
        &exp,
        format!(
            "meshes = [\"{}\", \"{}\"]\nmodes = [{{ mode = \"none\" }}]\nwidth = 160\nheight = 120\n\
             repetitions = 500\nwarmup = 0\n",
            s(&m.join("teapot.obj")),
            s(&m.join("apel.obj"))
        ),
    )
    .unwrap();
    for (k, sig) in ["KILL", "TERM", "INT"].into_iter().enumerate() {
        let out = d.join(format!("out{k}"));
        let needle = format!("{}.shards", s(&out));
        let mut parent = bin()
            .args(["run", s(&exp), "--out", s(&out), "--shards", "2", "--engine", "local"])
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        assert!(eventually(Duration::from_secs(30), || !processes(&needle).is_empty()), "no shard started");
        Command::new("kill").arg(format!("-{sig}")).arg(parent.id().to_string()).status().unwrap();
        parent.wait().unwrap();
        let gone = eventually(Duration::from_secs(10), || processes(&needle).is_empty());
        let left = processes(&needle);
        kill_all(&needle);
        assert!(gone, "SIG{sig}: the shard outlived its parent: {left:?}");
    }
    // A killed merge's partial copy (its lock no longer held) goes at the next merge; one that a
    // live process holds stays.
    let a = tiny_run(&d, "a");
    let stale = d.join(".m.partial999999");
    let live = d.join(".m.partial999998");
    for p in [&stale, &live] {
        std::fs::create_dir_all(p.join("images")).unwrap();
        std::fs::write(p.join("images/x.png"), [0u8; 1000]).unwrap();
    }
    let held = cullbench::results::lock::lock_exclusive(&live).unwrap();
    ok(&["merge", s(&a), "--out", s(&d.join("m"))]);
    assert!(!stale.exists(), "the abandoned partial merge was left");
    assert!(live.exists(), "a partial merge in progress was removed");
    drop(held);
}

#[test]
fn an_interrupted_history_run_stops_its_build() {
    // A cargo that builds for ever (a script first on PATH): SIGINT to `history run` ends it.
    let d = tmpdir("history-int");
    let fake = d.join("fakebin");
    std::fs::create_dir_all(&fake).unwrap();
    let marker = format!("cullbench-fake-cargo-{}", std::process::id());
    let cargo = fake.join("cargo");
    std::fs::write(&cargo, format!("#!/bin/sh\nexec sh -c 'sleep 600' {marker}\n")).unwrap();
    Command::new("chmod").arg("+x").arg(&cargo).status().unwrap();
    let path = format!("{}:{}", s(&fake), std::env::var("PATH").unwrap_or_default());
    let smoke = repo().join("experiments/smoke.toml");
    // A clone sharing the repository's objects, so the worktree history makes is not the project's.
    let clone = d.join("clone");
    let cloned = Command::new("git").args(["clone", "-q", "--shared"]).arg(repo()).arg(&clone).status();
    if !cloned.is_ok_and(|s| s.success()) {
        eprintln!("skipped: {} is not a git checkout", repo().display());
        return;
    }
    let mut h = bin()
        .current_dir(&clone)
        .env("PATH", path)
        .args(["history", "run", s(&smoke), "--commits", "HEAD", "--store", s(&d.join("store"))])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    assert!(eventually(Duration::from_secs(30), || !processes(&marker).is_empty()), "the build did not start");
    Command::new("kill").args(["-INT", &h.id().to_string()]).status().unwrap();
    h.wait().unwrap();
    let gone = eventually(Duration::from_secs(10), || processes(&marker).is_empty());
    let left = processes(&marker);
    kill_all(&marker);
    assert!(gone, "cargo outlived history run: {left:?}");
}

/// The machine folder `history` opens in `store` (made by a first `history task` that fails for
/// want of a build record), and a plan of commit `id` with the smoke experiment.
fn machine_and_plan(d: &Path, store: &Path, id: &str) -> (PathBuf, PathBuf) {
    let smoke = repo().join("experiments/smoke.toml");
    let sha = {
        use sha2::Digest;
        let h = sha2::Sha256::digest(std::fs::read(&smoke).unwrap());
        h.iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    let plan = d.join("plan.json");
    let files = serde_json::json!([{ "path": smoke, "name": "smoke", "sha256": sha }]);
    std::fs::write(&plan, serde_json::json!({ "commits": [id], "experiments": files, "quick": true }).to_string())
        .unwrap();
    let _ = bin().args(["history", "task", "--store", s(store), "--plan", s(&plan), "--index", "0"]).output();
    let machine =
        std::fs::read_dir(store).unwrap().flatten().map(|e| e.path()).find(|p| p.join("fingerprint.toml").is_file());
    (machine.unwrap(), plan)
}

#[test]
fn history_follows_no_link_runs_no_foreign_binary_and_shares_no_store() {
    let d = tmpdir("history-store");
    let id = "f".repeat(40);
    let store = d.join("store");
    let (machine, plan) = machine_and_plan(&d, &store, &id);
    let task =
        || bin().args(["history", "task", "--store", s(&store), "--plan", s(&plan), "--index", "0"]).output().unwrap();
    // A binary planted in the store with a record that claims it was built: never run.
    let cdir = machine.join(&id);
    std::fs::create_dir_all(&cdir).unwrap();
    let marker = d.join("STORE-BINARY-RAN");
    std::fs::write(cdir.join("cullbench"), format!("#!/bin/sh\ntouch {}\n", s(&marker))).unwrap();
    Command::new("chmod").arg("+x").arg(cdir.join("cullbench")).status().unwrap();
    let sha = {
        use sha2::Digest;
        let h = sha2::Sha256::digest(std::fs::read(cdir.join("cullbench")).unwrap());
        h.iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    let rec = serde_json::json!({
        "commit": { "id": id, "subject": "s", "date": "2026-12-16T00:00:00Z" }, "status": "built",
        "proof": "embedded", "build_info": null, "binary_sha256": sha, "seconds": 1.0, "message": "",
    });
    std::fs::write(cdir.join("build.json"), rec.to_string()).unwrap();
    let o = task();
    assert!(!marker.exists(), "history ran a binary it did not build");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not made on this machine"), "{o:?}");
    // A commit folder linked elsewhere: nothing written, run or removed there.
    std::fs::remove_dir_all(&cdir).unwrap();
    let victim = d.join("victim");
    std::fs::create_dir_all(victim.join("smoke")).unwrap();
    std::fs::write(victim.join("smoke/precious.txt"), "precious").unwrap();
    std::os::unix::fs::symlink(&victim, &cdir).unwrap();
    let o = task();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("symbolic link"), "{o:?}");
    assert_eq!(std::fs::read_to_string(victim.join("smoke/precious.txt")).unwrap(), "precious");
    assert_eq!(std::fs::read_dir(&victim).unwrap().count(), 1, "history wrote into the linked folder");
    // A linked .build/tasks: refused before anything is written there.
    std::fs::remove_file(&cdir).unwrap();
    let tasks = d.join("elsewhere");
    std::fs::create_dir_all(&tasks).unwrap();
    std::fs::create_dir_all(store.join(".build")).unwrap();
    std::os::unix::fs::symlink(&tasks, store.join(".build/tasks")).unwrap();
    let smoke = repo().join("experiments/smoke.toml");
    let o = bin()
        .current_dir(repo())
        .args(["history", "run", s(&smoke), "--commits", "HEAD", "--store", s(&store), "--engine", "parallel"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert_eq!(std::fs::read_dir(&tasks).unwrap().count(), 0, "history wrote into a linked .build/tasks");
    // One history run per store: a second one is refused while the first holds the store.
    std::fs::remove_file(store.join(".build/tasks")).unwrap();
    let held = cullbench::results::lock::lock_exclusive(&store).unwrap();
    let o = bin()
        .current_dir(repo())
        .args(["history", "run", s(&smoke), "--commits", "HEAD", "--store", s(&store)])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("in use by another cullbench"), "{o:?}");
    drop(held);
}

#[test]
fn a_relative_store_is_resolved_against_the_callers_folder() {
    // `history task` runs the commit's binary in the commit's folder: a relative store must not
    // then name a folder below it (the docs' own `--store ../history-store` failed so).
    let d = tmpdir("relative");
    let id = "d".repeat(40);
    let smoke = repo().join("experiments/smoke.toml");
    let sha = {
        use sha2::Digest;
        let h = sha2::Sha256::digest(std::fs::read(&smoke).unwrap());
        h.iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    let plan = d.join("plan.json");
    let files = serde_json::json!([{ "path": smoke, "name": "smoke", "sha256": sha }]);
    std::fs::write(&plan, serde_json::json!({ "commits": [id], "experiments": files, "quick": true }).to_string())
        .unwrap();
    let task = || {
        bin()
            .current_dir(&d)
            .args(["history", "task", "--store", "./sub/../store", "--plan", "plan.json", "--index", "0"])
            .output()
            .unwrap()
    };
    assert_eq!(task().status.code(), Some(2), "no build record yet");
    let machine = std::fs::read_dir(d.join("store")).unwrap().flatten().map(|e| e.path()).find(|p| p.is_dir());
    let cdir = machine.unwrap().join(&id);
    std::fs::create_dir_all(&cdir).unwrap();
    std::fs::copy(bin_path(), cdir.join("cullbench")).unwrap();
    let bsha = {
        use sha2::Digest;
        let h = sha2::Sha256::digest(std::fs::read(cdir.join("cullbench")).unwrap());
        h.iter().map(|b| format!("{b:02x}")).collect::<String>()
    };
    let rec = serde_json::json!({
        "commit": { "id": id, "subject": "s", "date": "2026-12-16T00:00:00Z" }, "status": "built",
        "proof": "embedded", "build_info": null, "binary_sha256": bsha, "seconds": 1.0, "message": "",
    });
    std::fs::write(cdir.join("build.json"), sealed_record(rec)).unwrap();
    let o = task();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cdir.join("smoke.json")).unwrap()).unwrap();
    assert_eq!(r["status"], "ok", "{r}");
    assert!(cdir.join("smoke/summary.csv").is_file());
}

#[test]
fn shards_that_would_hold_no_mesh_are_refused_before_measuring() {
    let d = tmpdir("shards");
    let smoke = repo().join("experiments/smoke.toml");
    let out = d.join("out");
    let t0 = Instant::now();
    expect_exit_2(&["run", s(&smoke), "--shards", "2", "--out", s(&out), "--quick"], &["mesh groups", "at most 1"]);
    expect_exit_2(&["run", s(&smoke), "--shard", "2/2", "--out", s(&out), "--quick"], &["shard 2", "hold none"]);
    assert!(t0.elapsed() < Duration::from_secs(20), "it measured first");
    assert!(!d.join("out.shards").exists());
}

#[test]
fn compare_says_what_it_compared() {
    let d = tmpdir("compare");
    let a = tiny_run(&d, "a");
    // A copy whose distance cell ran 4 % slower in every round: with 2 rounds a side there is no
    // test, but the change is still the change (it read +0.0 %).
    let b = d.join("b");
    copy_dir(&a, &b);
    let raw = std::fs::read_to_string(b.join("raw.csv")).unwrap();
    let mut r = csv::Reader::from_reader(raw.as_bytes());
    let h = r.headers().unwrap().clone();
    let (mode, t) = (h.iter().position(|x| x == "mode").unwrap(), h.iter().position(|x| x == "time_s").unwrap());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&h).unwrap();
    for rec in r.records() {
        let mut v: Vec<String> = rec.unwrap().iter().map(str::to_string).collect();
        if v[mode] == "distance" {
            v[t] = (v[t].parse::<f64>().unwrap() * 1.04).to_string();
        }
        w.write_record(&v).unwrap();
    }
    std::fs::write(b.join("raw.csv"), w.into_inner().unwrap()).unwrap();
    let rows = read_rows(&b.join("summary.csv"));
    let dist = rows.iter().find(|r| r["mode"] == "distance").unwrap();
    for col in ["time_median_s", "ratio_vs_ref", "ratio_ci_low", "ratio_ci_high"] {
        edit_summary(&b, "distance", col, &(dist[col].parse::<f64>().unwrap() * 1.04).to_string());
    }
    let o = bin().args(["compare", s(&a), s(&b), "--format", "json"]).output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cell = v["cells"].as_array().unwrap().iter().find(|c| c["mode"] == "distance").unwrap().clone();
    let change = cell["ratio"]["change_pct"].as_f64().unwrap();
    assert!((change - 4.0).abs() < 0.01, "{cell}");
    // An error is JSON too.
    let o = bin().args(["compare", s(&a), s(&d.join("missing")), "--format", "json"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert!(v["error"].as_str().unwrap().contains("missing"), "{v}");
    // A run of another experiment file, with a cell more: both said.
    let exp = d.join("tiny.toml");
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(&exp).unwrap().replace("]\nwidth", ", { mode = \"sphere\" }]\nwidth"),
    )
    .unwrap();
    let c = d.join("c");
    ok(&["run", s(&other), "--out", s(&c)]);
    let o = bin().args(["compare", s(&a), s(&c)]).output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("different experiments"), "{out}");
    assert!(out.contains("not in the baseline"), "{out}");
    // A 200,000-character image name: the JSON error is cut as stderr's is.
    let t = d.join("t");
    copy_dir(&a, &t);
    set_column(&t, "summary.csv", "image", &format!("images/{}.png", "x".repeat(200_000)));
    let o = bin().args(["compare", s(&a), s(&t), "--format", "json"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.len() < 4096 && o.stderr.len() < 4096, "{} and {} bytes", o.stdout.len(), o.stderr.len());
    // Run folders no experiment could make: 10,000 cells, a cell twice, a 100 KB experiment name.
    let big = d.join("big");
    copy_dir(&a, &big);
    let rows = std::fs::read_to_string(big.join("summary.csv")).unwrap();
    let mut lines = rows.lines();
    let header = lines.next().unwrap();
    let row = lines.next().unwrap();
    let mut text = format!("{header}\n");
    for i in 0..10_000 {
        text.push_str(&row.replacen("octa", &format!("m{i}"), 1));
        text.push('\n');
    }
    std::fs::write(big.join("summary.csv"), text).unwrap();
    let o = bounded(&["report", s(&big)], Duration::from_secs(20));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("over the limit"), "{o:?}");
    let twice = d.join("twice");
    copy_dir(&a, &twice);
    let rows = std::fs::read_to_string(twice.join("summary.csv")).unwrap();
    let extra = rows.lines().nth(1).unwrap().to_string();
    std::fs::write(twice.join("summary.csv"), format!("{rows}{extra}\n")).unwrap();
    expect_exit_2(&["merge", s(&twice), "--out", s(&d.join("twice-m"))], &["appears twice"]);
    let long = d.join("long");
    copy_dir(&a, &long);
    let m = std::fs::read_to_string(long.join("manifest.toml")).unwrap();
    std::fs::write(
        long.join("manifest.toml"),
        m.replace("experiment = \"tiny\"", &format!("experiment = \"{}\"", "e".repeat(100_000))),
    )
    .unwrap();
    let o = bin().args(["compare", s(&a), s(&long)]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.len() + o.stderr.len() < 4096, "{o:?}");
    // Denormal times pass no range check (report hung over 2 minutes on 5e-324).
    let e = d.join("e");
    copy_dir(&a, &e);
    set_column(&e, "summary.csv", "time_median_s", "5e-324");
    let o = bounded(&["report", s(&e)], Duration::from_secs(20));
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("time_median_s"));
}

/// Every field of a CSV file: none starts a formula unless it is a number.
fn assert_no_formula(path: &Path) {
    let bytes = std::fs::read(path).unwrap();
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(bytes.as_slice());
    for rec in r.records() {
        for f in rec.unwrap().iter() {
            let formula = f.starts_with(['=', '+', '-', '@', '\t', '\r']);
            assert!(!formula || f.trim().parse::<f64>().is_ok(), "{}: a formula field {f:?}", path.display());
        }
    }
}

#[test]
fn csv_fields_never_start_a_formula() {
    let d = tmpdir("formula");
    std::fs::write(d.join("=1+1.obj"), OCTAHEDRON).unwrap();
    std::fs::write(d.join("paper.csv"), "mesh,triangles,mode,time_s\n\"@SUM(1,1)\",8,none,1.0\n").unwrap();
    let exp = experiment(&d, "f", "paper = \"paper.csv\"\n");
    std::fs::write(&exp, std::fs::read_to_string(&exp).unwrap().replace("\"octa.obj\"", "\"=1+1.obj\"")).unwrap();
    let out = d.join("out");
    ok(&["run", s(&exp), "--out", s(&out)]);
    for f in ["summary.csv", "raw.csv", "f_table.csv"] {
        assert_no_formula(&out.join(f));
    }
    let rows = read_rows(&out.join("summary.csv"));
    assert_eq!(rows[0]["mesh_spec"], "'=1+1.obj", "quoted for a spreadsheet");
    // cullbench reads back exactly what it wrote: a merge keeps the name.
    let merged = d.join("merged");
    ok(&["merge", s(&out), "--out", s(&merged)]);
    let o = ok(&["compare", s(&out), s(&merged), "--format", "json", "--no-timing"]);
    assert!(serde_json::from_slice::<serde_json::Value>(&o.stdout).is_ok());
    let m = read_rows(&merged.join("summary.csv"));
    assert_eq!((m[0]["mesh_spec"].as_str(), m[0]["paper_mesh"].as_str()), ("'=1+1.obj", "'@SUM(1,1)"));
    let o = ok(&["compare", s(&out), s(&merged), "--format", "csv", "--no-timing"]);
    let p = d.join("compare.csv");
    std::fs::write(&p, o.stdout).unwrap();
    assert_no_formula(&p);
}

#[test]
fn terminal_output_holds_no_control_characters() {
    let d = tmpdir("terminal");
    let clean = |o: &Output| {
        let all = [o.stdout.as_slice(), o.stderr.as_slice()].concat();
        let raw = all.iter().any(|b| [0x1b, 0x07].contains(b)) || String::from_utf8_lossy(&all).contains('\u{202e}');
        assert!(!raw, "a control character reached the terminal: {:?}", String::from_utf8_lossy(&all));
    };
    let bad = d.join("bad\u{1b}[2J.obj");
    std::fs::write(&bad, "v 1 2 \u{1b}]0;PWNED\u{7}\nf 1 1 1\n").unwrap();
    let o = bin().args(["stats", s(&bad)]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    clean(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("\\u{1b}"), "the escape is shown, not lost");
    // A warning that quotes the file (an mtllib name), on stats and render alike.
    let warn = d.join("warn.obj");
    std::fs::write(&warn, format!("mtllib \u{1b}]0;PWNED\u{7}\u{202e}.mtl\n{OCTAHEDRON}")).unwrap();
    let o = ok(&["stats", s(&warn)]);
    clean(&o);
    let o = ok(&["render", "--mesh", s(&warn), "--width", "8", "--height", "6", "--out", s(&d.join("w.png"))]);
    clean(&o);
    // compare in every format, of a run whose mesh name holds escapes.
    let a = tiny_run(&d, "a");
    for f in ["summary.csv", "raw.csv"] {
        set_column(&a, f, "mesh", "m\u{1b}]0;PWNED\u{7}\u{202e}");
    }
    for format in ["md", "csv", "json"] {
        let o = bin().args(["compare", s(&a), s(&a), "--format", format]).output().unwrap();
        clean(&o);
    }
}

#[test]
fn smaller_input_faults_are_explained() {
    let d = tmpdir("smaller");
    std::fs::create_dir_all(d.join("folder")).unwrap();
    // A folder where a file goes, for every path key.
    for key in ["scene", "paper"] {
        let exp = experiment(&d, &format!("k-{key}"), &format!("{key} = \"folder\"\n"));
        expect_exit_2(&["run", s(&exp), "--out", s(&d.join("o"))], &[&format!("key `{key}`"), "is a folder"]);
    }
    // OBJ faults with their line: a face without corners, an index past 64 bits, CR line ends.
    let obj = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let empty_face = obj("empty-face.obj", &format!("{OCTAHEDRON}f\n"));
    ok(&["stats", s(&empty_face)]);
    let huge = obj("huge.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n");
    expect_exit_2(&["stats", s(&huge)], &["huge.obj:4:", "too large"]);
    let cr = obj("cr.obj", &OCTAHEDRON.replace('\n', "\r"));
    expect_exit_2(&["stats", s(&cr)], &["CR alone"]);
    // A folder cullbench must write that is a file: named.
    let a = tiny_run(&d, "a");
    std::fs::remove_dir_all(a.join("plots")).unwrap();
    std::fs::write(a.join("plots"), "").unwrap();
    expect_exit_2(&["report", s(&a)], &["plots", "is not a folder"]);
    // A 50,000-part key is not echoed whole.
    let long = experiment(&d, "long", &format!("{} = 1\n", vec!["k"; 50_000].join(".")));
    let o = bin().args(["run", s(&long), "--out", s(&d.join("o"))]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stderr.len() < 4096, "{} bytes of message", o.stderr.len());
    // A current folder whose name is not UTF-8: the shards still find it.
    {
        use std::os::unix::ffi::OsStrExt;
        let odd = d.join(std::ffi::OsStr::from_bytes(b"cw\xff"));
        std::fs::create_dir_all(&odd).unwrap();
        let m = repo().join("meshes");
        let two = odd.join("two.toml");
        std::fs::write(
            &two,
            format!(
                "meshes = [\"{}\", \"{}\"]\nmodes = [{{ mode = \"none\" }}]\nwidth = 8\nheight = 6\nrepetitions = 1\n\
                 warmup = 0\n",
                s(&m.join("dolphin.obj")),
                s(&m.join("apel.obj"))
            ),
        )
        .unwrap();
        let o = bin().current_dir(&odd).args(["run", "two.toml", "--shards", "2", "--out", "out"]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // --jobs has a cap.
    let tiny = d.join("tiny.toml");
    expect_exit_2(&["run", s(&tiny), "--shards", "1", "--jobs", "100000", "--out", s(&d.join("j"))], &["--jobs"]);
    // The empty images/ of a failed first run blocks neither a rerun nor --resume.
    for (k, extra) in [("rerun", None), ("resume", Some("--resume"))] {
        let o = d.join(k);
        std::fs::create_dir_all(o.join("images")).unwrap();
        let mut args = vec!["run", s(&tiny), "--out", s(&o)];
        args.extend(extra);
        ok(&args);
    }
    // Sweeps too large to run: refused at once, with the estimate.
    let angles: Vec<String> = (1..=50_000).map(|i| format!("{}", 0.001 + i as f64 * 0.0035)).collect();
    let big = d.join("big.toml");
    let mut f = std::fs::File::create(&big).unwrap();
    let modes = format!("[{{ mode = \"none\" }}, {{ mode = \"angle\", angle_deg = [{}] }}]", angles.join(", "));
    write!(f, "meshes = [\"octa.obj\"]\nmodes = {modes}\nwidth = 128\nheight = 96\n").unwrap();
    let o = bounded(&["run", s(&big), "--out", s(&d.join("big"))], Duration::from_secs(20));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("cells per mesh") && err.contains("GB"), "{err}");
    let conds: Vec<String> = (0..10_000).map(|i| format!("{{ name = \"c{i}\" }}")).collect();
    let many = experiment(&d, "many", &format!("conditions = [{}]\n", conds.join(", ")));
    let o = bounded(&["run", s(&many), "--out", s(&d.join("many"))], Duration::from_secs(20));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("groups"), "{o:?}");
}

/// `history report`'s lines are one line each, and a confirmation counts only when its numbers
/// could be an ab's: a line feed in a subject forged a second "confirmed" line, and a "slower"
/// record of factor 0.5 was listed as a confirmed "2.00x faster".
#[test]
fn history_report_lines_and_confirmations_are_what_they_say() {
    let d = tmpdir("history-lines");
    let run = tiny_run(&d, "run");
    let ids: Vec<String> = (1..=6).map(|i| i.to_string().repeat(40)).collect();
    let forged = "typo fix\ntiny: octa/distance ratio 3.00x slower (ab x3.000) at 2222222 innocent refactor";
    let commits: Vec<(&str, &str, &str)> =
        ids.iter().enumerate().map(|(i, id)| (id.as_str(), id.as_str(), if i == 3 { forged } else { "ok" })).collect();
    let root = store(&d, "cpu", &commits, Some(&run));
    for (i, id) in ids.iter().enumerate() {
        // One commit a day, in order.
        let b = root.join("m0").join(id).join("build.json");
        let text = std::fs::read_to_string(&b).unwrap().replace("2026-12-20T", &format!("2026-12-2{i}T"));
        std::fs::write(&b, text).unwrap();
        edit_summary(
            &root.join("m0").join(id).join("tiny"),
            "distance",
            "ratio_vs_ref",
            if i < 3 { "0.86" } else { "1.5" },
        );
    }
    let record = |factor: f64, low: f64, high: f64| {
        let dir = root.join("m0/confirm").join(format!("{}-{}", ids[2], ids[3]));
        std::fs::create_dir_all(&dir).unwrap();
        let judged =
            serde_json::json!({ "verdict": "slower", "factor": factor, "low": low, "high": high, "rounds": 6 });
        let c = serde_json::json!({ "experiment": "tiny", "experiment_sha256": "", "base": ids[2], "head": ids[3],
            "rounds": 6, "seconds": 1.0,
            "cells": [{ "mesh": "octa", "mode": "distance", "time": null, "ratio": judged }] });
        std::fs::write(dir.join("tiny.json"), c.to_string()).unwrap();
    };
    record(1.74, 1.6, 1.9);
    let o = ok(&["history", "report", "--store", s(&root), "--out", s(&d.join("site"))]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().count(), 1, "one confirmed step, one line:\n{out}");
    assert!(out.contains("\\u{a}tiny: octa/distance ratio 3.00x"), "{out}");
    record(0.5, 0.49, 0.51);
    let o = ok(&["history", "report", "--store", s(&root), "--out", s(&d.join("site2"))]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.contains("faster") && out.lines().count() == 0, "a record against its verdict confirmed:\n{out}");
}
