//! The figures of a run, in the grammar of [`super::grammar`] and the sizes of [`super::figure`]:
//! small multiples (one panel per mesh) of ratios and times, our ratios against the paper's,
//! triangle tests against time, the angle sweep, the scaling curve, and the colour scales of the
//! heatmaps. Each returns whether it wrote a figure (some need cells a run may not have).

use super::distinct;
use super::figure::{
    COLUMN_IN, Entry, PAGE_IN, Shape, draw_marks, err, figure, fmt_axis, font, legend_height_in, legend_strip, pt, ptu,
};
use super::grammar::{self, Family, KernelMark, color, variant, variant_title, variants, wants_log};
use crate::results::SummaryRow;
use anyhow::Result;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// A cell's value with its interval (value, low, high).
type Valued = Option<(f64, f64, f64)>;
/// A cell's value with an optional interval.
type WithInterval = (f64, Option<(f64, f64)>);
/// A colour ramp: t in [0, 1] to RGB.
type Ramp<'a> = &'a dyn Fn(f64) -> [u8; 3];

/// One point of a dot panel: its row (0 = top variant), value, interval, colour and mark.
struct Dot {
    row: usize,
    x: f64,
    lo: f64,
    hi: f64,
    color: RGBColor,
    mark: KernelMark,
}

/// A row of panels sharing one x axis: a quantity, one panel per mesh.
struct PanelRow {
    heading: String,
    x_desc: String,
    /// Variant titles, top to bottom.
    cats: Vec<String>,
    /// (mesh, dots) per panel.
    panels: Vec<(String, Vec<Dot>)>,
    /// A vertical reference line (ratio 1).
    ref_x: Option<f64>,
}

/// One line of panels in a figure: its row, the row's x range (low, high, log), the index of its
/// first panel, and whether it is the row's first line (which carries the heading).
type FigureLine<'a> = (&'a PanelRow, (f64, f64, bool), usize, bool);

/// Panels per figure row: more meshes wrap into further rows sharing the axis.
const MAX_COLS: usize = 4;

impl PanelRow {
    fn range(&self) -> (f64, f64, bool) {
        let vals = self.panels.iter().flat_map(|(_, d)| d.iter()).flat_map(|d| [d.x, d.lo, d.hi]);
        let (mut lo, mut hi) = vals
            .chain(self.ref_x)
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        if !lo.is_finite() {
            (lo, hi) = (0.1, 1.0);
        }
        let log = wants_log(lo, hi);
        if log { (lo / 1.5, hi * 1.5, true) } else { (0.0, hi * 1.08, false) }
    }
}

/// Vertical offset of a kernel's marker inside its variant's row.
fn offset(m: KernelMark) -> f64 {
    match m {
        KernelMark::Scalar => 0.25,
        KernelMark::Simd => -0.25,
        _ => 0.0,
    }
}

fn dot_panel<DB: DrawingBackend, X>(
    area: &DrawingArea<DB, Shift>,
    xspec: X,
    row: &PanelRow,
    k: usize,
    labels: bool,
    desc: bool,
) -> Result<()>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
{
    let n = row.cats.len();
    let (mesh, dots) = &row.panels[k];
    let cats = row.cats.clone();
    let mut chart = ChartBuilder::on(area)
        .caption(mesh, font(7.5))
        .margin_right(pt(6.0) as i32)
        .margin_top(pt(2.0) as i32)
        .x_label_area_size(pt(20.0) as i32)
        .y_label_area_size(if labels { pt(78.0) as i32 } else { pt(4.0) as i32 })
        .build_cartesian_2d(xspec, -0.5f64..n as f64 - 0.5)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n + 1)
        .y_label_formatter(&move |y| {
            let i = y.round();
            if labels && (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < n {
                cats[n - 1 - i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_labels(5)
        .x_label_formatter(&fmt_axis)
        .x_desc(if desc { row.x_desc.as_str() } else { "" })
        .max_light_lines(1)
        .label_style(font(6.5))
        .axis_desc_style(font(7.0))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)?;
    if let Some(x) = row.ref_x {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x, -0.5), (x, n as f64 - 0.5)],
                RGBColor(120, 120, 120).stroke_width(ptu(0.6)),
            )))
            .map_err(err)?;
    }
    let y = |d: &Dot| (n - 1 - d.row) as f64 + offset(d.mark);
    chart
        .draw_series(
            dots.iter()
                .filter(|d| d.hi > d.lo)
                .map(|d| PathElement::new(vec![(d.lo, y(d)), (d.hi, y(d))], d.color.stroke_width(ptu(0.9)))),
        )
        .map_err(err)?;
    let marks: Vec<_> = dots.iter().map(|d| ((d.x, y(d)), d.mark.shape(), d.color)).collect();
    draw_marks(&mut chart, &marks, pt(2.2) as i32)?;
    Ok(())
}

/// A figure of panel rows (one panel per mesh, at most [`MAX_COLS`] per line, wrapping), with
/// its legend strip below. Panels of one row share their x axis.
fn dot_figure(dir: &Path, stem: &str, rows: &[PanelRow], entries: &[Entry]) -> Result<bool> {
    if rows.iter().all(|r| r.panels.is_empty()) {
        return Ok(false);
    }
    // Each row's range, then its panels cut into lines of at most MAX_COLS.
    let lines: Vec<FigureLine> = rows
        .iter()
        .flat_map(|r| {
            let range = r.range();
            (0..r.panels.len().div_ceil(MAX_COLS)).map(move |k| (r, range, k * MAX_COLS, k == 0))
        })
        .collect();
    let ncols = rows.iter().map(|r| r.panels.len().min(MAX_COLS)).max().unwrap_or(1);
    let heights: Vec<f64> = lines
        .iter()
        .map(|(r, _, _, first)| {
            0.42 + 0.16 * r.cats.len() as f64 + if *first && !r.heading.is_empty() { 0.3 } else { 0.06 }
        })
        .collect();
    let leg = legend_height_in(entries, PAGE_IN);
    let total = heights.iter().sum::<f64>() + leg;
    figure!(dir, stem, (PAGE_IN, total), |root| {
        root.fill(&WHITE).map_err(err)?;
        let (body, legend_area) = root.split_vertically(super::figure::px(total - leg));
        let breaks: Vec<u32> = heights
            .iter()
            .scan(0.0, |acc, h| {
                *acc += h;
                Some(super::figure::px(*acc))
            })
            .collect();
        let line_areas = body.split_by_breakpoints(Vec::<u32>::new(), &breaks[..breaks.len() - 1]);
        for ((row, (lo, hi, log), start, first), area) in lines.iter().zip(&line_areas) {
            let area = if *first && !row.heading.is_empty() {
                area.margin(pt(4.0) as i32, 0, 0, 0).titled(&row.heading, font(8.0)).map_err(err)?
            } else {
                area.margin(pt(4.0) as i32, 0, 0, 0)
            };
            let (w, _) = area.dim_in_pixel();
            let label_w = pt(74.0) as u32;
            let col_w = (w - label_w) / ncols as u32;
            let end = (start + MAX_COLS).min(row.panels.len());
            let xs: Vec<u32> = (1..end - start).map(|k| label_w + col_w * k as u32).collect();
            for (j, panel) in area.split_by_breakpoints(&xs[..], Vec::<u32>::new()).iter().enumerate() {
                let k = start + j;
                if k >= end {
                    break;
                }
                let desc = j == (end - start) / 2 && end == row.panels.len();
                if *log {
                    dot_panel(panel, (*lo..*hi).log_scale(), row, k, j == 0, desc)?;
                } else {
                    dot_panel(panel, *lo..*hi, row, k, j == 0, desc)?;
                }
            }
        }
        legend_strip(&legend_area, entries)
    })?;
    Ok(true)
}

/// The variants of `rows` (titles) and each row's index among them.
fn cats_of(rows: &[&SummaryRow]) -> (Vec<String>, Vec<String>) {
    let v = variants(rows);
    (v.iter().map(|(k, _)| k.clone()).collect(), v.iter().map(|(_, r)| variant_title(r)).collect())
}

fn dots(rows: &[&SummaryRow], keys: &[String], value: impl Fn(&SummaryRow) -> Valued) -> Vec<Dot> {
    rows.iter()
        .filter_map(|r| {
            let row = keys.iter().position(|k| *k == variant(r))?;
            let (x, lo, hi) = value(r)?;
            Some(Dot { row, x, lo, hi, color: color(r), mark: KernelMark::of(r) })
        })
        .collect()
}

/// Small multiples of the time ratio to the reference: one panel per mesh, one row per variant,
/// our median with its 95 % interval per kernel, the paper's ratio (hollow diamond) on its modes.
///
/// Hierarchies (bvh, embree) are left out when they alone would stretch the axis past 10x (they
/// are 100 times faster; the times figure shows them), so the brute-force ratios stay readable.
pub fn ratios(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<bool> {
    let mut cells: Vec<&SummaryRow> =
        rows.iter().filter(|r| !r.is_reference() && Family::of(r) != Family::None).collect();
    let brute: Vec<&SummaryRow> =
        cells.iter().copied().filter(|r| KernelMark::of(r) != KernelMark::Hierarchy).collect();
    let (lo, hi) = bounds(brute.iter().flat_map(|r| [r.ratio_ci_low, r.ratio_ci_high]).chain([1.0]));
    if !brute.is_empty() && !wants_log(lo, hi) {
        cells = brute;
    }
    if cells.is_empty() {
        return Ok(false);
    }
    let (keys, cats) = cats_of(&cells);
    let mut panels = Vec::new();
    for mesh in distinct(cells.iter().map(|r| r.mesh.clone())) {
        let these: Vec<&SummaryRow> = cells.iter().copied().filter(|r| r.mesh == mesh).collect();
        let mut d = dots(&these, &keys, |r| Some((r.ratio_vs_ref, r.ratio_ci_low, r.ratio_ci_high)));
        for mut p in dots(&these, &keys, |r| r.paper_ratio.filter(|_| grammar::is_paper_mode(r)).map(|p| (p, p, p))) {
            p.mark = KernelMark::Paper;
            p.row = p.row.min(keys.len() - 1);
            d.push(p);
        }
        panels.push((mesh, d));
    }
    let reference = rows.first().map(|r| r.reference.clone()).unwrap_or_default();
    let row = PanelRow {
        heading: String::new(),
        x_desc: format!("time / time of {reference} (same kernel)"),
        cats,
        panels,
        ref_x: Some(1.0),
    };
    let mut marks = grammar::marks_of(&cells);
    if row.panels.iter().any(|(_, d)| d.iter().any(|x| x.mark == KernelMark::Paper)) {
        marks.push(KernelMark::Paper);
    }
    let entries = grammar::legend(&cells, &marks, false);
    dot_figure(dir, stem, &[row], &entries)
}

/// Small multiples of median render time (whiskers: fastest to slowest repetition), ours in the
/// first row, the paper's in the second (its modes only, its own axis: a 2009 machine).
pub fn times(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<bool> {
    let all: Vec<&SummaryRow> = rows.iter().collect();
    let (keys, cats) = cats_of(&all);
    let meshes = distinct(rows.iter().map(|r| r.mesh.clone()));
    let per_mesh = |f: &dyn Fn(&SummaryRow) -> Valued| -> Vec<(String, Vec<Dot>)> {
        meshes
            .iter()
            .map(|m| {
                let these: Vec<&SummaryRow> = all.iter().copied().filter(|r| &r.mesh == m).collect();
                (m.clone(), dots(&these, &keys, f))
            })
            .collect()
    };
    let ours = PanelRow {
        heading: "cullbench (this machine)".into(),
        x_desc: "median render time (s)".into(),
        cats: cats.clone(),
        panels: per_mesh(&|r| Some((r.time_median_s, r.time_min_s, r.time_max_s))),
        ref_x: None,
    };
    let mut figure_rows = vec![ours];
    let paper_rows: Vec<&SummaryRow> =
        all.iter().copied().filter(|r| grammar::is_paper_mode(r) && r.paper_time_s.is_some()).collect();
    let mut marks = grammar::marks_of(&all);
    if !paper_rows.is_empty() {
        let (pkeys, pcats) = cats_of(&paper_rows);
        let panels = meshes
            .iter()
            .map(|m| {
                let these: Vec<&SummaryRow> = paper_rows.iter().copied().filter(|r| &r.mesh == m).collect();
                let mut d = dots(&these, &pkeys, |r| r.paper_time_s.map(|p| (p, p, p)));
                d.iter_mut().for_each(|x| x.mark = KernelMark::Paper);
                (m.clone(), d)
            })
            .filter(|(_, d)| !d.is_empty())
            .collect();
        figure_rows.push(PanelRow {
            heading: "the paper (its modes only; its 2009 machine)".into(),
            x_desc: "render time (s)".into(),
            cats: pcats,
            panels,
            ref_x: None,
        });
        marks.push(KernelMark::Paper);
    }
    dot_figure(dir, stem, &figure_rows, &grammar::legend(&all, &marks, false))
}

/// The axes of every scatter and line panel: descriptions, short numbers, a faint grid.
fn axes<DB: DrawingBackend, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_desc: &str,
    y_desc: &str,
) -> Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&fmt_axis)
        .y_label_formatter(&fmt_axis)
        .max_light_lines(1)
        .label_style(font(6.5))
        .axis_desc_style(font(7.0))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(220, 220, 220))
        .draw()
        .map_err(err)
}

/// Draws points (with optional vertical intervals) on any chart.
fn scatter<DB: DrawingBackend, CT>(chart: &mut ChartContext<'_, DB, CT>, pts: &[Pt]) -> Result<()>
where
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    chart
        .draw_series(pts.iter().filter_map(|(x, _, iv, c, _)| {
            iv.map(|(a, b)| PathElement::new(vec![(*x, a), (*x, b)], c.stroke_width(ptu(0.8))))
        }))
        .map_err(err)?;
    let marks: Vec<_> = pts.iter().map(|(x, y, _, c, s)| ((*x, *y), *s, *c)).collect();
    draw_marks(chart, &marks, pt(2.2) as i32)?;
    Ok(())
}

type Pt = (f64, f64, Option<(f64, f64)>, RGBColor, Shape);

/// A one-column scatter with a legend strip below; log axes where values span more than 10x.
fn scatter_figure(
    dir: &Path,
    stem: &str,
    pts: &[Pt],
    (x_desc, y_desc): (&str, &str),
    diagonal: bool,
    entries: &[Entry],
) -> Result<bool> {
    if pts.is_empty() {
        return Ok(false);
    }
    let span = |f: &dyn Fn(&Pt) -> Vec<f64>| {
        pts.iter()
            .flat_map(f)
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)))
    };
    let (mut xl, mut xh) = span(&|p| vec![p.0]);
    let (mut yl, mut yh) = span(&|p| [p.1].into_iter().chain(p.2.iter().flat_map(|(a, b)| [*a, *b])).collect());
    if diagonal {
        (xl, xh) = (xl.min(yl), xh.max(yh));
        (yl, yh) = (xl, xh);
    }
    let (lx, ly) = (wants_log(xl, xh), wants_log(yl, yh));
    let pad = |lo: f64, hi: f64, log: bool| if log { (lo / 1.4, hi * 1.4) } else { (0.0, hi * 1.08) };
    let ((xl, xh), (yl, yh)) = (pad(xl, xh, lx), pad(yl, yh, ly));
    let leg = legend_height_in(entries, COLUMN_IN);
    let total = 2.6 + leg;
    macro_rules! draw {
        ($root:ident, $xs:expr, $ys:expr) => {{
            let mut chart = ChartBuilder::on(&$root)
                .margin(pt(6.0) as i32)
                .x_label_area_size(pt(22.0) as i32)
                .y_label_area_size(pt(30.0) as i32)
                .build_cartesian_2d($xs, $ys)
                .map_err(err)?;
            axes(&mut chart, x_desc, y_desc)?;
            if diagonal {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(xl, xl), (xh, xh)],
                        RGBColor(130, 130, 130).stroke_width(ptu(0.6)),
                    )))
                    .map_err(err)?;
            }
            scatter(&mut chart, pts)?;
        }};
    }
    figure!(dir, stem, (COLUMN_IN, total), |root| {
        root.fill(&WHITE).map_err(err)?;
        let (body, legend_area) = root.split_vertically(super::figure::px(2.6));
        match (lx, ly) {
            (true, true) => draw!(body, (xl..xh).log_scale(), (yl..yh).log_scale()),
            (true, false) => draw!(body, (xl..xh).log_scale(), yl..yh),
            (false, true) => draw!(body, xl..xh, (yl..yh).log_scale()),
            (false, false) => draw!(body, xl..xh, yl..yh),
        }
        legend_strip(&legend_area, entries)
    })?;
    Ok(true)
}

/// Our time ratio against the paper's, one point per cell that has a paper figure (the paper's
/// modes and the sqrt-free angle form, which decides as the paper's does), on the diagonal when equal.
pub fn ratio_vs_paper(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<bool> {
    let cells: Vec<&SummaryRow> =
        rows.iter().filter(|r| Family::of(r) != Family::None && r.paper_ratio.is_some()).collect();
    let pts: Vec<Pt> = cells
        .iter()
        .filter_map(|r| {
            // Dodged sideways by kernel (2 %), so the two kernels' points of one paper cell both show.
            let p = r.paper_ratio? * if r.is_simd() { 1.02 } else { 0.98 };
            Some((p, r.ratio_vs_ref, Some((r.ratio_ci_low, r.ratio_ci_high)), color(r), KernelMark::of(r).shape()))
        })
        .collect();
    let entries = grammar::legend(&cells, &grammar::marks_of(&cells), false);
    scatter_figure(dir, stem, &pts, ("the paper's ratio to none", "our ratio to none (95 % CI)"), true, &entries)
}

/// Full triangle tests against median render time, one point per cell.
pub fn tests_vs_time(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<bool> {
    let cells: Vec<&SummaryRow> = rows.iter().filter(|r| r.triangle_tests > 0).collect();
    let pts: Vec<Pt> = cells
        .iter()
        .map(|r| {
            (
                r.triangle_tests as f64,
                r.time_median_s,
                Some((r.time_min_s, r.time_max_s)),
                color(r),
                KernelMark::of(r).shape(),
            )
        })
        .collect();
    let entries = grammar::legend(&cells, &grammar::marks_of(&cells), false);
    scatter_figure(dir, stem, &pts, ("full triangle tests per render", "median render time (s)"), false, &entries)
}

/// One line of a line panel: points (each with its own colour, so angle shades show), the
/// line's colour, dash and marker.
struct Curve {
    pts: Vec<(f64, f64, RGBColor)>,
    /// Per point, its interval (drawn as a vertical whisker), if any.
    intervals: Vec<Option<(f64, f64)>>,
    color: RGBColor,
    mark: KernelMark,
}

fn curve_panel<DB: DrawingBackend, X, Y>(
    area: &DrawingArea<DB, Shift>,
    (xs, ys): (X, Y),
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    curves: &[Curve],
    hline: Option<(f64, f64, f64)>,
) -> Result<()>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, font(7.5))
        .margin(pt(4.0) as i32)
        .x_label_area_size(pt(20.0) as i32)
        .y_label_area_size(pt(30.0) as i32)
        .build_cartesian_2d(xs, ys)
        .map_err(err)?;
    axes(&mut chart, x_desc, y_desc)?;
    if let Some((x0, x1, y)) = hline {
        let st = RGBColor(130, 130, 130).stroke_width(ptu(0.6));
        chart.draw_series(std::iter::once(PathElement::new(vec![(x0, y), (x1, y)], st))).map_err(err)?;
    }
    for c in curves {
        let line: Vec<(f64, f64)> = c.pts.iter().map(|p| (p.0, p.1)).collect();
        let st = c.color.stroke_width(ptu(1.0));
        if c.mark.dashed() {
            chart.draw_series(DashedLineSeries::new(line, pt(3.0) as i32, pt(2.0) as i32, st)).map_err(err)?;
        } else {
            chart.draw_series(LineSeries::new(line, st)).map_err(err)?;
        }
        chart
            .draw_series(c.pts.iter().zip(&c.intervals).filter_map(|(p, iv)| {
                iv.map(|(a, b)| PathElement::new(vec![(p.0, a), (p.0, b)], p.2.stroke_width(ptu(0.7))))
            }))
            .map_err(err)?;
        let marks: Vec<_> = c.pts.iter().map(|p| ((p.0, p.1), c.mark.shape(), p.2)).collect();
        draw_marks(&mut chart, &marks, pt(1.8) as i32)?;
    }
    Ok(())
}

fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.filter(|x| x.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)))
}

/// The angle sweep: per mesh (columns), the time ratio (top) and the pixels lost (bottom)
/// against the threshold; one line per angle form and kernel, points shaded by angle.
pub fn angle_sweep(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<bool> {
    let cells: Vec<&SummaryRow> = rows.iter().filter(|r| r.angle_deg.is_some()).collect();
    let meshes = distinct(cells.iter().map(|r| r.mesh.clone()));
    if meshes.is_empty() {
        return Ok(false);
    }
    let lines = distinct(cells.iter().map(|r| (Family::of(r), KernelMark::of(r))));
    let curves = |mesh: &str, y: &dyn Fn(&SummaryRow) -> WithInterval| -> Vec<Curve> {
        lines
            .iter()
            .map(|(fam, mark)| {
                let mut these: Vec<&&SummaryRow> = cells
                    .iter()
                    .filter(|r| r.mesh == mesh && Family::of(r) == *fam && KernelMark::of(r) == *mark)
                    .collect();
                these.sort_by(|a, b| a.angle_deg.unwrap_or(0.0).total_cmp(&b.angle_deg.unwrap_or(0.0)));
                let pts = these.iter().map(|r| (r.angle_deg.unwrap_or(0.0) as f64, y(r).0, color(r))).collect();
                let intervals = these.iter().map(|r| y(r).1).collect();
                Curve { pts, intervals, color: grammar::color_of(*fam, Some(50.0)), mark: *mark }
            })
            .collect()
    };
    let ratio = |r: &SummaryRow| (r.ratio_vs_ref, Some((r.ratio_ci_low, r.ratio_ci_high)));
    let lost = |r: &SummaryRow| (100.0 * r.pixels_differing_fraction, None);
    let (amin, amax) = bounds(cells.iter().map(|r| r.angle_deg.unwrap_or(0.0) as f64));
    let (rl, rh) = bounds(cells.iter().flat_map(|r| [r.ratio_ci_low, r.ratio_ci_high]).chain([1.0]));
    let (_, lh) = bounds(cells.iter().map(|r| lost(r).0));
    let mut entries = Vec::new();
    for (fam, mark) in &lines {
        let r = cells.iter().find(|r| Family::of(r) == *fam && KernelMark::of(r) == *mark).expect("line has cells");
        let form = if *fam == Family::AngleSqrtFree { "sqrt-free" } else { "acos" };
        let mark = *mark;
        entries.push(Entry {
            label: format!("angle ({form}), {} kernel; darker = wider angle", r.kernel),
            color: grammar::color_of(*fam, Some(50.0)),
            shape: Some(mark.shape()),
            line: Some(mark.dashed()),
        });
    }
    let leg = legend_height_in(&entries, PAGE_IN);
    let total = 3.6 + leg;
    figure!(dir, stem, (PAGE_IN, total), |root| {
        root.fill(&WHITE).map_err(err)?;
        let (body, legend_area) = root.split_vertically(super::figure::px(3.6));
        let grid = body.split_evenly((2, meshes.len()));
        let xr = (amin - 3.0).max(0.0)..amax + 3.0;
        for (k, mesh) in meshes.iter().enumerate() {
            let top = (&grid[k], mesh.as_str());
            let y_desc = if k == 0 { "time / time of none" } else { "" };
            if wants_log(rl, rh) {
                let ys = (rl / 1.3..rh * 1.3).log_scale();
                curve_panel(
                    top.0,
                    (xr.clone(), ys),
                    top.1,
                    ("angle (deg)", y_desc),
                    &curves(mesh, &ratio),
                    Some((xr.start, xr.end, 1.0)),
                )?;
            } else {
                let ys = (rl - 0.1 * (rh - rl)).max(0.0)..rh + 0.1 * (rh - rl);
                curve_panel(
                    top.0,
                    (xr.clone(), ys),
                    top.1,
                    ("angle (deg)", y_desc),
                    &curves(mesh, &ratio),
                    Some((xr.start, xr.end, 1.0)),
                )?;
            }
            let y_desc = if k == 0 { "pixels differing from none (%)" } else { "" };
            let ys = 0.0..(lh * 1.1).max(0.01);
            curve_panel(
                &grid[meshes.len() + k],
                (xr.clone(), ys),
                "",
                ("angle (deg)", y_desc),
                &curves(mesh, &lost),
                None,
            )?;
        }
        legend_strip(&legend_area, &entries)
    })?;
    Ok(true)
}

/// Median render time against triangle count on log-log axes, one line per variant and kernel
/// (whiskers: fastest to slowest repetition).
pub fn scaling(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<bool> {
    let cells: Vec<&SummaryRow> = rows.iter().filter(|r| r.triangles > 0 && r.time_median_s > 0.0).collect();
    let (tl, th) = bounds(cells.iter().map(|r| r.triangles as f64));
    let (yl, yh) = bounds(cells.iter().map(|r| r.time_median_s));
    if cells.is_empty() || tl <= 0.0 || yl <= 0.0 {
        return Ok(false);
    }
    let curves: Vec<Curve> = distinct(cells.iter().map(|r| r.mode.clone()))
        .iter()
        .map(|mode| {
            let mut these: Vec<&&SummaryRow> = cells.iter().filter(|r| &r.mode == mode).collect();
            these.sort_by_key(|r| r.triangles);
            let pts = these.iter().map(|r| (r.triangles as f64, r.time_median_s, color(r))).collect();
            let intervals = these.iter().map(|r| Some((r.time_min_s, r.time_max_s))).collect();
            let r = these[0];
            Curve { pts, intervals, color: color(r), mark: KernelMark::of(r) }
        })
        .collect();
    let entries = grammar::legend(&cells, &grammar::marks_of(&cells), true);
    let leg = legend_height_in(&entries, COLUMN_IN);
    let total = 2.6 + leg;
    figure!(dir, stem, (COLUMN_IN, total), |root| {
        root.fill(&WHITE).map_err(err)?;
        let (body, legend_area) = root.split_vertically(super::figure::px(2.6));
        let axes = ((tl / 1.3..th * 1.3).log_scale(), (yl / 1.5..yh * 1.5).log_scale());
        curve_panel(&body, axes, "", ("triangles", "median render time (s)"), &curves, None)?;
        legend_strip(&legend_area, &entries)
    })?;
    Ok(true)
}

/// The colour scales of the per-pixel heatmaps: full triangle tests (share of the reference's
/// busiest pixel, per mesh) and the difference from the reference (black = identical).
pub fn colour_scales(dir: &Path, stem: &str) -> Result<bool> {
    figure!(dir, stem, (COLUMN_IN, 1.05), |root| {
        root.fill(&WHITE).map_err(err)?;
        let bars = root.split_evenly((2, 1));
        let specs: [(&str, Ramp, [&str; 3]); 2] = [
            (
                "full triangle tests per pixel (share of the reference's busiest pixel)",
                &|t| crate::analysis::image_diff::heat(t),
                ["0", "50 %", "100 %"],
            ),
            (
                "difference from the reference (largest channel; black = identical)",
                &|t| {
                    // The first 4 % is the value 0 (black); then 1 to 255 on the ramp.
                    if t < 0.04 {
                        [0, 0, 0]
                    } else {
                        crate::analysis::image_diff::heat(0.25 + 0.75 * (t - 0.04) / 0.96)
                    }
                },
                ["0", "128", "255"],
            ),
        ];
        for (area, (title, f, ticks)) in bars.iter().zip(specs) {
            let (w, h) = area.dim_in_pixel();
            let (x0, x1, y0, y1) =
                (pt(10.0) as i32, w as i32 - pt(10.0) as i32, pt(11.0) as i32, h as i32 - pt(11.0) as i32);
            area.draw_text(title, &font(6.5).color(&BLACK), (x0, pt(2.0) as i32)).map_err(err)?;
            for x in x0..x1 {
                let t = (x - x0) as f64 / (x1 - x0 - 1) as f64;
                let [r, g, b] = f(t);
                area.draw(&PathElement::new(vec![(x, y0), (x, y1)], RGBColor(r, g, b))).map_err(err)?;
            }
            area.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1))).map_err(err)?;
            for (k, label) in ticks.iter().enumerate() {
                let x = x0 + (x1 - x0) * k as i32 / 2;
                let pos = Pos::new([HPos::Left, HPos::Center, HPos::Right][k], VPos::Top);
                area.draw_text(label, &font(6.0).color(&BLACK).pos(pos), (x, y1 + pt(1.5) as i32)).map_err(err)?;
            }
        }
        Ok(())
    })?;
    Ok(true)
}

/// The colour of a time ratio on the win / break-even / lose map: green below 0.95 (the test
/// wins), grey within 5 % of 1, red above 1.05, deeper with the distance from 1 (log scale, full
/// at 2x either way).
fn verdict_colour(r: f64) -> RGBColor {
    let t = (r.ln().abs() / 2f64.ln()).min(1.0);
    let mix = |a: [u8; 3], b: [u8; 3]| {
        let m = |k: usize| (a[k] as f64 + (b[k] as f64 - a[k] as f64) * (0.25 + 0.75 * t)).round() as u8;
        RGBColor(m(0), m(1), m(2))
    };
    if (r - 1.0).abs() <= 0.05 {
        RGBColor(225, 225, 225)
    } else if r < 1.0 {
        mix([235, 245, 235], [27, 120, 55])
    } else {
        mix([250, 235, 230], [178, 24, 43])
    }
}

/// The sensitivity map: rows (the paper, then each condition) by columns (variant x angle), each
/// cell coloured by whether the angle test wins, breaks even or loses, with its ratio written in.
pub fn sensitivity_map(
    dir: &Path,
    stem: &str,
    rows: &[String],
    groups: &[&str],
    angles: &[f32],
    vals: &[Vec<Option<f64>>],
) -> Result<bool> {
    if rows.is_empty() || groups.is_empty() {
        return Ok(false);
    }
    let ncols = groups.len() * angles.len();
    let (row_h, head) = (0.17, 0.42);
    let total = head + row_h * rows.len() as f64 + 0.3;
    figure!(dir, stem, (PAGE_IN, total), |root| {
        root.fill(&WHITE).map_err(err)?;
        let (w, _) = root.dim_in_pixel();
        let label_w = pt(92.0);
        let col_w = (w as f64 - label_w - pt(6.0)) / ncols as f64;
        let (rh, top) = (row_h * super::figure::DPI, head * super::figure::DPI);
        let text = |s: &str, x: f64, y: f64, pos: Pos, size: f64, c: RGBColor| {
            root.draw_text(s, &font(size).color(&c).pos(pos), (x as i32, y as i32)).map_err(err)
        };
        for (gi, g) in groups.iter().enumerate() {
            let x0 = label_w + col_w * (gi * angles.len()) as f64;
            text(g, x0 + col_w * angles.len() as f64 / 2.0, pt(4.0), Pos::new(HPos::Center, VPos::Top), 7.0, BLACK)?;
            for (ai, a) in angles.iter().enumerate() {
                let x = x0 + col_w * (ai as f64 + 0.5);
                text(&format!("{a:.0}°"), x, top - pt(3.0), Pos::new(HPos::Center, VPos::Bottom), 6.5, BLACK)?;
            }
        }
        for (ri, (name, vs)) in rows.iter().zip(vals).enumerate() {
            let y = top + rh * ri as f64;
            text(name, label_w - pt(4.0), y + rh / 2.0, Pos::new(HPos::Right, VPos::Center), 6.5, BLACK)?;
            for (ci, v) in vs.iter().enumerate().take(ncols) {
                let x = label_w + col_w * ci as f64;
                let Some(r) = v else { continue };
                let c = verdict_colour(*r);
                root.draw(&Rectangle::new(
                    [(x as i32 + 1, y as i32 + 1), ((x + col_w) as i32 - 1, (y + rh) as i32 - 1)],
                    c.filled(),
                ))
                .map_err(err)?;
                let ink = if (c.0 as u32 + c.1 as u32 + c.2 as u32) < 330 { WHITE } else { BLACK };
                text(
                    &format!("{r:.2}"),
                    x + col_w / 2.0,
                    y + rh / 2.0,
                    Pos::new(HPos::Center, VPos::Center),
                    6.0,
                    ink,
                )?;
            }
        }
        let y = top + rh * rows.len() as f64 + pt(5.0);
        let legend = [
            ("wins (below 0.95)", verdict_colour(0.6)),
            ("breaks even (within 5 %)", verdict_colour(1.0)),
            ("loses (above 1.05)", verdict_colour(1.6)),
        ];
        let mut x = label_w;
        for (label, c) in legend {
            root.draw(&Rectangle::new(
                [(x as i32, y as i32), ((x + pt(12.0)) as i32, (y + pt(7.0)) as i32)],
                c.filled(),
            ))
            .map_err(err)?;
            text(label, x + pt(15.0), y + pt(3.5), Pos::new(HPos::Left, VPos::Center), 7.0, BLACK)?;
            x += pt(15.0) + super::figure::text_width_px(label, 7.0) + pt(14.0);
        }
        Ok(())
    })?;
    Ok(true)
}
