//! Self-contained HTML pages (no network: styles, scripts, charts and images are inline), shared
//! by the history dashboard (`report::dashboard`) and the run report: a page builder, sortable
//! tables, and an inline-SVG line chart with interval bands, vertical change lines and markers.
//!
//! Every page runs a self-check on load and writes its verdict into `<body data-selfcheck=...>`:
//! `ok charts=N images=M` when every chart drew at least one visible mark, every image decoded,
//! nothing was fetched from the network and no script error or `console.error` happened, else
//! `fail: ...`. The browser test (`scripts/browser-check.sh`, headless chromium) reads it.

use std::fmt::Write;

/// Escapes text for HTML content and attribute values (the one rule, `results::escape::html`).
pub use crate::results::escape::html as esc;

const STYLE: &str = include_str!("../../assets/page.css");

/// Error capture first (in `<head>`), so errors of later scripts are counted.
const CAPTURE: &str = include_str!("../../assets/page-capture.js");

const SCRIPT: &str = include_str!("../../assets/page.js");

/// The pages' content security policy: no network at all, images only as data URIs, inline
/// styles, and no script but the page's own two (by hash). Whatever markup a string might still
/// smuggle in, an inline `<script>`, an `onerror=` or a `javascript:` link does not run; the
/// self-check (page.js) counts any attempt as a failure.
pub fn content_security_policy() -> String {
    use base64::Engine as _;
    use sha2::Digest;
    let hash = |s: &str| base64::engine::general_purpose::STANDARD.encode(sha2::Sha256::digest(s.as_bytes()));
    format!(
        "default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'sha256-{}' 'sha256-{}'; \
         base-uri 'none'; form-action 'none'",
        hash(CAPTURE),
        hash(SCRIPT)
    )
}

/// An HTML page under construction.
pub struct Page {
    title: String,
    body: String,
}

impl Page {
    pub fn new(title: &str) -> Page {
        Page { title: title.into(), body: format!("<h1>{}</h1>\n", esc(title)) }
    }
    /// A page whose body brings its own `<h1>` (a rendered REPORT.md).
    pub fn untitled(title: &str) -> Page {
        Page { title: title.into(), body: String::new() }
    }
    /// Raw HTML (already escaped).
    pub fn raw(&mut self, html: &str) {
        self.body.push_str(html);
        self.body.push('\n');
    }
    pub fn heading(&mut self, level: u8, text: &str, id: &str) {
        let _ = writeln!(self.body, "<h{level} id=\"{}\">{}</h{level}>", esc(id), esc(text));
    }
    pub fn para(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", esc(text));
    }
    /// A table. `sortable` adds click-to-sort headers (numbers sort as numbers, a [`Cell::Num`]
    /// by its value).
    pub fn table(&mut self, headers: &[&str], rows: &[Vec<Cell>], sortable: bool) {
        let class = if sortable { " class=\"sortable\"" } else { "" };
        let _ = write!(self.body, "<table{class}><thead><tr>");
        for h in headers {
            let _ = write!(self.body, "<th>{}</th>", esc(h));
        }
        self.body.push_str("</tr></thead><tbody>\n");
        for r in rows {
            self.body.push_str("<tr>");
            for c in r {
                match c {
                    Cell::Html(h) => {
                        let _ = write!(self.body, "<td>{h}</td>");
                    }
                    Cell::Num(text, v) => {
                        let _ = write!(self.body, "<td class=\"num\" data-v=\"{v}\">{}</td>", esc(text));
                    }
                }
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</tbody></table>\n");
    }
    pub fn finish(self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<meta \
             http-equiv=\"Content-Security-Policy\" content=\"{}\">\n<title>{}</title>\n<style>{STYLE}</style>\n\
             <script>{CAPTURE}</script></head>\n<body>\n{}<script>{SCRIPT}</script>\n</body></html>\n",
            content_security_policy(),
            esc(&self.title),
            self.body
        )
    }
}

/// A table cell: HTML, or a number shown as text (right-aligned, sorted by its value).
pub enum Cell {
    Html(String),
    Num(String, f64),
}

impl Cell {
    /// Plain text, escaped.
    pub fn text(s: &str) -> Cell {
        Cell::Html(esc(s))
    }
}

/// One point of a line: the value, its interval (low, high) if any, and its tooltip.
pub type Value = (f64, Option<(f64, f64)>, String);

/// One line of a chart: a value per x position (or none), with an optional interval.
pub struct Line {
    pub name: String,
    pub color: String,
    /// Per x position, the value if there is one.
    pub values: Vec<Option<Value>>,
}

/// A vertical marker at an x position: a change point (dashed line) or an event (triangle).
pub struct Marker {
    pub x: usize,
    pub change: bool,
    pub color: String,
    pub tooltip: String,
}

pub struct Chart {
    pub title: String,
    pub y_label: String,
    /// The x positions' tick labels (commit ids), one per position.
    pub x_labels: Vec<String>,
    pub lines: Vec<Line>,
    pub markers: Vec<Marker>,
    pub width: f64,
    pub height: f64,
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.2}").trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.3}").trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

impl Chart {
    /// The chart as an inline `<svg class="chart">`; the y axis is logarithmic when the values
    /// span more than 10x. Points carry `<title>` tooltips.
    pub fn svg(&self) -> String {
        let (l, r, t, b) = (58.0, 30.0, 24.0, 34.0);
        let (w, h) = (self.width, self.height);
        let all: Vec<f64> = self
            .lines
            .iter()
            .flat_map(|ln| ln.values.iter().flatten())
            .flat_map(|(v, iv, _)| std::iter::once(*v).chain(iv.iter().flat_map(|(a, b)| [*a, *b])))
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let mut s = format!(
            "<svg class=\"chart\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" \
             role=\"img\" aria-label=\"{}\"><text x=\"{l}\" y=\"15\" font-weight=\"bold\">{}</text>",
            esc(&self.title),
            esc(&self.title)
        );
        if all.is_empty() {
            s.push_str("<text x=\"60\" y=\"60\">no values</text></svg>");
            return s;
        }
        let (mut lo, mut hi) = all.iter().fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        let log = hi / lo > 10.0;
        if !log {
            let pad = ((hi - lo) * 0.08).max(hi * 0.02);
            lo = (lo - pad).max(0.0);
            hi += pad;
        }
        let f = |v: f64| if log { v.ln() } else { v };
        let (flo, fhi) = (f(lo), f(hi));
        let n = self.x_labels.len().max(1);
        let xs = |i: usize| l + (w - l - r) * if n == 1 { 0.5 } else { i as f64 / (n - 1) as f64 };
        let ys = |v: f64| t + (h - t - b) * (1.0 - (f(v) - flo) / (fhi - flo).max(1e-12));
        // Axes and y ticks.
        let _ = write!(s, "<line x1=\"{l}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#999\"/>", h - b, w - r, h - b);
        let _ = write!(s, "<line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{}\" stroke=\"#999\"/>", h - b);
        for k in 0..=4 {
            let v = if log { (flo + (fhi - flo) * k as f64 / 4.0).exp() } else { lo + (hi - lo) * k as f64 / 4.0 };
            let y = ys(v);
            let _ = write!(
                s,
                "<line x1=\"{l}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"#eee\"/><text x=\"{}\" y=\"{:.1}\" \
                 text-anchor=\"end\">{}</text>",
                w - r,
                l - 4.0,
                y + 4.0,
                fmt_tick(v)
            );
        }
        let _ = write!(
            s,
            "<text transform=\"translate(12,{:.0}) rotate(-90)\" text-anchor=\"middle\">{}{}</text>",
            (t + h - b) / 2.0,
            esc(&self.y_label),
            if log { " (log)" } else { "" }
        );
        let step = n.div_ceil(8).max(1);
        for (i, lab) in self.x_labels.iter().enumerate().filter(|(i, _)| i % step == 0 || *i == n - 1) {
            let _ =
                write!(s, "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>", xs(i), h - b + 14.0, esc(lab));
        }
        self.markers_svg(&mut s, &xs, h - b, t);
        for ln in &self.lines {
            s.push_str(&line_svg(ln, &xs, &ys));
        }
        // Legend below the plot area, outside the data.
        let mut lx = l;
        for ln in &self.lines {
            let _ = write!(
                s,
                "<rect x=\"{lx:.0}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"{}\"/><text x=\"{:.0}\" \
                 y=\"{}\">{}</text>",
                h - 12.0,
                ln.color,
                lx + 13.0,
                h - 3.0,
                esc(&ln.name)
            );
            lx += 20.0 + 6.5 * ln.name.len() as f64;
        }
        s.push_str("</svg>");
        s
    }

    fn markers_svg(&self, s: &mut String, xs: &dyn Fn(usize) -> f64, base: f64, t: f64) {
        for m in &self.markers {
            let x = xs(m.x);
            if m.change {
                let _ = write!(
                    s,
                    "<line class=\"mark\" x1=\"{x:.1}\" y1=\"{t}\" x2=\"{x:.1}\" y2=\"{}\" stroke=\"{}\" \
                     stroke-width=\"1.5\" \
                     stroke-dasharray=\"5,3\"><title>{}</title></line>",
                    base,
                    m.color,
                    esc(&m.tooltip)
                );
            } else {
                let y = base;
                let _ = write!(
                    s,
                    "<path class=\"mark\" d=\"M{:.1},{:.1}L{:.1},{:.1}L{:.1},{:.1}Z\" \
                     fill=\"{}\"><title>{}</title></path>",
                    x - 5.0,
                    y + 1.0,
                    x + 5.0,
                    y + 1.0,
                    x,
                    y - 8.0,
                    m.color,
                    esc(&m.tooltip)
                );
            }
        }
    }
}

fn line_svg(ln: &Line, xs: &dyn Fn(usize) -> f64, ys: &dyn Fn(f64) -> f64) -> String {
    let mut s = String::new();
    // The interval band: one polygon per run of consecutive points with intervals.
    type Point<'a> = (usize, f64, Option<(f64, f64)>, &'a str);
    let pts: Vec<Point> = ln
        .values
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.as_ref().map(|(y, iv, tip)| (i, *y, *iv, tip.as_str())))
        .filter(|(_, y, _, _)| y.is_finite() && *y > 0.0)
        .collect();
    let band: Vec<(usize, f64, f64)> = pts.iter().filter_map(|(i, _, iv, _)| iv.map(|(a, b)| (*i, a, b))).collect();
    if band.len() >= 2 {
        let up: Vec<String> = band.iter().map(|(i, _, b)| format!("{:.1},{:.1}", xs(*i), ys(*b))).collect();
        let down: Vec<String> = band.iter().rev().map(|(i, a, _)| format!("{:.1},{:.1}", xs(*i), ys(*a))).collect();
        let _ = write!(
            s,
            "<polygon points=\"{} {}\" fill=\"{}\" fill-opacity=\"0.18\" stroke=\"none\"/>",
            up.join(" "),
            down.join(" "),
            ln.color
        );
    }
    if pts.len() >= 2 {
        let d: Vec<String> = pts.iter().map(|(i, y, _, _)| format!("{:.1},{:.1}", xs(*i), ys(*y))).collect();
        let _ = write!(
            s,
            "<polyline class=\"mark\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>",
            d.join(" "),
            ln.color
        );
    }
    for (i, y, _, tip) in &pts {
        let _ = write!(
            s,
            "<circle class=\"mark\" cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{}\"><title>{}</title></circle>",
            xs(*i),
            ys(*y),
            ln.color,
            esc(tip)
        );
    }
    s
}

/// Whether a link destination of a rendered Markdown document may stay: a relative path of the
/// document's own folder, an anchor, or an http(s) address; never `javascript:`, `data:` or
/// another scheme.
fn safe_link(dest: &str) -> bool {
    let lower = dest.trim().to_ascii_lowercase();
    if lower.starts_with("http://") || lower.starts_with("https://") || lower.starts_with('#') {
        return true;
    }
    let path = lower.split(['#', '?']).next().unwrap_or("");
    !path.contains(':') && !path.starts_with('/') && !path.starts_with('\\')
}

/// An image of the document as a data URI: `src` relative to `dir`, a plain path inside it (read
/// without following links), PNG or SVG. `None` when it cannot be read.
fn inline_image(dir: &std::path::Path, src: &str) -> Option<String> {
    use base64::Engine as _;
    let rel = crate::results::escape::percent_decode(src)?;
    let bytes = crate::results::input::read_image_bytes(dir, &rel).ok()?;
    let mime = if rel.ends_with(".svg") { "image/svg+xml" } else { "image/png" };
    Some(format!("data:{mime};base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes)))
}

/// A Markdown document (REPORT.md) as a self-contained page: CommonMark with tables, every table
/// sortable, every image inlined as a data URI (read relative to `dir`) and zoomable on click.
/// An image that cannot be read keeps its path, and the page's self-check then fails on it.
///
/// The document is someone else's text as much as ours (its strings come from run folders), so
/// raw HTML in it is shown as text, not passed through: the one tag kept is `<br>` (the tables'
/// line breaks), and links to anything but the folder's own files, anchors and http(s) lose
/// their target. The page's content security policy would block a script that got through.
pub fn markdown_page(dir: &std::path::Path, title: &str, md: &str) -> String {
    use pulldown_cmark::{CowStr, Event, Tag};
    let mut opts = pulldown_cmark::Options::empty();
    opts.insert(pulldown_cmark::Options::ENABLE_TABLES);
    let events = pulldown_cmark::Parser::new_ext(md, opts).map(|e| match e {
        Event::Html(h) | Event::InlineHtml(h) if h.trim().eq_ignore_ascii_case("<br>") => Event::InlineHtml(h),
        Event::Html(h) | Event::InlineHtml(h) => Event::Text(h),
        Event::Start(Tag::Image { link_type, dest_url, title, id }) => {
            let dest = inline_image(dir, &dest_url).map_or(dest_url, CowStr::from);
            Event::Start(Tag::Image { link_type, dest_url: dest, title, id })
        }
        Event::Start(Tag::Link { link_type, dest_url, title, id }) if !safe_link(&dest_url) => {
            Event::Start(Tag::Link { link_type, dest_url: CowStr::from("#"), title, id })
        }
        e => e,
    });
    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, events);
    let body =
        body.replace("<table>", "<table class=\"sortable\">").replace("<img src=\"", "<img class=\"zoom\" src=\"");
    let mut page = Page::untitled(title);
    page.raw(&body);
    page.finish()
}
