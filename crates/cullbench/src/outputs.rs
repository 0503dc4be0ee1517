//! What a run folder holds besides its CSVs: tables laid out like the paper's, the verdicts on the
//! paper's claims, plots and the one-page report.

use crate::manifest::Manifest;
use crate::mesh_cmds::write_atomic;
use crate::plots;
use crate::runner::SummaryRow;
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;

/// One experiment's rows, with the folder prefix its image paths are relative to.
pub struct Group<'a> {
    pub name: &'a str,
    pub description: &'a str,
    pub rows: &'a [SummaryRow],
    /// Prefix for image links (e.g. `table1/` in a reproduce folder, empty in a run folder).
    pub prefix: String,
}

/// The distinct values in first-seen order.
pub fn distinct<T: PartialEq + Clone>(it: impl Iterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = Vec::new();
    for x in it {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

fn mode_title(r: &SummaryRow) -> String {
    let base = mode_title_scalar(r);
    if r.kernel == "simd" { format!("{base} [simd kernel]") } else { base }
}

fn mode_title_scalar(r: &SummaryRow) -> String {
    match (r.mode_kind.as_str(), r.angle_deg, r.angle_form.as_deref()) {
        ("none", ..) => "without comparison (none)".into(),
        ("distance", ..) => "distance comparison".into(),
        ("sphere", ..) => "sphere test (ours)".into(),
        ("bvh", ..) => "SAH BVH".into(),
        (_, Some(a), Some("cosine")) => format!("angle {} deg (sqrt-free form)", crate::experiment::fmt_angle(a)),
        (_, Some(a), _) => format!("angle {} deg", crate::experiment::fmt_angle(a)),
        _ => r.mode.clone(),
    }
}

fn fmt_s(t: f64) -> String {
    if t >= 100.0 {
        format!("{t:.1}")
    } else if t >= 1.0 {
        format!("{t:.2}")
    } else {
        format!("{t:.3}")
    }
}

/// `<name>.md` and `<name>_table.csv`: modes by meshes, mesh properties in the header, each cell
/// with our median time and ratio (95 % CI) and the paper's time and ratio, corruption marked.
pub fn table_md(g: &Group) -> (String, String) {
    let meshes = distinct(g.rows.iter().map(|r| r.mesh.clone()));
    let modes = distinct(g.rows.iter().map(|r| r.mode.clone()));
    let first = |m: &str| g.rows.iter().find(|r| r.mesh == m);
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n", g.name);
    if !g.description.is_empty() {
        let _ = writeln!(md, "{}\n", g.description.trim());
    }
    if let Some(r) = g.rows.first() {
        let _ = writeln!(
            md,
            "{}x{} pixels, {} threads, median of {} repetitions after {} warm-up. Each cell: **our median time** \
             (our ratio to `{}`, 95 % bootstrap CI) and, where the paper has the cell, *the paper's time (its ratio)*. \
             CORRUPTED marks a cell whose image differs from the reference.\n",
            r.width, r.height, r.threads, r.repetitions, r.warmup, r.reference
        );
    }
    md.push_str("| mode |");
    for m in &meshes {
        let r = first(m).expect("mesh has rows");
        let paper = r.paper_mesh.as_deref().map(|p| format!(" (paper: {p})")).unwrap_or_default();
        let _ = write!(
            md,
            " {}{} <br> {} triangles, longest side {:.4}, {:.5} neighbors |",
            m, paper, r.triangles, r.longest_side_avg, r.neighbors_avg
        );
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(meshes.len()));
    md.push('\n');
    let mut csv = String::from("mode");
    for m in &meshes {
        let _ = write!(csv, ",{m}_time_median_s,{m}_ratio_vs_ref,{m}_paper_time_s,{m}_paper_ratio,{m}_corrupted");
    }
    csv.push('\n');
    for mode in &modes {
        let Some(any) = g.rows.iter().find(|r| &r.mode == mode) else { continue };
        let _ = write!(md, "| {} |", mode_title(any));
        csv.push_str(mode);
        for m in &meshes {
            match g.rows.iter().find(|r| &r.mesh == m && &r.mode == mode) {
                Some(r) => {
                    let mut cell = format!("**{} s**", fmt_s(r.time_median_s));
                    if r.mode != r.reference {
                        let _ = write!(cell, " ({:.2}x, {:.2}-{:.2})", r.ratio_vs_ref, r.ratio_ci_low, r.ratio_ci_high);
                    }
                    if let Some(p) = r.paper_time_s {
                        let _ = write!(cell, " <br> *paper {} s", fmt_s(p));
                        if let (Some(pr), true) = (r.paper_ratio, r.mode_kind != "none") {
                            let _ = write!(cell, " ({pr:.2}x)");
                        }
                        cell.push('*');
                    }
                    if r.corrupted {
                        let _ = write!(
                            cell,
                            " <br> CORRUPTED: {} px ({:.2} %)",
                            r.pixels_differing,
                            100.0 * r.pixels_differing_fraction
                        );
                    }
                    let _ = write!(md, " {cell} |");
                    let o = |x: Option<f64>| x.map(|v| format!("{v}")).unwrap_or_default();
                    let _ = write!(
                        csv,
                        ",{},{},{},{},{}",
                        r.time_median_s,
                        r.ratio_vs_ref,
                        o(r.paper_time_s),
                        o(r.paper_ratio),
                        r.corrupted
                    );
                }
                None => {
                    md.push_str(" - |");
                    csv.push_str(",,,,,");
                }
            }
        }
        md.push('\n');
        csv.push('\n');
    }
    (md, csv)
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Verdict {
    Holds,
    HoldsInPart,
    DoesNotHold,
    NotEvaluated,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::HoldsInPart => "holds in part",
            Verdict::DoesNotHold => "does not hold",
            Verdict::NotEvaluated => "not evaluated",
        }
    }
}

pub struct Claim {
    pub number: u32,
    pub statement: &'static str,
    pub verdict: Verdict,
    pub evidence: String,
    pub why: String,
}

fn list(rs: &[&SummaryRow], f: impl Fn(&SummaryRow) -> String) -> String {
    rs.iter().map(|r| format!("{} {}", r.mesh, f(r))).collect::<Vec<_>>().join(", ")
}

fn angle_rows<'a>(rows: &'a [SummaryRow], a: f32, form: &str) -> Vec<&'a SummaryRow> {
    rows.iter()
        .filter(|r| r.angle_deg == Some(a) && r.angle_form.as_deref() == Some(form) && r.kernel == "scalar")
        .collect()
}

/// The paper's conclusions (as listed in the project's copy of the paper's README), each with our
/// numbers and a verdict. Angle verdicts use the paper's (acos) form; the sqrt-free form is shown
/// beside it.
pub fn claims(rows: &[SummaryRow]) -> Vec<Claim> {
    let mut out = Vec::new();
    let ratio = |r: &SummaryRow| format!("{:.2}x", r.ratio_vs_ref);
    let cos_note = |a: f32| {
        let c = angle_rows(rows, a, "cosine");
        let mut note = String::new();
        if !c.is_empty() {
            note = format!(
                " Sqrt-free form: {}.",
                list(&c, |r| format!("{:.2}x{}", r.ratio_vs_ref, if r.corrupted { " corrupted" } else { "" }))
            );
        }
        // The same cells with the SIMD kernel (each against `none` with the SIMD kernel).
        for form in ["acos", "cosine"] {
            let simd: Vec<&SummaryRow> = rows
                .iter()
                .filter(|r| r.angle_deg == Some(a) && r.angle_form.as_deref() == Some(form) && r.kernel == "simd")
                .collect();
            if !simd.is_empty() {
                note += &format!(
                    " SIMD kernel, {form} form: {}.",
                    list(&simd, |r| format!("{:.2}x{}", r.ratio_vs_ref, if r.corrupted { " corrupted" } else { "" }))
                );
            }
        }
        note
    };

    // 1. angle 30 faster, loses triangles.
    let a30 = angle_rows(rows, 30.0, "acos");
    out.push(if a30.is_empty() {
        Claim { number: 1, statement: "angle 30 degrees is faster than no test (ratio 0.63 to 0.75) but loses triangles", verdict: Verdict::NotEvaluated, evidence: "no angle-30 cells in this run".into(), why: String::new() }
    } else {
        let faster = a30.iter().all(|r| r.ratio_ci_high < 1.0);
        let lost = a30.iter().any(|r| r.corrupted);
        let verdict = match (faster, lost) { (true, true) => Verdict::Holds, (false, false) => Verdict::DoesNotHold, _ => Verdict::HoldsInPart };
        Claim {
            number: 1,
            statement: "angle 30 degrees is faster than no test (ratio 0.63 to 0.75) but loses triangles",
            verdict,
            evidence: format!("time ratios {}; differing pixels {}.{}", list(&a30, ratio), list(&a30, |r| format!("{}", r.pixels_differing)), cos_note(30.0)),
            why: if faster { "the pre-test rejects most triangles and costs less than the tests it saves".into() } else { "here the paper's acos-based test costs more per triangle than the full Moller-Trumbore test it tries to skip, so skipping 70 % of the full tests does not pay for it; the sqrt-free form shows what a cheap predicate gains".into() },
        }
    });
    // 2. angle 45 about the same time, no visible loss.
    let a45 = angle_rows(rows, 45.0, "acos");
    out.push(if a45.is_empty() {
        Claim {
            number: 2,
            statement: "angle 45 degrees takes about the same time as no test (0.99 to 1.00), with no visible loss",
            verdict: Verdict::NotEvaluated,
            evidence: "no angle-45 cells in this run".into(),
            why: String::new(),
        }
    } else {
        let same = a45.iter().all(|r| (r.ratio_vs_ref - 1.0).abs() <= 0.05);
        let clean = a45.iter().all(|r| r.pixels_differing_fraction < 0.001);
        let verdict = match (same, clean) {
            (true, true) => Verdict::Holds,
            (false, false) => Verdict::DoesNotHold,
            _ => Verdict::HoldsInPart,
        };
        Claim {
            number: 2,
            statement: "angle 45 degrees takes about the same time as no test (0.99 to 1.00), with no visible loss",
            verdict,
            evidence: format!(
                "time ratios {}; differing pixels {}.{}",
                list(&a45, ratio),
                list(&a45, |r| format!("{} ({:.3} %)", r.pixels_differing, 100.0 * r.pixels_differing_fraction)),
                cos_note(45.0)
            ),
            why: format!(
                "'same time' is read as within 5 % of none, 'no visible loss' as under 0.1 % of pixels differing; {}",
                if same {
                    "the saved full tests balance the predicate's cost"
                } else {
                    "the predicate's cost and the tests it saves do not balance on this machine"
                }
            ),
        }
    });
    // 3. angle 60 slower.
    let a60 = angle_rows(rows, 60.0, "acos");
    out.push(if a60.is_empty() {
        Claim { number: 3, statement: "angle 60 degrees is slower than no test (1.22 to 1.25): the angle costs more than it saves", verdict: Verdict::NotEvaluated, evidence: "no angle-60 cells in this run".into(), why: String::new() }
    } else {
        let slower = a60.iter().filter(|r| r.ratio_ci_low > 1.0).count();
        let verdict = if slower == a60.len() { Verdict::Holds } else if slower > 0 { Verdict::HoldsInPart } else { Verdict::DoesNotHold };
        Claim {
            number: 3,
            statement: "angle 60 degrees is slower than no test (1.22 to 1.25): the angle costs more than it saves",
            verdict,
            evidence: format!("time ratios {}; test ratios {}.{}", list(&a60, ratio), list(&a60, |r| format!("{:.2}", r.tests_ratio_vs_ref)), cos_note(60.0)),
            why: "at 60 degrees the cone passes about half the triangles, so nearly every triangle pays the predicate and half of them the full test too".into(),
        }
    });
    // 4. distance at 43.2-43.7 % nearly constant.
    let dist: Vec<&SummaryRow> = rows.iter().filter(|r| r.mode_kind == "distance" && r.kernel == "scalar").collect();
    let dist_simd: Vec<&SummaryRow> = rows.iter().filter(|r| r.mode_kind == "distance" && r.kernel == "simd").collect();
    let simd_note = if dist_simd.is_empty() {
        String::new()
    } else {
        format!(
            " With the SIMD kernel (distance-simd over none-simd): {}.",
            list(&dist_simd, |r| format!("{:.1} %", 100.0 * r.ratio_vs_ref))
        )
    };
    out.push(if dist.is_empty() {
        Claim { number: 4, statement: "distance comparison takes 43.2 to 43.7 % of the time without it, nearly constant across meshes", verdict: Verdict::NotEvaluated, evidence: "no distance cells in this run".into(), why: String::new() }
    } else {
        let rs: Vec<f64> = dist.iter().map(|r| r.ratio_vs_ref).collect();
        let (lo, hi) = (rs.iter().copied().fold(f64::INFINITY, f64::min), rs.iter().copied().fold(0.0, f64::max));
        let mean = rs.iter().sum::<f64>() / rs.len() as f64;
        let near = (mean - 0.4333).abs() <= 0.10;
        let constant = hi - lo <= 0.05;
        let verdict = match (near, constant) { (true, true) => Verdict::Holds, (false, false) => Verdict::DoesNotHold, _ => Verdict::HoldsInPart };
        Claim {
            number: 4,
            statement: "distance comparison takes 43.2 to 43.7 % of the time without it, nearly constant across meshes",
            verdict,
            evidence: format!("scalar kernel (the paper's algorithm) {:.1} to {:.1} % (mean {:.1} %): {}; full tests kept {}.{simd_note}", 100.0 * lo, 100.0 * hi, 100.0 * mean, list(&dist, |r| format!("{:.1} %", 100.0 * r.ratio_vs_ref)), list(&dist, |r| format!("{:.3} %", 100.0 * r.tests_ratio_vs_ref))),
            why: "'near' is read as a mean within 10 points of 43.3 %, 'constant' as a spread of at most 5 points; the test removes almost every full test, so what remains is the predicate's cost per triangle, which is the same on every mesh".into(),
        }
    });
    // 5. distance same image.
    out.push(if dist.is_empty() {
        Claim { number: 5, statement: "distance comparison gives the same image as no test", verdict: Verdict::NotEvaluated, evidence: "no distance cells in this run".into(), why: String::new() }
    } else {
        let all_dist: Vec<&SummaryRow> = dist.iter().chain(dist_simd.iter()).copied().collect();
        let bad: Vec<&&SummaryRow> = all_dist.iter().filter(|r| r.pixels_differing > 0 || r.hit_id_mismatches > 0).collect();
        Claim {
            number: 5,
            statement: "distance comparison gives the same image as no test",
            verdict: if bad.is_empty() { Verdict::Holds } else { Verdict::DoesNotHold },
            evidence: format!("differing pixels {}; primary hit mismatches {}", list(&all_dist, |r| format!("{} ({})", r.pixels_differing, r.kernel)), list(&all_dist, |r| format!("{}", r.hit_id_mismatches))),
            why: "the test is conservative: a hit point lies within the longest side of the vertex, so no hit is ever skipped (tests prove it on 200,000 rays)".into(),
        }
    });
    // 6. time linear in triangles (per experiment, the reference mode).
    let none: Vec<&SummaryRow> = rows.iter().filter(|r| r.mode_kind == "none" && r.kernel == "scalar").collect();
    let exps = distinct(none.iter().map(|r| r.experiment.clone()));
    let mut parts = Vec::new();
    let mut worst = 0.0f64;
    for e in &exps {
        let rs: Vec<&&SummaryRow> = none.iter().filter(|r| &r.experiment == e).collect();
        if rs.len() < 2 {
            continue;
        }
        // Least squares through the origin: time = k * triangles.
        let k = rs.iter().map(|r| r.time_median_s * r.triangles as f64).sum::<f64>()
            / rs.iter().map(|r| (r.triangles as f64).powi(2)).sum::<f64>();
        let dev = rs.iter().map(|r| (r.time_median_s / (k * r.triangles as f64) - 1.0).abs()).fold(0.0, f64::max);
        worst = worst.max(dev);
        parts.push(format!(
            "{e}: {:.3} us per triangle, largest deviation {:.0} % ({})",
            1e6 * k,
            100.0 * dev,
            rs.iter().map(|r| format!("{} {} s", r.triangles, fmt_s(r.time_median_s))).collect::<Vec<_>>().join(", ")
        ));
    }
    out.push(if parts.is_empty() {
        Claim { number: 6, statement: "(implicit) time without a test grows linearly with the triangle count", verdict: Verdict::NotEvaluated, evidence: "fewer than two meshes".into(), why: String::new() }
    } else {
        Claim {
            number: 6,
            statement: "(implicit) time without a test grows linearly with the triangle count",
            verdict: if worst <= 0.15 { Verdict::Holds } else if worst <= 0.35 { Verdict::HoldsInPart } else { Verdict::DoesNotHold },
            evidence: parts.join("; "),
            why: "a proportional fit (time = k x triangles) per experiment; 'linear' is read as every mesh within 15 % of the fit. Deviations come from how much of each image the mesh covers, which changes the secondary and shadow rays".into(),
        }
    });
    out
}

pub fn claims_md(rows: &[SummaryRow]) -> String {
    let mut s = String::from(
        "# The paper's claims, checked\n\nEach conclusion of the paper with our numbers from this run and a verdict. Ratios are median render time with the test over median time without it, on the same mesh, scene and machine.\n\n",
    );
    for c in claims(rows) {
        let _ = writeln!(s, "## {}. {}\n\n**Verdict: {}.** {}\n", c.number, c.statement, c.verdict.text(), c.evidence);
        if !c.why.is_empty() {
            let _ = writeln!(s, "Why: {}\n", c.why);
        }
    }
    s.push_str(&cost_model_md(rows));
    s
}

/// The cost model's section: predicted against measured ratio for every scalar brute-force cell
/// that has per-test costs (see `tracer::calibrate` and the `cost_*` columns of summary.csv).
pub fn cost_model_md(rows: &[SummaryRow]) -> String {
    let cells: Vec<&SummaryRow> =
        rows.iter().filter(|r| r.predicted_ratio.is_some() && r.mode != r.reference).collect();
    if cells.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "## Cost model

Each scalar brute-force cell's ratio to `none` predicted from per-test costs and the cell's exact counters: `(c_pred x cull tests + c_full' x full tests) / (c_full x full tests of none)`. The costs are measured on the cell's own mesh and primary rays, on one thread, after its timed rounds: `c_pred` is the predicate per triangle, `c_full` Möller–Trumbore on every triangle (what `none` pays), `c_full'` Möller–Trumbore on exactly the triangles that passed the predicate. The model leaves out everything but the mesh tests (shading, the spheres and the floor, ray set-up), so it predicts the mesh part of the time.\n\n| experiment | mesh | mode | c_pred ns | c_full ns | c_full' ns | full tests kept | predicted | measured | measured / predicted |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let f = |x: Option<f64>| x.map(|v| format!("{v:.2}")).unwrap_or_else(|| "-".into());
    let mut errs = Vec::new();
    for r in &cells {
        let p = r.predicted_ratio.unwrap_or(f64::NAN);
        errs.push(r.ratio_vs_ref / p);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.3} % | {:.3} | {:.3} | {:.2} |",
            r.experiment,
            r.mesh,
            r.mode,
            f(r.cost_pred_ns),
            f(r.cost_full_ns),
            f(r.cost_full_after_pass_ns),
            100.0 * r.tests_ratio_vs_ref,
            p,
            r.ratio_vs_ref,
            r.ratio_vs_ref / p
        );
    }
    let lo = errs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = errs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(s, "\nMeasured over predicted: {lo:.2} to {hi:.2} over {} cells.\n", cells.len());
    // What the model says about the paper's two findings, from this run's costs.
    let range = |kind: &str, form: Option<&str>| {
        let v: Vec<f64> = cells
            .iter()
            .filter(|r| r.mode_kind == kind && (form.is_none() || r.angle_form.as_deref() == form))
            .filter_map(|r| Some(r.cost_pred_ns? / r.cost_full_ns?))
            .collect();
        (!v.is_empty()).then(|| {
            (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        })
    };
    if let Some((a, b)) = range("distance", None) {
        let _ = writeln!(
            s,
            "Distance comparison: it keeps well under 1 % of the full tests, so its ratio is close to `c_pred / c_full`, the price of the predicate against a full test, here {a:.2} to {b:.2}; both are per-triangle costs, which is why the paper's 43 % is nearly the same on every mesh.\n"
        );
    }
    if let Some((a, b)) = range("angle", Some("acos")) {
        let _ = writeln!(
            s,
            "Angle comparison (the paper's acos form): `c_pred / c_full` is {a:.2} to {b:.2} here, and the share of full tests it keeps (at `c_full'` each, see the column above) comes on top, growing with the angle.\n"
        );
    }
    s
}

fn manifest_md(m: &Manifest) -> String {
    format!(
        "| | |\n|---|---|\n| commit | `{}`{} |\n| cullbench | {} ({} build, target features {}) |\n| rustc | {} |\n| CPU | {} ({} cores, {} threads used) |\n| experiment | `{}` (sha256 `{}`) |\n| command | `{}` |\n| started / finished | {} / {} |\n",
        m.commit,
        if m.dirty { " (dirty)" } else { "" },
        m.cullbench_version,
        m.profile,
        m.target_features.join(", "),
        m.rustc,
        m.cpu_model,
        m.cores,
        m.threads,
        m.experiment_file,
        &m.experiment_sha256.get(..16).unwrap_or(""),
        m.command_line,
        m.started,
        m.finished
    )
}

/// A Markdown grid of modes by meshes; `cell` writes one cell's contents (None: no such cell).
fn grid(g: &Group, cell: impl Fn(&SummaryRow) -> Option<String>) -> String {
    let meshes = distinct(g.rows.iter().map(|r| r.mesh.clone()));
    let modes = distinct(g.rows.iter().map(|r| r.mode.clone()));
    let mut s = String::from("| mode |");
    for m in &meshes {
        let _ = write!(s, " {m} |");
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(meshes.len()));
    s.push('\n');
    for mode in &modes {
        let _ = write!(s, "| {mode} |");
        for m in &meshes {
            match g.rows.iter().find(|r| &r.mesh == m && &r.mode == mode).and_then(&cell) {
                Some(c) => {
                    let _ = write!(s, " {c} |");
                }
                None => s.push_str(" - |"),
            }
        }
        s.push('\n');
    }
    s
}

/// Image grid: each cell the render (and the diff heatmap when corrupted).
fn image_grid(g: &Group) -> String {
    grid(g, |r| {
        let mut c = format!("![{} {}]({}{})", r.mesh, r.mode, g.prefix, r.image);
        if !r.diff_image.is_empty() {
            let _ = write!(c, " ![diff]({}{})", g.prefix, r.diff_image);
        }
        Some(c)
    })
}

/// Per-pixel test heatmaps, with the share of the reference's tests that remain.
fn tests_grid(g: &Group) -> String {
    grid(g, |r| {
        (!r.tests_image.is_empty())
            .then(|| format!("![tests]({}{}) {:.1} %", g.prefix, r.tests_image, 100.0 * r.tests_ratio_vs_ref))
    })
}

/// Where the BVH overtakes each brute-force mode: the smallest mesh at which it is faster.
fn crossover_md(rows: &[SummaryRow]) -> String {
    let sizes = {
        let mut v = distinct(rows.iter().map(|r| r.triangles));
        v.sort();
        v
    };
    let time = |mode: &str, t: u64| rows.iter().find(|r| r.mode == mode && r.triangles == t).map(|r| r.time_median_s);
    let mut s = String::new();
    for brute in distinct(rows.iter().filter(|r| r.mode_kind != "bvh").map(|r| r.mode.clone())) {
        let first = sizes.iter().find(|&&t| matches!((time("bvh", t), time(&brute, t)), (Some(b), Some(x)) if b < x));
        match first {
            Some(t) => {
                let (b, x) = (time("bvh", *t).unwrap_or(0.0), time(&brute, *t).unwrap_or(0.0));
                if Some(t) == sizes.first() {
                    let _ = writeln!(
                        s,
                        "- bvh is faster than {brute} at every size of this run, already at {t} triangles ({b:.4} s against {x:.4} s): the crossover lies below the smallest mesh."
                    );
                } else {
                    let _ = writeln!(s, "- bvh overtakes {brute} at {t} triangles ({b:.4} s against {x:.4} s).");
                }
            }
            None => {
                let _ = writeln!(s, "- bvh is not faster than {brute} on any mesh of this run.");
            }
        }
    }
    s
}

/// Writes tables, claims, plots and REPORT.md for one or more experiments into `dir`.
pub fn write_outputs(dir: &Path, title: &str, groups: &[Group], manifests: &[Manifest]) -> Result<()> {
    let plots_dir = dir.join("plots");
    std::fs::create_dir_all(&plots_dir)?;
    let all: Vec<SummaryRow> = groups.iter().flat_map(|g| g.rows.iter().cloned()).collect();
    let mut report = format!("# {title}\n\n");
    let _ = writeln!(
        report,
        "Reproduction of the paper's brute-force ray tracing experiments by cullbench. Files in this folder: `summary.csv` (one row per cell) and `raw.csv` (every timing sample) per experiment, the tables below as Markdown and CSV, [claims.md](claims.md), plots in `plots/` (SVG and PNG) and renders in `images/`.\n"
    );
    for (i, m) in manifests.iter().enumerate() {
        if i == 0 {
            report.push_str("## Machine and build\n\n");
        }
        let _ = writeln!(report, "{}", manifest_md(m));
    }
    let warnings: Vec<String> = all
        .iter()
        .filter(|r| !r.warnings.is_empty())
        .map(|r| format!("- {} {}: {}", r.mesh, r.mode, r.warnings))
        .collect();
    for g in groups {
        let (md, csv) = table_md(g);
        write_atomic(&dir.join(format!("{}.md", g.name)), md.as_bytes())?;
        write_atomic(&dir.join(format!("{}_table.csv", g.name)), csv.as_bytes())?;
        let stem = format!("{}_time_bars", g.name);
        plots::time_bars(&plots_dir, &stem, &format!("{}: median render time per mesh and mode", g.name), g.rows)?;
        let _ = writeln!(report, "## {}\n\n{}\n", g.name, md.lines().skip(2).collect::<Vec<_>>().join("\n"));
        let _ = writeln!(report, "![{} times](plots/{stem}.png)\n", g.name);
        if distinct(g.rows.iter().filter_map(|r| r.angle_deg.map(f32::to_bits))).len() >= 6 {
            let stem = format!("{}_angle_sweep", g.name);
            plots::angle_sweep(&plots_dir, &stem, g.rows)?;
            let _ = writeln!(report, "![{} angle sweep](plots/{stem}.png)\n", g.name);
        }
        if distinct(g.rows.iter().map(|r| r.triangles)).len() >= 4 {
            let stem = format!("{}_scaling", g.name);
            plots::scaling(&plots_dir, &stem, g.rows)?;
            let _ = writeln!(report, "![{} scaling](plots/{stem}.png)\n\n{}", g.name, crossover_md(g.rows));
        }
        let _ = writeln!(
            report,
            "### Renders ({})\n\nEach mode's image; a corrupted cell also shows its difference from the reference (black = identical).\n\n{}\n",
            g.name,
            image_grid(g)
        );
        let _ = writeln!(
            report,
            "### Where each mode saves work ({})\n\nFull triangle tests per pixel, on one scale per mesh (the reference's busiest pixel is white); the number is the share of the reference's tests that remain.\n\n{}\n",
            g.name,
            tests_grid(g)
        );
    }
    plots::ratio_vs_paper(&plots_dir, "ratio_vs_paper", &all)?;
    plots::tests_vs_time(&plots_dir, "tests_vs_time", &all)?;
    if plots_dir.join("ratio_vs_paper.png").exists() {
        report.push_str("## Our ratios against the paper's\n\n![ratio vs paper](plots/ratio_vs_paper.png)\n\n");
    }
    report.push_str("## Triangle tests against time\n\n![tests vs time](plots/tests_vs_time.png)\n\n");
    let claims = claims_md(&all);
    write_atomic(&dir.join("claims.md"), claims.as_bytes())?;
    report.push_str("## The paper's claims\n\n");
    for c in crate::outputs::claims(&all) {
        let _ = writeln!(report, "{}. {}: **{}**. {}", c.number, c.statement, c.verdict.text(), c.evidence);
    }
    report.push_str("\nDetails and reasons in [claims.md](claims.md).\n\n## Measurement warnings\n\n");
    if warnings.is_empty() {
        report.push_str("None.\n");
    } else {
        report.push_str(&warnings.join("\n"));
        report.push('\n');
    }
    write_atomic(&dir.join("REPORT.md"), report.as_bytes())?;
    Ok(())
}

/// Outputs of a single run folder.
pub fn write_experiment_outputs(
    dir: &Path,
    name: &str,
    description: &str,
    rows: &[SummaryRow],
    manifest: &Manifest,
) -> Result<()> {
    let g = Group { name, description, rows, prefix: String::new() };
    write_outputs(dir, &format!("cullbench: {name}"), &[g], std::slice::from_ref(manifest))
}
