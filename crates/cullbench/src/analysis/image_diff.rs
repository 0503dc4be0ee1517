//! Per-pixel comparison of a render with its reference (same mesh, scene and resolution).

use anyhow::Result;
use image::RgbImage;
use tracer::Frame;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImageDiff {
    pub pixels_differing: u64,
    pub pixels_differing_fraction: f64,
    /// Largest difference of one channel, 0 to 255.
    pub max_abs_diff: u8,
    /// Mean absolute channel difference, 0 to 255.
    pub mean_abs_diff: f64,
    /// Peak signal-to-noise ratio in dB (infinite when identical).
    pub psnr_db: f64,
    /// Structural similarity (image-compare's MSSIM over the RGB channels), 1 when identical.
    pub ssim: f64,
    /// Primary rays whose hit object or triangle differs (from the ID buffers).
    pub hit_id_mismatches: u64,
}

pub fn to_image(f: &Frame) -> RgbImage {
    RgbImage::from_raw(f.width, f.height, f.rgb.clone()).expect("frame buffer matches its size")
}

/// The SHA-256 of an image's size and RGB pixels, as 64 lowercase hex digits: equal exactly
/// when the two images are (summary.csv's `image_sha256`).
pub fn digest(img: &RgbImage) -> String {
    use sha2::Digest;
    let mut h = sha2::Sha256::new();
    h.update(img.width().to_le_bytes());
    h.update(img.height().to_le_bytes());
    h.update(img.as_raw());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The [`digest`] of a PNG inside a run folder, read without following links
/// (`results::input::read_image`); `None` if it cannot be read.
pub fn png_digest(dir: &std::path::Path, rel: &str) -> Option<String> {
    crate::results::input::read_image(dir, rel).ok().map(|i| digest(&i))
}

pub fn diff(reference: &Frame, cell: &Frame) -> Result<ImageDiff> {
    anyhow::ensure!(
        reference.width == cell.width && reference.height == cell.height,
        "cannot diff {}x{} against {}x{}",
        cell.width,
        cell.height,
        reference.width,
        reference.height
    );
    let n = (reference.width * reference.height) as u64;
    let (mut differing, mut max, mut sum, mut sq) = (0u64, 0u8, 0u64, 0u64);
    for (a, b) in reference.rgb.chunks_exact(3).zip(cell.rgb.chunks_exact(3)) {
        let mut any = false;
        for k in 0..3 {
            let d = a[k].abs_diff(b[k]);
            any |= d != 0;
            max = max.max(d);
            sum += d as u64;
            sq += (d as u64) * (d as u64);
        }
        differing += any as u64;
    }
    let mse = sq as f64 / (3 * n) as f64;
    let psnr_db = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() };
    let ssim = if differing == 0 {
        1.0
    } else {
        image_compare::rgb_similarity_structure(
            &image_compare::Algorithm::MSSIMSimple,
            &to_image(reference),
            &to_image(cell),
        )
        .map(|s| s.score)
        .unwrap_or(f64::NAN)
    };
    let hit_id_mismatches = reference.primary_ids.iter().zip(&cell.primary_ids).filter(|(a, b)| a != b).count() as u64;
    Ok(ImageDiff {
        pixels_differing: differing,
        pixels_differing_fraction: differing as f64 / n as f64,
        max_abs_diff: max,
        mean_abs_diff: sum as f64 / (3 * n) as f64,
        psnr_db,
        ssim,
        hit_id_mismatches,
    })
}

/// A colour ramp black -> red -> yellow -> white for `t` in [0, 1].
pub fn heat(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0) * 3.0;
    let c = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    [c(t), c(t - 1.0), c(t - 2.0)]
}

/// Heatmap of per-pixel difference (largest channel difference, 0 black to 255 white).
pub fn diff_heatmap(reference: &Frame, cell: &Frame) -> RgbImage {
    let mut img = RgbImage::new(reference.width, reference.height);
    for (i, (a, b)) in reference.rgb.chunks_exact(3).zip(cell.rgb.chunks_exact(3)).enumerate() {
        let d = (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap_or(0);
        let p = if d == 0 { [0, 0, 0] } else { heat(0.25 + 0.75 * d as f64 / 255.0) };
        img.put_pixel(i as u32 % reference.width, i as u32 / reference.width, image::Rgb(p));
    }
    img
}

/// Heatmap of full triangle tests per pixel, on a scale shared by every mode of a mesh (`max`,
/// the reference's largest per-pixel count), so a mode's image shows where it saves work.
pub fn tests_heatmap(f: &Frame, max: u32) -> Option<RgbImage> {
    let tests = f.triangle_tests_per_pixel.as_ref()?;
    let mut img = RgbImage::new(f.width, f.height);
    for (i, &t) in tests.iter().enumerate() {
        img.put_pixel(i as u32 % f.width, i as u32 / f.width, image::Rgb(heat(t as f64 / max.max(1) as f64)));
    }
    Some(img)
}
