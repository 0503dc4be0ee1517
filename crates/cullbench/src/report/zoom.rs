//! Difference images enlarged so that a single lost pixel is visible: the bounding box of the
//! differing pixels (with a margin, at least 32x24), scaled up with nearest-neighbour sampling to
//! about 384 pixels wide (factor 2 to 16). Written into `plots/zoom/` (the report's folder).

use super::Group;
use crate::results::atomic::save_png;
use anyhow::{Context, Result};
use image::imageops::{self, FilterType};
use std::collections::HashMap;
use std::path::Path;

/// The enlarged image of one corrupted cell: its path (relative to the run folder) and a
/// description of the crop and factor.
pub struct Zoomed {
    pub path: String,
    pub what: String,
}

/// Target width of an enlarged difference image, in pixels.
const TARGET_W: u32 = 384;

/// The crop (x, y, w, h) around the non-black pixels of `img`, or `None` when all are black.
fn crop_box(img: &image::RgbImage) -> Option<(u32, u32, u32, u32)> {
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        if p.0 != [0, 0, 0] {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
    }
    if x0 == u32::MAX {
        return None;
    }
    let (w, h) = img.dimensions();
    let grow = |lo: u32, hi: u32, min: u32, size: u32| {
        let span = (hi - lo + 1 + 8).max(min).min(size);
        let centre = (lo + hi) / 2;
        let start = centre.saturating_sub(span / 2).min(size - span);
        (start, span)
    };
    let (cx, cw) = grow(x0, x1, 32.min(w), w);
    let (cy, ch) = grow(y0, y1, 24.min(h), h);
    Some((cx, cy, cw, ch))
}

/// Enlarges the difference image of every corrupted cell of `g`; keyed by the cell's `image`.
pub fn enlarge_diffs(dir: &Path, plots_dir: &Path, g: &Group) -> Result<HashMap<String, Zoomed>> {
    let mut out = HashMap::new();
    for r in g.rows.iter().filter(|r| !r.diff_image.is_empty()) {
        let src = dir.join(format!("{}{}", g.prefix, r.diff_image));
        let Ok(img) = crate::results::input::read_image(dir, &format!("{}{}", g.prefix, r.diff_image)) else {
            // A copy without its images (a committed one) keeps the crop the run's report made.
            if let Some(z) = kept_crop(plots_dir, g, &r.diff_image) {
                out.insert(r.image.clone(), z);
            }
            continue;
        };
        let Some((x, y, w, h)) = crop_box(&img) else { continue };
        let k = (TARGET_W / w).clamp(2, 16);
        let crop = imageops::crop_imm(&img, x, y, w, h).to_image();
        let big = imageops::resize(&crop, w * k, h * k, FilterType::Nearest);
        crate::results::atomic::create_dir(&plots_dir.join("zoom"))?;
        // Named after the difference image (a checked file name: `images/<safe name>.png`), never
        // after the row's mesh and mode, which a shared summary.csv may fill with `../`.
        let stem = std::path::Path::new(&r.diff_image).file_stem().and_then(|s| s.to_str()).unwrap_or("diff");
        let name = format!("{}__{stem}_x{k}.png", g.name);
        save_png(&plots_dir.join("zoom").join(&name), &big).with_context(|| format!("zoom of {}", src.display()))?;
        let whole = (w, h) == img.dimensions();
        let what = if whole { format!("x{k}") } else { format!("x{k}, pixels {x}-{} by {y}-{}", x + w - 1, y + h - 1) };
        out.insert(r.image.clone(), Zoomed { path: format!("plots/zoom/{name}"), what });
    }
    Ok(out)
}

/// The crop of `diff_image` a previous report wrote into `plots/zoom/`, if it is there.
fn kept_crop(plots_dir: &Path, g: &Group, diff_image: &str) -> Option<Zoomed> {
    let stem = std::path::Path::new(diff_image).file_stem()?.to_str()?;
    let head = format!("{}__{stem}_x", g.name);
    let entries = std::fs::read_dir(plots_dir.join("zoom")).ok()?;
    entries.filter_map(|e| e.ok()?.file_name().into_string().ok()).find_map(|name| {
        let k: u32 = name.strip_prefix(&head)?.strip_suffix(".png")?.parse().ok()?;
        Some(Zoomed { path: format!("plots/zoom/{name}"), what: format!("x{k}") })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crop_box_holds_every_lost_pixel_and_a_margin() {
        let mut img = image::RgbImage::new(640, 480);
        img.put_pixel(300, 200, image::Rgb([255, 0, 0]));
        img.put_pixel(310, 204, image::Rgb([255, 0, 0]));
        let (x, y, w, h) = crop_box(&img).unwrap();
        assert!(x <= 300 && x + w > 310 && y <= 200 && y + h > 204, "{x} {y} {w} {h}");
        assert!(w >= 32 && h >= 24 && w < 64 && h < 64, "{w} {h}");
        assert_eq!(crop_box(&image::RgbImage::new(8, 8)), None);
        // A crop never leaves a small image.
        let mut small = image::RgbImage::new(20, 10);
        small.put_pixel(19, 9, image::Rgb([1, 1, 1]));
        assert_eq!(crop_box(&small), Some((0, 0, 20, 10)));
    }
}
