//! The one visual grammar of every figure: **colour = mode family** (Okabe-Ito hues, safe for
//! colour-blind readers), **shade = angle** (lighter for narrower thresholds), **marker and dash =
//! kernel** (scalar: filled circle, solid line; SIMD: triangle, dashed line; a hierarchy, which has
//! no kernel: square; the paper's own figure: hollow diamond). Figures name cells by their
//! *variant* (the mode without its kernel), so `angle-30` and `angle-30-simd` share a colour and
//! differ by marker.

use super::figure::{Entry, Shape};
use crate::results::SummaryRow;
use crate::results::labels::fmt_angle;
use plotters::style::RGBColor;

#[derive(Clone, Copy, PartialEq, Eq, Debug, PartialOrd, Ord)]
pub enum Family {
    None,
    Angle,
    AngleSqrtFree,
    Distance,
    Sphere,
    Bvh,
    Embree,
}

impl Family {
    pub fn of(r: &SummaryRow) -> Family {
        match (r.mode_kind.as_str(), r.angle_form.as_deref()) {
            ("angle", Some("cosine")) => Family::AngleSqrtFree,
            ("angle", _) => Family::Angle,
            ("distance", _) => Family::Distance,
            ("sphere", _) => Family::Sphere,
            ("bvh", _) => Family::Bvh,
            ("embree", _) => Family::Embree,
            _ => Family::None,
        }
    }
    /// The family's light and dark ends; families without an angle use the dark end.
    fn ends(self) -> ([u8; 3], [u8; 3]) {
        match self {
            Family::None => ([120, 120, 120], [40, 40, 40]),
            Family::Angle => ([253, 190, 133], [127, 39, 4]),
            Family::AngleSqrtFree => ([218, 170, 230], [73, 0, 106]),
            Family::Distance => ([110, 170, 220], [0, 114, 178]),
            Family::Sphere => ([100, 200, 170], [0, 158, 115]),
            Family::Bvh => ([240, 200, 110], [230, 159, 0]),
            Family::Embree => ([150, 210, 240], [86, 180, 233]),
        }
    }
}

/// How far along a family's light-to-dark ramp an angle sits: 0 at 15 degrees or less, 1 at 75 or
/// more (the paper's 30, 45 and 60 degrees: 0.25, 0.5, 0.75).
fn ramp(angle_deg: f32) -> f64 {
    ((angle_deg as f64 - 15.0) / 60.0).clamp(0.0, 1.0)
}

/// A family's colour at an angle (or its own colour without one).
pub fn color_of(family: Family, angle_deg: Option<f32>) -> RGBColor {
    let (a, b) = family.ends();
    let t = angle_deg.map_or(1.0, ramp);
    let mix = |k: usize| (a[k] as f64 + (b[k] as f64 - a[k] as f64) * t).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// A cell's colour: its family, shaded by its angle.
pub fn color(r: &SummaryRow) -> RGBColor {
    color_of(Family::of(r), r.angle_deg)
}

/// What draws a cell's marker and line.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum KernelMark {
    Scalar,
    Simd,
    /// The SIMD kernel's fused multiply-add form (not bit-identical with the scalar kernel).
    Fma,
    /// A hierarchy (bvh, embree): no brute-force kernel.
    Hierarchy,
    Paper,
}

impl KernelMark {
    pub fn of(r: &SummaryRow) -> KernelMark {
        match Family::of(r) {
            Family::Bvh | Family::Embree => KernelMark::Hierarchy,
            _ if r.is_simd() => KernelMark::Simd,
            _ if r.is_fma() => KernelMark::Fma,
            _ => KernelMark::Scalar,
        }
    }
    pub fn shape(self) -> Shape {
        match self {
            KernelMark::Scalar => Shape::Circle,
            KernelMark::Simd => Shape::Triangle,
            KernelMark::Fma => Shape::Cross,
            KernelMark::Hierarchy => Shape::Square,
            KernelMark::Paper => Shape::Diamond,
        }
    }
    pub fn dashed(self) -> bool {
        matches!(self, KernelMark::Simd | KernelMark::Fma)
    }
    fn label(self) -> &'static str {
        match self {
            KernelMark::Scalar => "scalar kernel",
            KernelMark::Simd => "SIMD kernel",
            KernelMark::Fma => "SIMD kernel, fma form",
            KernelMark::Hierarchy => "hierarchy (no kernel)",
            KernelMark::Paper => "the paper",
        }
    }
}

/// A cell's variant: its mode without the kernel (`angle-30-simd` -> `angle-30`).
pub fn variant(r: &SummaryRow) -> String {
    strip_kernel(&r.mode).to_string()
}

/// A label without its kernel suffix (`-simd`, `-fma`).
fn strip_kernel(label: &str) -> &str {
    label.strip_suffix("-simd").or_else(|| label.strip_suffix("-fma")).unwrap_or(label)
}

/// A variant's name in a figure.
pub fn variant_title(r: &SummaryRow) -> String {
    match (Family::of(r), r.angle_deg) {
        (Family::Angle, Some(a)) => format!("angle {}° (acos)", fmt_angle(a)),
        (Family::AngleSqrtFree, Some(a)) => format!("angle {}° (sqrt-free)", fmt_angle(a)),
        (Family::None, _) => "none".into(),
        (Family::Distance, _) => "distance".into(),
        (Family::Sphere, _) => "sphere (ours)".into(),
        (Family::Bvh, _) => "SAH BVH".into(),
        (Family::Embree, _) => "Embree".into(),
        _ => variant(r),
    }
}

/// The variants of `rows` in the figures' order (family, then angle), one representative row each.
pub fn variants(rows: &[&SummaryRow]) -> Vec<(String, SummaryRow)> {
    let mut v: Vec<(String, SummaryRow)> = Vec::new();
    for r in rows {
        let key = variant(r);
        if !v.iter().any(|(k, _)| *k == key) {
            v.push((key, (*r).clone()));
        }
    }
    v.sort_by(|(_, a), (_, b)| {
        Family::of(a).cmp(&Family::of(b)).then(a.angle_deg.unwrap_or(0.0).total_cmp(&b.angle_deg.unwrap_or(0.0)))
    });
    v
}

/// Legend entries: one per variant (its colour), then one per kernel mark present (in grey).
pub fn legend(rows: &[&SummaryRow], marks: &[KernelMark], lines: bool) -> Vec<Entry> {
    let mut e: Vec<Entry> = variants(rows)
        .iter()
        .map(|(_, r)| Entry { label: variant_title(r), color: color(r), shape: None, line: Some(false) })
        .collect();
    let grey = RGBColor(90, 90, 90);
    for m in marks {
        e.push(Entry {
            label: m.label().into(),
            color: grey,
            shape: Some(m.shape()),
            line: (lines && *m != KernelMark::Paper).then_some(m.dashed()),
        });
    }
    e
}

/// The kernel marks of `rows`, in a fixed order.
pub fn marks_of(rows: &[&SummaryRow]) -> Vec<KernelMark> {
    let present: Vec<KernelMark> = rows.iter().map(|r| KernelMark::of(r)).collect();
    [KernelMark::Scalar, KernelMark::Simd, KernelMark::Fma, KernelMark::Hierarchy]
        .into_iter()
        .filter(|m| present.contains(m))
        .collect()
}

/// Whether values spanning `lo..hi` get a logarithmic axis (more than 10x).
pub fn wants_log(lo: f64, hi: f64) -> bool {
    lo > 0.0 && hi / lo > 10.0
}

/// Is this one of the paper's own cells (its algorithm: the scalar kernel, the acos angle form)?
pub fn is_paper_mode(r: &SummaryRow) -> bool {
    r.is_scalar() && matches!(Family::of(r), Family::None | Family::Angle | Family::Distance)
}

/// The colour of a cell named by its label (`angle-45-cosine-simd`) as `#rrggbb`: the family
/// and shade the figures give it, for pages that have labels rather than rows (the dashboard).
pub fn hex_of_label(mode: &str) -> String {
    let m = strip_kernel(mode);
    let mut parts = m.split('-');
    let family = match parts.next() {
        Some("angle") if m.ends_with("-cosine") => Family::AngleSqrtFree,
        Some("angle") => Family::Angle,
        Some("distance") => Family::Distance,
        Some("sphere") => Family::Sphere,
        Some("bvh") => Family::Bvh,
        Some("embree") => Family::Embree,
        _ => Family::None,
    };
    let angle = matches!(family, Family::Angle | Family::AngleSqrtFree).then(|| parts.next()?.parse().ok()).flatten();
    let RGBColor(r, g, b) = color_of(family, angle);
    format!("#{r:02x}{g:02x}{b:02x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_and_rows_get_the_same_colours() {
        assert_eq!(hex_of_label("angle-45-simd"), hex_of_label("angle-45"));
        assert_ne!(hex_of_label("angle-30"), hex_of_label("angle-60"), "shade = angle");
        assert_ne!(hex_of_label("angle-30"), hex_of_label("angle-30-cosine"), "colour = family");
        let RGBColor(r, g, b) = color_of(Family::Distance, None);
        assert_eq!(hex_of_label("distance-simd"), format!("#{r:02x}{g:02x}{b:02x}"));
        // Narrower angles are lighter.
        let lum = |c: RGBColor| c.0 as u32 + c.1 as u32 + c.2 as u32;
        assert!(lum(color_of(Family::Angle, Some(30.0))) > lum(color_of(Family::Angle, Some(60.0))));
    }
}
