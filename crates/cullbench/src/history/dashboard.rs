//! The history dashboard: `SITE/index.html`, one self-contained page (`report::html`) of a
//! store's series: the change points first (size, interval, p-value, commit), then the commits
//! whose counters or images changed, then per experiment and cell a chart of the ratio over
//! commits with its interval band and, beside it, the time (one machine fingerprint per page
//! section, so times are comparable), with dashed lines at change points and triangles where
//! counters (orange) or images (purple) changed; points and markers name their commit on hover;
//! and the table of every commit with its subject, proof of build and status.

use super::series::{Check, MIN_EFFECT, Machine, Point, Series, Step};
use crate::report::grammar::hex_of_label;
use crate::report::html::{Cell, Chart, Line, Marker, Page, esc};
use std::fmt::Write;

const CHANGE: &str = "#d62728";
const COUNTERS: &str = "#ff7f0e";
const IMAGE: &str = "#9467bd";

/// A change in words: `1.82x faster` (factor 0.55), `1.25x slower`.
pub fn describe_factor(f: f64) -> String {
    if f < 1.0 { format!("{:.2}x faster", 1.0 / f) } else { format!("{f:.2}x slower") }
}

/// A commit's id and subject for a table cell: the subject cut at 90 characters, whole on hover.
fn commit_cell(id: &str, subject: &str) -> Cell {
    let cut = crate::results::escape::shorten(subject, 90);
    let short = crate::results::escape::prefix(id, 7);
    let code = if id.is_empty() { String::new() } else { format!("<code>{}</code> ", esc(short)) };
    Cell::Html(format!("{code}<span title=\"{}\">{}</span>", esc(subject), esc(&cut)))
}

fn anchor(s: &Series) -> String {
    format!("{}-{}-{}", s.experiment, s.mesh, s.mode).replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "_")
}

fn cell_name(s: &Series) -> String {
    format!("{}: {}/{}", s.experiment, s.mesh, s.mode)
}

/// A step the fit found on a series, for the top tables.
struct Found<'a> {
    series: &'a Series,
    metric: &'static str,
    step: &'a Step,
}

fn found(m: &Machine) -> Vec<Found<'_>> {
    let mut found: Vec<Found> = Vec::new();
    for s in &m.series {
        found.extend(s.ratio_changes.iter().map(|step| Found { series: s, metric: "ratio", step }));
        found.extend(s.time_changes.iter().map(|step| Found { series: s, metric: "time", step }));
    }
    found.sort_by(|a, b| {
        let size = |f: &Found| f.step.cp.factor.ln().abs();
        a.step.cp.p.total_cmp(&b.step.cp.p).then(size(a).total_cmp(&size(b)).reverse())
    });
    found
}

fn cell_link(s: &Series) -> Cell {
    Cell::Html(format!("<a href=\"#{}\">{}</a>", anchor(s), esc(&cell_name(s))))
}

fn changes_table(page: &mut Page, m: &Machine) {
    let all = found(m);
    let (confirmed, other): (Vec<&Found>, Vec<&Found>) = all.iter().partition(|f| f.step.is_confirmed());
    page.heading(2, &format!("Change points, confirmed ({})", confirmed.len()), &format!("changes-{}", m.id));
    page.para(&format!(
        "A step is listed here only when an ab of the two measured commits around it (history confirm: the two \
         binaries in alternating rounds, each a fresh process, paired round by round) found the change in the \
         step's direction, significant at a false discovery rate of 2 % over the cells and beyond its margin; \
         the size and interval are the ab's (head over base). Candidates come from a penalised step fit over the \
         commits' values (analysis/changepoint.rs, steps of at least {:.0} %), each value the mean of the \
         commit's interleaved rounds (each round visits the commits in a shuffled order). A commit whose \
         measured code is its parent's is not measured and carries no step (history/code.rs).",
        100.0 * MIN_EFFECT
    ));
    let rows: Vec<Vec<Cell>> = confirmed
        .iter()
        .map(|f| {
            let Check::Confirmed { factor, low, high, rounds } = f.step.check else { unreachable!() };
            let p = &m.points[f.step.cp.index];
            vec![
                cell_link(f.series),
                Cell::text(f.metric),
                Cell::Num(describe_factor(factor), factor),
                Cell::text(&format!("{factor:.3} ({low:.3}-{high:.3})")),
                Cell::Num(rounds.to_string(), rounds as f64),
                commit_cell(&p.commit, &p.subject),
                Cell::text(&format!("{:.3}", f.step.cp.factor)),
            ]
        })
        .collect();
    page.table(
        &["cell", "metric", "change (ab)", "factor (95 % CI)", "ab rounds", "at commit", "fit's factor"],
        &rows,
        true,
    );
    let rows: Vec<Vec<Cell>> = other
        .iter()
        .map(|f| {
            let p = &m.points[f.step.cp.index];
            let said = match &f.step.check {
                Check::NotConfirmed { verdict, factor, low, high, rounds } if factor.is_finite() => {
                    format!("{verdict}: {factor:.3} ({low:.3}-{high:.3}), {rounds} rounds")
                }
                Check::NotConfirmed { verdict, .. } => verdict.clone(),
                _ => "not checked (history confirm)".into(),
            };
            vec![
                cell_link(f.series),
                Cell::text(f.metric),
                Cell::Num(format!("{:.3}", f.step.cp.factor), f.step.cp.factor),
                Cell::text(&said),
                commit_cell(&p.commit, &p.subject),
            ]
        })
        .collect();
    page.heading(3, &format!("Steps of the fit not confirmed ({})", rows.len()), &format!("unconfirmed-{}", m.id));
    page.para("Not change points: what the ab of the commits around each said (or that none was run).");
    page.table(&["cell", "metric", "fit's factor", "ab said", "at commit"], &rows, true);
}

fn work_table(page: &mut Page, m: &Machine) {
    let rows: Vec<Vec<Cell>> = m
        .series
        .iter()
        .flat_map(|s| s.instruction_changes.iter().map(move |w| (s, w)))
        .map(|(s, w)| {
            let p = &m.points[w.index];
            let clock = match &w.clock {
                Check::Confirmed { factor, low, high, rounds } => {
                    format!("moved: {} ({factor:.3}, {low:.3}-{high:.3}), {rounds} rounds", describe_factor(*factor))
                }
                Check::NotConfirmed { verdict, factor, low, high, .. } if factor.is_finite() => {
                    format!("{verdict}: {factor:.3} ({low:.3}-{high:.3})")
                }
                Check::NotConfirmed { verdict, .. } => verdict.clone(),
                Check::NotChecked => "not checked (history confirm)".into(),
            };
            vec![
                cell_link(s),
                Cell::Num(format!("{:+.3} %", 100.0 * (w.factor - 1.0)), w.factor),
                Cell::text(&clock),
                commit_cell(&p.commit, &p.subject),
            ]
        })
        .collect();
    if rows.is_empty() && !m.points.iter().any(|p| p.instructions.is_some()) {
        return;
    }
    page.heading(2, &format!("Instruction counts changed ({})", rows.len()), &format!("work-{}", m.id));
    page.para(&format!(
        "Each cell's render counted by callgrind (history run --metric instructions; one thread): the work a build \
         does, exact, so every change beyond {:.1} % between consecutive measured commits is listed. Whether it \
         moved the clock is what the ab of the two commits (history confirm) said of the cell's time.",
        100.0 * super::series::MIN_EFFECT_INSTRUCTIONS
    ));
    page.table(&["cell", "instructions", "the clock (ab)", "at commit"], &rows, true);
}

fn events_table(page: &mut Page, m: &Machine) {
    let rows: Vec<Vec<Cell>> = m
        .points
        .iter()
        .filter(|p| p.counters_changed || p.image_changed)
        .map(|p| {
            let what = match (p.counters_changed, p.image_changed) {
                (true, true) => "counters and image",
                (true, false) => "counters",
                _ => "image",
            };
            vec![
                commit_cell(&p.commit, &p.subject),
                Cell::text(&format!("{}: {}/{}", p.experiment, p.mesh, p.mode)),
                Cell::text(what),
            ]
        })
        .collect();
    page.heading(2, &format!("Counters or images changed ({})", rows.len()), &format!("events-{}", m.id));
    page.para(
        "Against the previous commit where the cell ran: a counter both binaries record differs, or the image's \
         pixels.",
    );
    page.table(&["commit", "cell", "what changed"], &rows, true);
}

fn tooltip(p: &Point, value: &str) -> String {
    let same = if p.same_code_as.is_empty() {
        String::new()
    } else {
        format!("\n(the measured code of {}: its values)", p.same_code_as.chars().take(7).collect::<String>())
    };
    format!("{} {}\n{}\n{value}{same}", p.commit.chars().take(7).collect::<String>(), p.date, p.subject)
}

/// The chart of a cell's instruction counts, when it has any.
fn instructions_chart(m: &Machine, s: &Series, x_labels: &[String]) -> String {
    let mut counts = vec![None; x_labels.len()];
    for &i in &s.points {
        let p = &m.points[i];
        if let Some(c) = p.instructions {
            counts[p.position] = Some((c as f64, None, tooltip(p, &format!("{c} instructions"))));
        }
    }
    if counts.iter().all(Option::is_none) {
        return String::new();
    }
    let markers = s
        .instruction_changes
        .iter()
        .map(|w| {
            let p = &m.points[w.index];
            let text = format!("instructions {:+.3} %", 100.0 * (w.factor - 1.0));
            Marker { x: p.position, change: true, color: CHANGE.into(), tooltip: tooltip(p, &text) }
        })
        .collect();
    let c = Chart {
        title: format!("{}/{}: instructions", s.mesh, s.mode),
        y_label: "instructions".into(),
        x_labels: x_labels.to_vec(),
        lines: vec![Line { name: "instructions (callgrind)".into(), color: hex_of_label(&s.mode), values: counts }],
        markers,
        width: 560.0,
        height: 240.0,
    };
    c.svg()
}

fn charts(m: &Machine, s: &Series) -> String {
    let x_labels: Vec<String> = m.commits.iter().map(|c| c.short().to_string()).collect();
    let n = x_labels.len();
    let mut ratio = vec![None; n];
    let mut time = vec![None; n];
    let mut events = Vec::new();
    for &i in &s.points {
        let p = &m.points[i];
        if let Some(r) = p.ratio_vs_ref {
            let iv = p.ratio_ci_low.zip(p.ratio_ci_high);
            let ci = iv.map(|(a, b)| format!(" (95 % CI {a:.3}-{b:.3})")).unwrap_or_default();
            ratio[p.position] = Some((r, iv, tooltip(p, &format!("ratio {r:.3}{ci}"))));
        }
        if let Some(t) = p.time_median_s {
            time[p.position] = Some((t, None, tooltip(p, &format!("median {:.2} ms", 1e3 * t))));
        }
        if p.counters_changed {
            events.push(Marker {
                x: p.position,
                change: false,
                color: COUNTERS.into(),
                tooltip: tooltip(p, "counters changed"),
            });
        }
        if p.image_changed {
            events.push(Marker {
                x: p.position,
                change: false,
                color: IMAGE.into(),
                tooltip: tooltip(p, "image changed"),
            });
        }
    }
    // Confirmed steps only.
    let change_markers = |steps: &[Step]| -> Vec<Marker> {
        steps
            .iter()
            .filter_map(|st| {
                let Check::Confirmed { factor, low, high, rounds } = st.check else { return None };
                let p = &m.points[st.cp.index];
                let text =
                    format!("{} (ab x{factor:.3}, {low:.3}-{high:.3}, {rounds} rounds)", describe_factor(factor));
                Some(Marker { x: p.position, change: true, color: CHANGE.into(), tooltip: tooltip(p, &text) })
            })
            .chain(events.iter().map(|e| Marker {
                x: e.x,
                change: false,
                color: e.color.clone(),
                tooltip: e.tooltip.clone(),
            }))
            .collect()
    };
    let mut out = String::from("<div class=\"charts\">");
    out.push_str(&instructions_chart(m, s, &x_labels));
    // A counted-only cell has no ratio or time: no empty chart for it.
    if !s.is_reference && ratio.iter().any(Option::is_some) {
        let c = Chart {
            title: format!("{}/{}: ratio to {}", s.mesh, s.mode, m.points[s.points[0]].reference),
            y_label: "ratio".into(),
            x_labels: x_labels.clone(),
            lines: vec![Line { name: "ratio, 95 % CI band".into(), color: hex_of_label(&s.mode), values: ratio }],
            markers: change_markers(&s.ratio_changes),
            width: 560.0,
            height: 240.0,
        };
        out.push_str(&c.svg());
    }
    if time.iter().any(Option::is_some) {
        let c = Chart {
            title: format!("{}/{}: median time", s.mesh, s.mode),
            y_label: "seconds".into(),
            x_labels,
            lines: vec![Line { name: "median time".into(), color: hex_of_label(&s.mode), values: time }],
            markers: change_markers(&s.time_changes),
            width: 560.0,
            height: 240.0,
        };
        out.push_str(&c.svg());
    }
    out.push_str("</div>");
    out
}

fn commits_table(page: &mut Page, m: &Machine) {
    let experiments = crate::report::distinct(m.points.iter().map(|p| p.experiment.clone()));
    let mut headers = vec!["#", "commit", "date", "subject", "binary proven by"];
    headers.extend(experiments.iter().map(String::as_str));
    let rows: Vec<Vec<Cell>> = m
        .commits
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let pts: Vec<&Point> = m.points.iter().filter(|p| p.position == i).collect();
            let mut row = vec![
                Cell::Num(i.to_string(), i as f64),
                Cell::Html(format!("<code title=\"{}\">{}</code>", esc(&c.id), esc(c.short()))),
                Cell::text(&c.date),
                commit_cell("", &c.subject),
                Cell::text(pts.first().map_or("", |p| p.proof.as_str())),
            ];
            for e in &experiments {
                let status =
                    pts.iter().find(|p| &p.experiment == e).map_or(("not run".to_string(), String::new()), |p| {
                        (p.status.clone(), p.message.lines().last().unwrap_or("").to_string())
                    });
                let class = if status.0 == "ok" || status.0 == "same-code" { "good" } else { "bad" };
                row.push(Cell::Html(format!(
                    "<span class=\"{class}\" title=\"{}\">{}</span>",
                    esc(&status.1),
                    esc(&status.0)
                )));
            }
            row
        })
        .collect();
    page.heading(2, &format!("Commits ({})", m.commits.len()), &format!("commits-{}", m.id));
    page.table(&headers, &rows, true);
}

/// The whole page.
pub fn page(machines: &[Machine], store: &str) -> String {
    let mut page = Page::new("cullbench history");
    page.para(&format!(
        "Store {store}: {} machine fingerprint(s). Each commit's binary ran the current checkout's experiment files \
         (history run); times are comparable within one fingerprint, ratios are measured within each run.",
        machines.len()
    ));
    for m in machines {
        page.heading(2, &format!("Machine {}", m.id), &m.id);
        let fp = &m.fingerprint;
        page.para(&format!("{} ({} cores), kernel {}, {}; {}", fp.cpu_model, fp.cores, fp.kernel, fp.rustc, fp.build));
        changes_table(&mut page, m);
        work_table(&mut page, m);
        events_table(&mut page, m);
        let mut last_exp = String::new();
        for s in &m.series {
            if s.experiment != last_exp {
                page.heading(2, &format!("Experiment {}", s.experiment), &format!("exp-{}-{}", m.id, s.experiment));
                last_exp = s.experiment.clone();
            }
            let mut h = String::new();
            let _ = write!(
                h,
                "<h3 id=\"{}\">{}/{}{}</h3>",
                anchor(s),
                esc(&s.mesh),
                esc(&s.mode),
                if s.is_reference { " (reference)" } else { "" }
            );
            page.raw(&h);
            page.raw(&charts(m, s));
        }
        commits_table(&mut page, m);
    }
    page.finish()
}
