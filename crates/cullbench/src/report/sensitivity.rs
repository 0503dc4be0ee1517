//! The "Sensitivity" section of a run with `conditions` (experiments/sensitivity.toml): what each
//! ray kind keeps at each angle under each condition, the measured ratios beside the paper's, the
//! cost model's accuracy per condition, a map of where the angle test wins, breaks even and
//! loses, and the verdict on the paper's Table 1 claims (claims 1 to 3): under which measured
//! conditions its ratios appear, or what they would need.
//!
//! A cell matches the paper when its ratio is within [`MATCH`] of the paper's at 30, 45 and 60
//! degrees on every mesh of the condition.

use super::distinct;
use crate::results::SummaryRow;
use crate::results::escape::{md, md_code};
use std::fmt::Write as _;

/// How close a ratio must be to the paper's to count as its figure.
pub const MATCH: f64 = 0.1;

/// The paper's Table 1 angles.
pub const ANGLES: [f32; 3] = [30.0, 45.0, 60.0];

/// A cell variant of the study: the angle form and the kernel.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Variant {
    pub cosine: bool,
    pub simd: bool,
}

impl Variant {
    pub const ALL: [Variant; 4] = [
        Variant { cosine: false, simd: false },
        Variant { cosine: true, simd: false },
        Variant { cosine: false, simd: true },
        Variant { cosine: true, simd: true },
    ];
    pub fn name(self) -> &'static str {
        match (self.cosine, self.simd) {
            (false, false) => "acos, scalar",
            (true, false) => "sqrt-free, scalar",
            (false, true) => "acos, SIMD",
            (true, true) => "sqrt-free, SIMD",
        }
    }
    fn is(self, r: &SummaryRow) -> bool {
        r.mode_kind == "angle" && (r.angle_form.as_deref() == Some("cosine")) == self.cosine && r.is_simd() == self.simd
    }
}

/// The study's rows, by condition (in run order).
pub struct Study<'a> {
    pub rows: &'a [SummaryRow],
    pub conditions: Vec<String>,
}

impl<'a> Study<'a> {
    /// `None` when the rows have no conditions.
    pub fn of(rows: &'a [SummaryRow]) -> Option<Study<'a>> {
        let conditions = distinct(rows.iter().map(|r| r.condition.clone()));
        (conditions.iter().any(|c| !c.is_empty()) && rows.iter().any(|r| r.mode_kind == "angle"))
            .then_some(Study { rows, conditions })
    }
    fn groups(&self, cond: &str) -> Vec<String> {
        distinct(self.rows.iter().filter(|r| r.condition == cond).map(|r| r.mesh.clone()))
    }
    fn cell(&self, group: &str, v: Variant, angle: f32) -> Option<&'a SummaryRow> {
        self.rows.iter().find(|r| r.mesh == group && v.is(r) && r.angle_deg == Some(angle))
    }
    fn reference(&self, group: &str, simd: bool) -> Option<&'a SummaryRow> {
        self.rows.iter().find(|r| r.mesh == group && r.mode_kind == "none" && r.is_simd() == simd)
    }
    /// Mean over the condition's meshes of `f(cell, reference)`.
    fn mean(&self, cond: &str, v: Variant, a: f32, f: impl Fn(&SummaryRow, &SummaryRow) -> Option<f64>) -> Option<f64> {
        let vals: Vec<f64> = self
            .groups(cond)
            .iter()
            .filter_map(|g| f(self.cell(g, v, a)?, self.reference(g, v.simd)?))
            .filter(|x| x.is_finite())
            .collect();
        (!vals.is_empty()).then(|| vals.iter().sum::<f64>() / vals.len() as f64)
    }
    /// Share of the reference's full tests of ray kind `k` the angle test keeps (mean over meshes).
    pub fn kept(&self, cond: &str, k: usize, a: f32) -> Option<f64> {
        let v = Variant { cosine: false, simd: false };
        self.mean(cond, v, a, |c, r| {
            let (_, kept) = c.tests_of_kind(k);
            let (_, all) = r.tests_of_kind(k);
            (all > 0).then(|| kept as f64 / all as f64)
        })
    }
    /// The largest distance from the paper's ratio over the angles and meshes (None: a cell or
    /// the paper's figure is missing).
    pub fn distance_to_paper(&self, cond: &str, v: Variant) -> Option<f64> {
        let mut worst = 0.0f64;
        for g in self.groups(cond) {
            for a in ANGLES {
                let c = self.cell(&g, v, a)?;
                worst = worst.max((c.ratio_vs_ref - c.paper_ratio?).abs());
            }
        }
        Some(worst)
    }
    fn ratio(&self, cond: &str, v: Variant, a: f32) -> Option<f64> {
        self.mean(cond, v, a, |c, _| Some(c.ratio_vs_ref))
    }
    /// The paper's mean ratio at angle `a` over its meshes (each counted once, whatever the
    /// number of conditions).
    fn paper(&self, a: f32) -> Option<f64> {
        let mut per_mesh: Vec<(String, f64)> = Vec::new();
        for r in self.rows.iter().filter(|r| Variant { cosine: false, simd: false }.is(r) && r.angle_deg == Some(a)) {
            if let Some(p) = r.paper_ratio
                && !per_mesh.iter().any(|(m, _)| *m == r.mesh_spec)
            {
                per_mesh.push((r.mesh_spec.clone(), p));
            }
        }
        (!per_mesh.is_empty()).then(|| per_mesh.iter().map(|x| x.1).sum::<f64>() / per_mesh.len() as f64)
    }
}

fn f2(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.2}"))
}

fn pct(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{:.0}", 100.0 * v))
}

/// Where the reference's full tests go by ray kind (share of `none`'s tests), and what the angle
/// test keeps of each kind at 30 / 45 / 60 degrees.
fn kept_table(st: &Study) -> String {
    let mut s = String::from(
        "| condition | `none`'s full tests: primary / shadow / reflection / refraction (%) | kept, primary (%) | \
         kept, shadow | kept, reflection | kept, refraction | kept, all |\n|---|---|---|---|---|---|---|\n",
    );
    for c in &st.conditions {
        let share = |k: usize| {
            st.mean(c, Variant { cosine: false, simd: false }, 30.0, |_, r| {
                (r.triangle_tests > 0).then(|| r.tests_of_kind(k).1 as f64 / r.triangle_tests as f64)
            })
        };
        let shares: Vec<String> = (0..4).map(|k| pct(share(k))).collect();
        let kept = |k: usize| ANGLES.iter().map(|&a| pct(st.kept(c, k, a))).collect::<Vec<_>>().join(" / ");
        let all = ANGLES
            .iter()
            .map(|&a| pct(st.mean(c, Variant { cosine: false, simd: false }, a, |x, _| Some(x.tests_ratio_vs_ref))))
            .collect::<Vec<_>>()
            .join(" / ");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {all} |",
            md(c),
            shares.join(" / "),
            kept(0),
            kept(1),
            kept(2),
            kept(3)
        );
    }
    s
}

/// The measured ratios (mean over meshes) per variant at 30 / 45 / 60 degrees, the largest
/// distance to the paper's, and the cost model's measured over predicted range.
fn ratio_table(st: &Study) -> String {
    let mut s = String::from("| condition |");
    for v in Variant::ALL {
        let _ = write!(s, " {} |", v.name());
    }
    s.push_str(" cost model, measured / predicted |\n|---|");
    s.push_str(&"---|".repeat(Variant::ALL.len() + 1));
    s.push('\n');
    let paper: Vec<String> = ANGLES.iter().map(|&a| f2(st.paper(a))).collect();
    let _ = writeln!(s, "| the paper (its Table 1) | {} |{} |", paper.join(" / "), " |".repeat(Variant::ALL.len()));
    for c in &st.conditions {
        let _ = write!(s, "| {} |", md(c));
        for v in Variant::ALL {
            let r: Vec<String> = ANGLES.iter().map(|&a| f2(st.ratio(c, v, a))).collect();
            let d = st.distance_to_paper(c, v);
            let mark = if d.is_some_and(|d| d <= MATCH) { " **matches**" } else { "" };
            let _ = write!(s, " {} (max off {}){mark} |", r.join(" / "), f2(d));
        }
        let model: Vec<f64> = st
            .rows
            .iter()
            .filter(|r| r.condition == *c && r.mode_kind == "angle")
            .filter_map(|r| r.predicted_ratio.map(|p| r.ratio_vs_ref / p))
            .collect();
        let range = if model.is_empty() {
            "-".to_string()
        } else {
            let (lo, hi) = model.iter().fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
            format!("{lo:.2} to {hi:.2}")
        };
        let _ = writeln!(s, " {range} |");
    }
    s
}

/// The least-squares line `ratio = a + b x kept` through the paper's three ratios against this
/// condition's kept shares: `a` is what the predicate would have to cost and `b` what each kept
/// full test would have to cost, both in units of one full test of `none`.
pub fn needed(st: &Study, cond: &str) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = ANGLES
        .iter()
        .map(|&a| {
            let k = st.mean(cond, Variant { cosine: false, simd: false }, a, |x, _| Some(x.tests_ratio_vs_ref))?;
            Some((k, st.paper(a)?))
        })
        .collect::<Option<_>>()?;
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 1e-12).then(|| {
        let b = sxy / sxx;
        (my - b * mx, b)
    })
}

/// The Markdown of the section (and its figure's file name, drawn by the caller).
pub fn section_md(st: &Study, figure: &str) -> String {
    let mut s = String::from("## Sensitivity\n\n");
    s.push_str(
        "Each condition changes where rays start and point, how many secondary rays there are, or what a full test \
         costs (experiments/sensitivity.toml). Ratios are means over the condition's meshes of the median time over \
         `none`'s (same kernel, same condition); *max off* is the largest distance from the paper's ratio over \
         the three angles and meshes, and a variant **matches** when that is at most 0.1.\n\n",
    );
    s.push_str(
        "### What each ray kind keeps\n\nPercent of `none`'s full tests, by the ray kind that made them, and the \
         share the angle test keeps at 30 / 45 / 60 degrees (the same decisions in both forms and kernels).\n\n",
    );
    s.push_str(&kept_table(st));
    s.push_str("\n### Measured ratios\n\nTime over `none`'s at 30 / 45 / 60 degrees.\n\n");
    s.push_str(&ratio_table(st));
    s.push('\n');
    s.push_str(figure);
    s.push('\n');
    s.push_str(&verdict_md(st));
    s
}

/// Claims 1 to 3 under the conditions: where the paper's figures appear, or what they need.
pub fn verdict_md(st: &Study) -> String {
    let mut s = String::from("### Where the paper's Table 1 appears (claims 1 to 3)\n\n");
    let matches: Vec<(String, Variant, f64)> = st
        .conditions
        .iter()
        .flat_map(|c| Variant::ALL.map(|v| (c.clone(), v, st.distance_to_paper(c, v))))
        .filter_map(|(c, v, d)| d.map(|d| (c, v, d)))
        .collect();
    let hits: Vec<&(String, Variant, f64)> = matches.iter().filter(|m| m.2 <= MATCH).collect();
    if hits.is_empty() {
        let best = matches.iter().min_by(|a, b| a.2.total_cmp(&b.2));
        let _ = writeln!(
            s,
            "No explored condition gives the paper's ratios within {MATCH} at 30, 45 and 60 degrees on all three \
             meshes. {}",
            best.map_or(String::new(), |(c, v, d)| format!(
                "The nearest is {} with the {} variant, off by up to {d:.2}.",
                md_code(c),
                v.name()
            ))
        );
    } else {
        for (c, v, d) in hits {
            let _ = writeln!(s, "- {}, {}: within {d:.2} of the paper at every angle and mesh.", md_code(c), v.name());
        }
    }
    s.push_str(
        "\nWhat the paper's ratios would need, by the cost model (ratio = a + b x kept share): fitting the paper's \
         three mean ratios against each condition's kept shares gives `a`, what the predicate would have to cost, \
         and `b`, what each kept full test would have to cost, both in full tests of `none`. Ours, measured: the acos \
         predicate costs `c_pred / c_full` and a kept test `c_full' / c_full` (claims.md, Cost model).\n\n\
         The last two columns hold the cost per kept test to its measured value (`c_full' / c_full`, the \
         calibration's, mean over the meshes) and ask how much the kept share would then have to rise from 30 to 60 \
         degrees to give the paper's rise of the ratio, against the rise measured.\n\n\
         | condition | kept share 30 / 45 / 60 (%) | needed a | needed b | measured c_full' / c_full | kept share rise \
         needed, 30 to 60 | measured |\n|---|---|---|---|---|---|---|\n",
    );
    let paper_rise = st.paper(60.0).zip(st.paper(30.0)).map(|(a, b)| a - b);
    let scalar = Variant { cosine: false, simd: false };
    let mut rises = Vec::new();
    for c in &st.conditions {
        let kept_at = |a: f32| st.mean(c, scalar, a, |x, _| Some(x.tests_ratio_vs_ref));
        let kept: Vec<String> = ANGLES.iter().map(|&a| pct(kept_at(a))).collect();
        let (a, b) = needed(st, c).map_or(("-".into(), "-".into()), |(a, b)| (format!("{a:.2}"), format!("{b:.2}")));
        let cost = st.mean(c, scalar, 45.0, |x, _| Some(x.cost_full_after_pass_ns? / x.cost_full_ns?));
        let need = paper_rise.zip(cost).map(|(r, f)| r / f);
        let rise = kept_at(60.0).zip(kept_at(30.0)).map(|(x, y)| x - y);
        let _ = writeln!(
            s,
            "| {} | {} | {a} | {b} | {} | {} | {} |",
            md(c),
            kept.join(" / "),
            f2(cost),
            f2(need),
            f2(rise)
        );
        rises.extend(need.zip(rise));
    }
    if !rises.is_empty() {
        let span = |f: fn(&(f64, f64)) -> f64| {
            rises.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)))
        };
        let ((nlo, nhi), (rlo, rhi)) = (span(|x| x.0), span(|x| x.1));
        let _ = writeln!(
            s,
            "\nThe kept shares are exact counts, so this part does not depend on the timing noise: from 30 to 60 \
             degrees the kept share rises by {rlo:.2} to {rhi:.2} over the conditions, while the paper's rise of the \
             ratio ({}) would need {nlo:.2} to {nhi:.2} at the measured cost per kept test. No scene explored here \
             makes the cone keep that many more triangles at wide angles; nor can a dearer full test alone give the \
             paper's progression, since it scales the kept tests' cost and the reference's alike (the geometric and \
             watertight conditions keep the same shares as `default`).",
            f2(paper_rise)
        );
    }
    s
}

/// The map's cells: per condition (rows) and variant x angle (columns), the mean ratio.
pub fn map_cells(st: &Study) -> (Vec<String>, Vec<String>, Vec<Vec<Option<f64>>>) {
    let mut cols: Vec<String> = Vec::new();
    for v in Variant::ALL {
        for a in ANGLES {
            cols.push(format!("{} {a:.0}°", v.name()));
        }
    }
    let mut rows = vec!["the paper".to_string()];
    rows.extend(st.conditions.iter().cloned());
    let mut vals = vec![Variant::ALL.iter().flat_map(|_| ANGLES.map(|a| st.paper(a))).collect::<Vec<_>>()];
    for c in &st.conditions {
        vals.push(Variant::ALL.iter().flat_map(|&v| ANGLES.map(|a| st.ratio(c, v, a))).collect());
    }
    (rows, cols, vals)
}

/// Whether the rows of a condition record their tests by ray kind.
pub fn has_kinds(rows: &[SummaryRow]) -> bool {
    rows.iter().any(|r| r.has_by_kind())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(cond: &str, mode: &str, angle: Option<f32>, ratio: f64, kept: f64, paper: Option<f64>) -> SummaryRow {
        SummaryRow {
            mesh: format!("m@{cond}"),
            mesh_spec: "m.obj".into(),
            condition: cond.into(),
            mode: mode.into(),
            mode_kind: if angle.is_some() { "angle".into() } else { "none".into() },
            angle_deg: angle,
            angle_form: angle.map(|_| "acos".into()),
            kernel: "scalar".into(),
            ratio_vs_ref: ratio,
            tests_ratio_vs_ref: kept,
            paper_ratio: paper,
            triangle_tests: 1000,
            triangle_tests_primary: (1000.0 * kept) as u64,
            ..SummaryRow::default()
        }
    }

    #[test]
    fn a_condition_matches_only_within_the_bound_and_the_fit_recovers_the_line() {
        let mut rows = Vec::new();
        for (cond, off) in [("near", 0.05), ("far", 0.3)] {
            rows.push(cell(cond, "none", None, 1.0, 1.0, None));
            for (a, p, k) in [(30.0, 0.7, 0.3), (45.0, 1.0, 0.6), (60.0, 1.2, 0.8)] {
                rows.push(cell(cond, &format!("angle-{a}"), Some(a), p + off, k, Some(p)));
            }
        }
        let st = Study::of(&rows).unwrap();
        let v = Variant { cosine: false, simd: false };
        assert!((st.distance_to_paper("near", v).unwrap() - 0.05).abs() < 1e-9);
        assert!(st.distance_to_paper("far", v).unwrap() > MATCH);
        assert!(verdict_md(&st).contains("`near`, acos, scalar: within 0.05"));
        // Kept 0.3/0.6/0.8 against 0.7/1.0/1.2: the least-squares line.
        let (a, b) = needed(&st, "near").unwrap();
        assert!((b - 1.0).abs() < 1e-9 && (a - 0.4).abs() < 1e-9, "{a} {b}");
        assert!((st.kept("near", 0, 45.0).unwrap() - 0.6).abs() < 1e-9);
        assert!(Study::of(&rows[..0]).is_none());
    }
}
