//! Every sink a string of someone else's reaches (issue 29), on arbitrary strings: the input is
//! split at NUL bytes into strings that fill every text field of a cell (mesh, spec, mode label,
//! paper mesh, warnings, condition, kernel) and of a manifest (CPU, command, commit, paths), and
//! the report writers that take them run: the paper-layout table and its CSV, the claims, the
//! manifest table of REPORT.md, compare's Markdown, REPORT.html's renderer, and the escaping
//! functions themselves. Whatever the strings, the output must be inert:
//! - Markdown: no raw HTML event but `<br>`, no link or image to a script address, no control
//!   character, no bare-text autolink (GitHub's `https://`, `www.`, `a@b`);
//! - HTML: the page's own two scripts only, no handler attribute;
//! - CSV: no field that starts a formula unless it is a number, and `csv_in` reads back exactly;
//! - terminal: no control character but line feeds and tabs.
#![no_main]

use cullbench::report::html::markdown_page;
use cullbench::results::escape;
use cullbench::results::{Manifest, SummaryRow};
use libfuzzer_sys::fuzz_target;

fn check_markdown(what: &str, md: &str) {
    use pulldown_cmark::{Event, Options, Parser, Tag};
    for e in Parser::new_ext(md, Options::ENABLE_TABLES | Options::ENABLE_STRIKETHROUGH) {
        match e {
            Event::Html(h) | Event::InlineHtml(h) => assert!(h.trim() == "<br>", "{what}: raw HTML {h:?}"),
            Event::Start(Tag::Link { dest_url, .. } | Tag::Image { dest_url, .. }) => {
                let d = dest_url.to_ascii_lowercase();
                assert!(!d.contains("javascript:") && !d.contains("data:"), "{what}: link to {dest_url:?}")
            }
            _ => {}
        }
    }
    assert!(!md.chars().any(|c| c.is_control() && c != '\n'), "{what}: a control character");
}

/// GitHub's bare-text autolinks (`https://`, `www.`, `a@b`) are no CommonMark, so they are
/// checked on `md`'s text itself (a code span of `md_code` links nothing): every `@`, the `:` of
/// `://` and the `.` after `www` come escaped.
fn check_no_autolink(md: &str) {
    let b = md.as_bytes();
    for (i, &c) in b.iter().enumerate() {
        let escaped = i > 0 && b[i - 1] == b'\\';
        let www = c == b'.' && i >= 3 && b[i - 3..i].eq_ignore_ascii_case(b"www");
        let autolink = c == b'@' || (c == b':' && b[i..].starts_with(b"://")) || www;
        assert!(!autolink || escaped, "md: a bare autolink at byte {i} of {md:?}");
    }
}

fn check_csv(what: &str, bytes: &[u8]) {
    let mut r = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(bytes);
    for rec in r.records() {
        let Ok(rec) = rec else { continue };
        for f in rec.iter() {
            let formula = f.starts_with(['=', '+', '-', '@', '\t', '\r']);
            assert!(!formula || f.trim().parse::<f64>().is_ok(), "{what}: formula field {f:?}");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut parts = text.split('\0').map(str::to_string).cycle();
    let mut next = || parts.next().unwrap_or_default();

    // The escaping functions, each on its own.
    let s = next();
    assert_eq!(escape::csv_in(&escape::csv_out(&s)), s, "csv_in(csv_out(x)) != x");
    assert!(!escape::terminal(&s).chars().any(|c| c.is_control() && c != '\n' && c != '\t'));
    assert!(!escape::message(&s).chars().any(|c| c.is_control() && c != '\n' && c != '\t'));
    assert!(!escape::html(&s).contains(['<', '>', '"', '\'']));
    check_markdown(
        "md",
        &format!("{}\n\n- {}\n\n| a |\n|---|\n| {} |\n", escape::md(&s), escape::md(&s), escape::md(&s)),
    );
    check_markdown("md_code", &format!("| a |\n|---|\n| {} |\n", escape::md_code(&s)));
    check_no_autolink(&escape::md(&s));

    // A reference cell and a second cell of one mesh, every text field from the input.
    let mesh = next();
    let mut rows = Vec::new();
    for mode in ["none", "distance"] {
        let r = SummaryRow {
            experiment: "fuzz".into(),
            mesh: mesh.clone(),
            mesh_spec: next(),
            mode: if mode == "none" { mode.into() } else { next() },
            mode_kind: mode.into(),
            kernel: next(),
            reference: "none".into(),
            width: 8,
            height: 6,
            repetitions: 3,
            time_median_s: 0.5,
            ratio_vs_ref: 1.0,
            ratio_ci_low: 0.9,
            ratio_ci_high: 1.1,
            paper_mesh: Some(next()),
            paper_time_s: Some(1.0),
            warnings: next(),
            condition: next(),
            image: "images/x.png".into(),
            ..SummaryRow::default()
        };
        rows.push(r);
    }
    let g = cullbench::report::Group { name: "fuzz", description: &next(), rows: &rows, prefix: String::new() };
    let (table, csv) = cullbench::report::tables::table_md(&g);
    check_markdown("table", &table);
    check_csv("table csv", csv.as_bytes());
    let claims = cullbench::report::claims::claims_md(&rows, &Default::default());
    check_markdown("claims", &claims);
    let m = Manifest {
        commit: next(),
        cpu_model: next(),
        command_line: next(),
        experiment_file: next(),
        rustc: next(),
        started: next(),
        finished: next(),
        target_features: vec![next()],
        ..Manifest::default()
    };
    let machine = cullbench::report::manifest_md(&m);
    check_markdown("manifest", &machine);
    let doc = format!("# r\n\n{machine}\n{table}\n{claims}");
    let page = markdown_page(std::path::Path::new("/nonexistent"), &next(), &doc);
    assert_eq!(page.matches("<script").count(), 2, "REPORT.html: a script of the strings'");
    for tag in page.split('<').skip(1).map(|t| t.split('>').next().unwrap_or("")) {
        let name = tag.split_whitespace().next().unwrap_or("");
        assert!(!name.starts_with("on"), "a tag {name}");
    }
    // summary.csv as written: read back the same, no formula field.
    let dir = std::env::temp_dir().join(format!("cullbench-fuzz-sinks-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join("summary.csv");
    if cullbench::results::write_csv(&p, &rows).is_ok() {
        let bytes = std::fs::read(&p).unwrap_or_default();
        check_csv("summary.csv", &bytes);
        let back: Vec<SummaryRow> = cullbench::results::read_csv(&p).expect("summary.csv reads back");
        assert_eq!(back.len(), rows.len());
        for (a, b) in back.iter().zip(&rows) {
            assert_eq!((&a.mesh, &a.mesh_spec, &a.mode, &a.warnings), (&b.mesh, &b.mesh_spec, &b.mode, &b.warnings));
        }
    }
});
