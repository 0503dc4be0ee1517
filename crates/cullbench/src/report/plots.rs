//! Figures, each written as SVG and PNG (plotters with an embedded font, so they render on a
//! machine without fonts; PNGs are drawn into a buffer and saved with the image crate).

use super::distinct;
use crate::results::SummaryRow;
use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are embedded; a failure here would be a corrupt build, reported when drawing.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plot: {e:?}")
}

/// The legend every figure uses: framed, semi-opaque, 12-point.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(position)
        .draw()
        .map_err(err)
}

/// Draws with `f` into `dir/stem.svg` and `dir/stem.png`.
macro_rules! both {
    ($dir:expr, $stem:expr, $size:expr, |$root:ident| $body:block) => {{
        register_font();
        let (w, h): (u32, u32) = $size;
        let svg = $dir.join(format!("{}.svg", $stem));
        let mut text = String::new();
        {
            let area = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
            let $root = &area;
            let r: Result<()> = (|| $body)();
            r?;
            area.present().map_err(err)?;
        }
        crate::results::atomic::write_atomic(&svg, text.as_bytes())?;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let $root = &area;
            let r: Result<()> = (|| $body)();
            r?;
            area.present().map_err(err)?;
        }
        let png = $dir.join(format!("{}.png", $stem));
        let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| anyhow!("plot buffer"))?;
        crate::results::atomic::save_png(&png, &img)?;
        Ok::<(), anyhow::Error>(())
    }};
}

/// Grouped bars: median render time per mesh and mode, ours (left) and the paper's (right).
pub fn time_bars(dir: &Path, stem: &str, title: &str, rows: &[SummaryRow]) -> Result<()> {
    let meshes = distinct(rows.iter().map(|r| r.mesh.clone()));
    let modes = distinct(rows.iter().map(|r| r.mode.clone()));
    let has_paper = rows.iter().any(|r| r.paper_time_s.is_some());
    both!(dir, stem, (1100, 450), |root| {
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let panels = if has_paper { root.split_evenly((1, 2)) } else { vec![root.clone()] };
        for (pi, panel) in panels.iter().enumerate() {
            let value = |r: &SummaryRow| if pi == 0 { Some(r.time_median_s) } else { r.paper_time_s };
            let ymax = rows.iter().filter_map(value).fold(0.0f64, f64::max) * 1.15;
            let mut chart = ChartBuilder::on(panel)
                .caption(if pi == 0 { "cullbench (this machine)" } else { "the paper" }, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(0f64..meshes.len() as f64, 0f64..ymax.max(1e-9))
                .map_err(err)?;
            let m2 = meshes.clone();
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(meshes.len() * 2 + 1)
                .x_label_formatter(&move |x| {
                    let i = x.floor() as usize;
                    if (x - i as f64 - 0.5).abs() < 0.01 && i < m2.len() { m2[i].clone() } else { String::new() }
                })
                .y_desc("median render time (s)")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            let bw = 0.8 / modes.len() as f64;
            for (k, mode) in modes.iter().enumerate() {
                let c = COLORS[k % COLORS.len()];
                let bars: Vec<_> = rows
                    .iter()
                    .filter(|r| &r.mode == mode)
                    .filter_map(|r| {
                        let i = meshes.iter().position(|m| *m == r.mesh)? as f64;
                        let x0 = i + 0.1 + k as f64 * bw;
                        value(r).map(|v| Rectangle::new([(x0, 0.0), (x0 + bw * 0.9, v)], c.filled()))
                    })
                    .collect();
                chart
                    .draw_series(bars)
                    .map_err(err)?
                    .label(mode.clone())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    })
}

/// Our time ratio against the paper's, one point per cell that has a paper figure.
pub fn ratio_vs_paper(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<()> {
    let pts: Vec<_> =
        rows.iter().filter(|r| r.mode_kind != "none").filter_map(|r| r.paper_ratio.map(|p| (p, r))).collect();
    if pts.is_empty() {
        return Ok(());
    }
    let modes = distinct(pts.iter().map(|(_, r)| r.mode.clone()));
    let hi = pts.iter().map(|(p, r)| p.max(r.ratio_ci_high.max(r.ratio_vs_ref))).fold(1.0f64, f64::max) * 1.1;
    both!(dir, stem, (700, 600), |root| {
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(root)
            .caption("time ratio to mode none: ours against the paper's", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..hi, 0f64..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("paper: time with test / time without")
            .y_desc("cullbench: median ratio (95 % CI)")
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(vec![(0.0, 0.0), (hi, hi)], BLACK.mix(0.4)))
            .map_err(err)?
            .label("same ratio as the paper")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], BLACK.mix(0.4)));
        for (k, mode) in modes.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            let these: Vec<_> = pts.iter().filter(|(_, r)| &r.mode == mode).collect();
            chart
                .draw_series(these.iter().map(|(p, r)| {
                    PathElement::new(vec![(*p, r.ratio_ci_low), (*p, r.ratio_ci_high)], c.stroke_width(2))
                }))
                .map_err(err)?;
            chart
                .draw_series(these.iter().map(|(p, r)| Circle::new((*p, r.ratio_vs_ref), 5, c.filled())))
                .map_err(err)?
                .label(mode.clone())
                .legend(move |(x, y)| Circle::new((x + 5, y), 5, c.filled()));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}

/// Full triangle tests against median time, one point per cell, coloured by mode.
pub fn tests_vs_time(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<()> {
    let modes = distinct(rows.iter().map(|r| {
        r.mode_kind.clone()
            + r.angle_form.as_deref().map(|f| if f == "cosine" { " (cosine)" } else { "" }).unwrap_or("")
    }));
    let key = |r: &SummaryRow| {
        r.mode_kind.clone()
            + r.angle_form.as_deref().map(|f| if f == "cosine" { " (cosine)" } else { "" }).unwrap_or("")
    };
    let xmax = rows.iter().map(|r| r.triangle_tests as f64).fold(1.0, f64::max) * 1.1;
    let ymax = rows.iter().map(|r| r.time_median_s).fold(1e-9, f64::max) * 1.1;
    both!(dir, stem, (800, 550), |root| {
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(root)
            .caption("where the time goes: full triangle tests against render time", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..xmax, 0f64..ymax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("full triangle tests per render (millions)")
            .x_label_formatter(&|x| format!("{:.0}", x / 1e6))
            .y_desc("median render time (s)")
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        for (k, mode) in modes.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            chart
                .draw_series(
                    rows.iter()
                        .filter(|r| &key(r) == mode)
                        .map(|r| Circle::new((r.triangle_tests as f64, r.time_median_s), 5, c.filled())),
                )
                .map_err(err)?
                .label(mode.clone())
                .legend(move |(x, y)| Circle::new((x + 5, y), 5, c.filled()));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}

/// The angle sweep: time ratio and lost pixels against the angle, one line per mesh.
pub fn angle_sweep(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<()> {
    let angle_rows: Vec<&SummaryRow> = rows.iter().filter(|r| r.angle_deg.is_some()).collect();
    let meshes = distinct(angle_rows.iter().map(|r| r.mesh.clone()));
    let amax = angle_rows.iter().filter_map(|r| r.angle_deg).fold(0.0f32, f32::max) as f64 * 1.05;
    let rmax = angle_rows.iter().map(|r| r.ratio_vs_ref).fold(1.0, f64::max) * 1.1;
    let lmax = angle_rows.iter().map(|r| 100.0 * r.pixels_differing_fraction).fold(1.0, f64::max) * 1.1;
    both!(dir, stem, (1100, 450), |root| {
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled("angle comparison: the cost and the loss against the angle", ("sans-serif", 22))
            .map_err(err)?;
        let panels = root.split_evenly((1, 2));
        for (pi, panel) in panels.iter().enumerate() {
            let (ymax, desc) = if pi == 0 {
                (rmax, "median time / median time of none")
            } else {
                (lmax, "pixels differing from none (%)")
            };
            let mut chart = ChartBuilder::on(panel)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(0f64..amax, 0f64..ymax)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("angle_deg")
                .y_desc(desc)
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            if pi == 0 {
                chart.draw_series(LineSeries::new(vec![(0.0, 1.0), (amax, 1.0)], BLACK.mix(0.4))).map_err(err)?;
            }
            for (k, mesh) in meshes.iter().enumerate() {
                let c = COLORS[k % COLORS.len()];
                let mut pts: Vec<(f64, f64)> = angle_rows
                    .iter()
                    .filter(|r| &r.mesh == mesh && r.angle_form.as_deref() == Some("acos"))
                    .map(|r| {
                        (
                            r.angle_deg.unwrap_or(0.0) as f64,
                            if pi == 0 { r.ratio_vs_ref } else { 100.0 * r.pixels_differing_fraction },
                        )
                    })
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(err)?
                    .label(mesh.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], c.stroke_width(2)));
                chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled()))).map_err(err)?;
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })
}

/// Median render time against triangle count on log-log axes, one line per mode.
pub fn scaling(dir: &Path, stem: &str, rows: &[SummaryRow]) -> Result<()> {
    let modes = distinct(rows.iter().map(|r| r.mode.clone()));
    let (tmin, tmax) =
        rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.triangles as f64), b.max(r.triangles as f64)));
    let (ymin, ymax) =
        rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.time_median_s), b.max(r.time_median_s)));
    if !(tmin > 0.0 && ymin > 0.0) {
        return Ok(());
    }
    both!(dir, stem, (800, 550), |root| {
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(root)
            .caption("render time against triangle count", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((tmin * 0.8..tmax * 1.25).log_scale(), (ymin * 0.5..ymax * 2.0).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("triangles")
            .y_desc("median render time (s)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.3}"))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        for (k, mode) in modes.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            let mut pts: Vec<(f64, f64)> =
                rows.iter().filter(|r| &r.mode == mode).map(|r| (r.triangles as f64, r.time_median_s)).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(mode.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], c.stroke_width(2)));
            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled()))).map_err(err)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}
