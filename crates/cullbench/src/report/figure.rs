//! What every figure shares: sizes for a paper (one column 3.5 in, two columns 7 in, drawn at
//! 300 dpi), fonts and strokes given in points, the files (an SVG whose text is turned into glyph
//! outlines of the embedded DejaVu Sans, so it looks the same wherever it is opened and needs no
//! font, and a PNG tagged 300 dpi), markers, and legends drawn in their own strip outside the data.

use crate::results::atomic::write_atomic;
use ab_glyph::{Font, FontRef, OutlineCurve};
use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write as _;
use std::path::Path;

pub static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Pixels per inch of every figure (PNG and SVG share the pixel grid).
pub const DPI: f64 = 300.0;
/// One column of a two-column paper, in inches.
pub const COLUMN_IN: f64 = 3.5;
/// Both columns, in inches.
pub const PAGE_IN: f64 = 7.0;

/// Inches to pixels.
pub fn px(inches: f64) -> u32 {
    (inches * DPI).round() as u32
}

/// Points (1/72 in) to pixels.
pub fn pt(points: f64) -> f64 {
    points * DPI / 72.0
}

/// A line width or marker size of `points`, in whole pixels.
pub fn ptu(points: f64) -> u32 {
    pt(points).round().max(1.0) as u32
}

/// A font of `points` (plotters' text size is 1.24 times the em).
pub fn font(points: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, pt(points) * 1.24, FontStyle::Normal)
}

pub fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plot: {e:?}")
}

pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are embedded; a failure here would be a corrupt build, reported when drawing.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Draws with the body into `dir/stem.svg` and `dir/stem.png`, `(width, height)` in inches.
macro_rules! figure {
    ($dir:expr, $stem:expr, $size:expr, |$root:ident| $body:block) => {{
        use $crate::report::figure::{err, px};
        $crate::report::figure::register_font();
        let (wi, hi): (f64, f64) = $size;
        let (w, h) = (px(wi), px(hi));
        let mut text = String::new();
        {
            let area = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
            let $root = &area;
            let r: Result<()> = (|| $body)();
            r?;
            area.present().map_err(err)?;
        }
        let svg = $crate::report::figure::finish_svg(&text, wi, hi)?;
        $crate::results::atomic::write_atomic(&$dir.join(format!("{}.svg", $stem)), svg.as_bytes())?;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let $root = &area;
            let r: Result<()> = (|| $body)();
            r?;
            area.present().map_err(err)?;
        }
        let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| anyhow::anyhow!("plot buffer"))?;
        $crate::report::figure::save_png_dpi(&$dir.join(format!("{}.png", $stem)), &img)?;
        Ok::<(), anyhow::Error>(())
    }};
}
pub(crate) use figure;

/// A PNG with its physical size recorded (pHYs at [`DPI`]), so that it imports at 3.5 or 7 in.
pub fn save_png_dpi(path: &Path, img: &image::RgbImage) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, img.width(), img.height());
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let ppm = (DPI / 0.0254).round() as u32;
        enc.set_pixel_dims(Some(png::PixelDimensions { xppu: ppm, yppu: ppm, unit: png::Unit::Meter }));
        let mut w = enc.write_header().with_context(|| format!("{}: cannot encode the PNG", path.display()))?;
        w.write_image_data(img.as_raw()).with_context(|| format!("{}: cannot encode the PNG", path.display()))?;
    }
    write_atomic(path, &bytes)
}

/// The SVG plotters wrote, with its size in inches and every `<text>` replaced by the outlines
/// of its glyphs (the text kept as `aria-label`).
pub fn finish_svg(svg: &str, width_in: f64, height_in: f64) -> Result<String> {
    let font = FontRef::try_from_slice(FONT).map_err(|e| anyhow!("embedded font: {e}"))?;
    let mut out = String::with_capacity(svg.len() * 2);
    let mut rest = svg;
    if let Some(i) = rest.find("<svg width=\"") {
        let end = rest[i..].find(" viewBox").ok_or_else(|| anyhow!("plot: SVG without viewBox"))? + i;
        out.push_str(&rest[..i]);
        let _ = write!(out, "<svg width=\"{width_in}in\" height=\"{height_in}in\"");
        rest = &rest[end..];
    }
    while let Some(i) = rest.find("<text") {
        out.push_str(&rest[..i]);
        let close = rest[i..].find("</text>").ok_or_else(|| anyhow!("plot: unterminated <text>"))? + i;
        let element = &rest[i..close];
        let gt = element.find('>').ok_or_else(|| anyhow!("plot: malformed <text>"))?;
        out.push_str(&outline_text(&font, &element[..gt], &unescape(element[gt + 1..].trim())));
        rest = &rest[close + "</text>".len()..];
    }
    out.push_str(rest);
    Ok(out)
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&apos;", "'").replace("&amp;", "&")
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(&tag[i..i + tag[i..].find('"')?])
}

/// One `<text ...>` start tag and its text as a `<path>` of glyph outlines, laid out as a
/// browser would: advances and kerning of the font, `text-anchor`, and `dy` in em or ex.
fn outline_text(font: &FontRef, tag: &str, text: &str) -> String {
    let num = |n: &str| attr(tag, n).and_then(|v| v.parse::<f64>().ok());
    let (x, y, size) = (num("x").unwrap_or(0.0), num("y").unwrap_or(0.0), num("font-size").unwrap_or(10.0));
    let upem = font.units_per_em().unwrap_or(2048.0) as f64;
    let scale = size / upem;
    let x_height = font.outline(font.glyph_id('x')).map_or(0.55, |o| o.bounds.max.y as f64 / upem);
    let dy = attr(tag, "dy").map_or(0.0, |d| {
        let (v, unit) = d.split_at(d.len().saturating_sub(2));
        let v: f64 = v.parse().unwrap_or(0.0);
        match unit {
            "em" => v * size,
            "ex" => v * x_height * size,
            _ => d.parse().unwrap_or(0.0),
        }
    });
    let ids: Vec<_> = text.chars().map(|c| font.glyph_id(c)).collect();
    let mut pens = Vec::with_capacity(ids.len());
    let mut pen = 0.0f64;
    for (k, id) in ids.iter().enumerate() {
        if k > 0 {
            pen += font.kern_unscaled(ids[k - 1], *id) as f64;
        }
        pens.push(pen);
        pen += font.h_advance_unscaled(*id) as f64;
    }
    let x0 = match attr(tag, "text-anchor") {
        Some("middle") => x - pen * scale / 2.0,
        Some("end") => x - pen * scale,
        _ => x,
    };
    let base = y + dy;
    let mut d = String::new();
    for (id, p) in ids.iter().zip(&pens) {
        let Some(outline) = font.outline(*id) else { continue };
        let tx = |q: ab_glyph::Point| (x0 + (p + q.x as f64) * scale, base - q.y as f64 * scale);
        let mut last: Option<ab_glyph::Point> = None;
        for c in &outline.curves {
            let (start, end) = match c {
                OutlineCurve::Line(a, b) | OutlineCurve::Quad(a, _, b) | OutlineCurve::Cubic(a, _, _, b) => (*a, *b),
            };
            if last != Some(start) {
                let (sx, sy) = tx(start);
                let _ = write!(d, "M{sx:.1} {sy:.1}");
            }
            let pts: Vec<ab_glyph::Point> = match c {
                OutlineCurve::Line(_, b) => vec![*b],
                OutlineCurve::Quad(_, b, e) => vec![*b, *e],
                OutlineCurve::Cubic(_, b, e, f) => vec![*b, *e, *f],
            };
            d.push(['L', 'Q', 'C'][pts.len() - 1]);
            for q in pts {
                let (qx, qy) = tx(q);
                let _ = write!(d, "{qx:.1} {qy:.1} ");
            }
            last = Some(end);
        }
    }
    let mut s = format!("<path aria-label=\"{}\" d=\"{}\"", crate::report::html::esc(text), d.trim_end());
    for a in ["fill", "opacity", "transform"] {
        if let Some(v) = attr(tag, a) {
            let _ = write!(s, " {a}=\"{v}\"");
        }
    }
    s.push_str("/>");
    s
}

/// How a point is drawn: the kernel's shape (the grammar in [`super::grammar`]).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Shape {
    Circle,
    Triangle,
    Square,
    /// Hollow: the paper's own figures.
    Diamond,
    /// An x: the fma kernel.
    Cross,
}

/// Draws markers (data point, shape, colour) `r` pixels in radius on a chart, one series per shape.
pub fn draw_marks<DB: DrawingBackend, CT: plotters::coord::CoordTranslate<From = (f64, f64)>>(
    chart: &mut ChartContext<'_, DB, CT>,
    pts: &[((f64, f64), Shape, RGBColor)],
    r: i32,
) -> Result<()> {
    let of = |s: Shape| pts.iter().filter(move |p| p.1 == s);
    let w = ptu(0.8);
    chart
        .draw_series(of(Shape::Circle).map(|(c, _, k)| EmptyElement::at(*c) + Circle::new((0, 0), r, k.filled())))
        .map_err(err)?;
    chart
        .draw_series(of(Shape::Triangle).map(|(c, _, k)| {
            EmptyElement::at(*c) + Polygon::new(vec![(0, -r - 1), (r + 1, r), (-r - 1, r)], k.filled())
        }))
        .map_err(err)?;
    chart
        .draw_series(
            of(Shape::Square)
                .map(|(c, _, k)| EmptyElement::at(*c) + Rectangle::new([(-r + 1, -r + 1), (r - 1, r - 1)], k.filled())),
        )
        .map_err(err)?;
    let d = r + 2;
    chart
        .draw_series(of(Shape::Diamond).map(|(c, _, k)| {
            EmptyElement::at(*c) + PathElement::new(vec![(0, -d), (d, 0), (0, d), (-d, 0), (0, -d)], k.stroke_width(w))
        }))
        .map_err(err)?;
    chart.draw_series(of(Shape::Cross).map(|(c, _, k)| EmptyElement::at(*c) + cross(r, k, w))).map_err(err)?;
    Ok(())
}

/// An x marker `r` pixels in half-width: two strokes, drawn as one closed path through the centre.
fn cross(r: i32, k: &RGBColor, w: u32) -> PathElement<(i32, i32)> {
    let pts = vec![(-r, -r), (r, r), (0, 0), (r, -r), (-r, r)];
    PathElement::new(pts, k.stroke_width(w + 1))
}

/// Draws one marker at pixel `(x, y)` of a plain area (a legend).
fn area_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    shape: Shape,
    k: RGBColor,
    r: i32,
) -> Result<()> {
    let at = EmptyElement::at((x, y));
    match shape {
        Shape::Circle => area.draw(&(at + Circle::new((0, 0), r, k.filled()))),
        Shape::Triangle => area.draw(&(at + Polygon::new(vec![(0, -r - 1), (r + 1, r), (-r - 1, r)], k.filled()))),
        Shape::Square => area.draw(&(at + Rectangle::new([(-r + 1, -r + 1), (r - 1, r - 1)], k.filled()))),
        Shape::Diamond => {
            let d = r + 2;
            area.draw(
                &(at + PathElement::new(vec![(0, -d), (d, 0), (0, d), (-d, 0), (0, -d)], k.stroke_width(ptu(0.8)))),
            )
        }
        Shape::Cross => area.draw(&(at + cross(r, &k, ptu(0.8)))),
    }
    .map_err(err)
}

/// One legend entry: a marker, a line (solid or dashed), or both.
pub struct Entry {
    pub label: String,
    pub color: RGBColor,
    pub shape: Option<Shape>,
    /// `Some(dashed)` draws a line sample.
    pub line: Option<bool>,
}

/// The width of `text` at `points`, in pixels (the embedded font's advances and kerning).
pub fn text_width_px(text: &str, points: f64) -> f64 {
    let Ok(font) = FontRef::try_from_slice(FONT) else { return text.len() as f64 * pt(points) * 0.6 };
    let upem = font.units_per_em().unwrap_or(2048.0) as f64;
    let ids: Vec<_> = text.chars().map(|c| font.glyph_id(c)).collect();
    let mut w = 0.0f64;
    for (k, id) in ids.iter().enumerate() {
        if k > 0 {
            w += font.kern_unscaled(ids[k - 1], *id) as f64;
        }
        w += font.h_advance_unscaled(*id) as f64;
    }
    w * pt(points) / upem
}

const LEGEND_PT: f64 = 7.0;

/// Where each legend entry goes: (x, row) in pixels and rows, entries left to right, wrapping.
fn legend_layout(entries: &[Entry], width_px: f64) -> Vec<(f64, usize)> {
    let (pad, sample, gap) = (pt(4.0), pt(12.0), pt(9.0));
    let (mut x, mut row) = (pad, 0);
    let mut out = Vec::new();
    for e in entries {
        let need = sample + pt(3.0) + text_width_px(&e.label, LEGEND_PT);
        if x + need > width_px - pad && x > pad {
            (x, row) = (pad, row + 1);
        }
        out.push((x, row));
        x += need + gap;
    }
    out
}

/// A legend in its own strip (outside the data): entries left to right, wrapping into rows.
pub fn legend_strip<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, entries: &[Entry]) -> Result<()> {
    let (w, _) = area.dim_in_pixel();
    let style = font(LEGEND_PT).color(&BLACK);
    let sample = pt(12.0) as i32;
    for (e, (x, row)) in entries.iter().zip(legend_layout(entries, w as f64)) {
        let (x, y) = (x as i32, (pt(7.0) + pt(LEGEND_ROW_PT) * row as f64) as i32);
        if let Some(dashed) = e.line {
            // A colour-only entry is a thick bar; a kernel's entry a line sample in its dash.
            let st = e.color.stroke_width(if e.shape.is_none() { ptu(3.0) } else { ptu(1.0) });
            if dashed {
                let third = sample / 3;
                area.draw(&PathElement::new(vec![(x, y), (x + third, y)], st)).map_err(err)?;
                area.draw(&PathElement::new(vec![(x + 2 * third, y), (x + sample, y)], st)).map_err(err)?;
            } else {
                area.draw(&PathElement::new(vec![(x, y), (x + sample, y)], st)).map_err(err)?;
            }
        }
        if let Some(shape) = e.shape {
            area_mark(area, (x + sample / 2, y), shape, e.color, pt(2.2) as i32)?;
        }
        area.draw_text(&e.label, &style.pos(Pos::new(HPos::Left, VPos::Center)), (x + sample + pt(3.0) as i32, y))
            .map_err(err)?;
    }
    Ok(())
}

const LEGEND_ROW_PT: f64 = 10.0;

/// The height, in inches, of the legend strip of `entries` in a figure `width_in` wide.
pub fn legend_height_in(entries: &[Entry], width_in: f64) -> f64 {
    let rows = legend_layout(entries, width_in * DPI).last().map_or(0, |(_, r)| r + 1);
    (14.0 + LEGEND_ROW_PT * rows as f64) / 72.0
}

/// An axis label: `0`, `0.05`, `2.5`, `500`, `10k`, `3M`, `1G` (no trailing zeros).
pub fn fmt_axis(v: &f64) -> String {
    let v = *v;
    let trim = |s: String| {
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    };
    let a = v.abs();
    for (scale, unit) in [(1e9, "G"), (1e6, "M"), (1e4, "k")] {
        if a >= scale {
            let k = if scale == 1e4 { 1e3 } else { scale };
            return trim(format!("{:.1}", v / k)) + unit;
        }
    }
    if a == 0.0 {
        "0".into()
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        trim(format!("{v:.2}"))
    } else {
        let digits = (-a.log10()).ceil() as usize + 1;
        trim(format!("{v:.digits$}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_labels_are_short() {
        let f = |v: f64| fmt_axis(&v);
        assert_eq!([f(0.0), f(0.05), f(0.5), f(1.0), f(2.5), f(500.0)], ["0", "0.05", "0.5", "1", "2.5", "500"]);
        assert_eq!([f(10_000.0), f(100_000.0), f(3e6), f(1e9)], ["10k", "100k", "3M", "1G"]);
        assert_eq!(f(0.001), "0.001");
    }

    #[test]
    fn svg_text_becomes_outlines_in_place() {
        let svg = "<svg width=\"100\" height=\"50\" viewBox=\"0 0 100 50\" xmlns=\"http://www.w3.org/2000/svg\">\n\
                   <text x=\"50\" y=\"20\" dy=\"0.76em\" text-anchor=\"middle\" font-family=\"sans-serif\" \
                   font-size=\"10\" opacity=\"1\" fill=\"#000000\">\nA &amp; B\n</text>\n</svg>";
        let out = finish_svg(svg, 3.5, 1.75).unwrap();
        assert!(out.starts_with("<svg width=\"3.5in\" height=\"1.75in\" viewBox=\"0 0 100 50\""), "{out}");
        assert!(!out.contains("<text"), "{out}");
        assert!(out.contains("aria-label=\"A &amp; B\""), "{out}");
        // Centred on x = 50: the outline's points lie on both sides, within the text's width.
        let d = out.split(" d=\"").nth(1).unwrap().split('"').next().unwrap();
        let xs: Vec<f64> = d
            .split(|c: char| c.is_ascii_alphabetic())
            .filter_map(|p| p.split_whitespace().next())
            .filter_map(|x| x.parse().ok())
            .collect();
        let w = text_width_px("A & B", 10.0 * 72.0 / DPI);
        assert!(xs.iter().all(|x| (x - 50.0).abs() <= w / 2.0 + 0.5), "{xs:?} {w}");
        assert!(xs.iter().any(|x| *x < 48.0) && xs.iter().any(|x| *x > 52.0), "{xs:?}");
    }
}
