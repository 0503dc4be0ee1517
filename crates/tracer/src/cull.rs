//! Culling: the paper's per-triangle pre-tests, decided before the full triangle test.
//!
//! Hot-kernel rules for this file: the predicates are `#[inline(always)]`, allocate nothing and have
//! no `dyn`, `Result`, logging or locking. A mode is one [`CullMode`] value; [`crate::prepared`]
//! matches on it once per render and runs a kernel monomorphised for that mode's [`Predicate`]
//! type, so no per-ray or per-triangle dispatch happens.
//!
//! The modes:
//! - `None`: every triangle gets the full test (the paper's baseline; no bound around the mesh).
//! - `Angle`: the paper's angle comparison (its Equation 1, `A . B = |A| |B| cos a`): test a
//!   triangle only when the angle between the ray direction and the vector from the ray origin to
//!   the triangle's first vertex is at most `angle_deg`. Not conservative.
//!   [`AngleForm::Acos`] is the paper's form (normalise, dot, `acos`, compare degrees);
//!   [`AngleForm::Cosine`] is the same decision without square roots or `acos`.
//! - `Distance`: the paper's distance comparison (its Equation 2 read as the distance from a point
//!   to a line, `d = |dir x A| / |dir|`): test a triangle only when the distance from its first
//!   vertex to the ray's line is at most the triangle's longest side, compared squared. Conservative:
//!   a hit point `P` lies in the triangle, so `dist(A, line) <= |P - A| <= longest side`.
//! - `Sphere` (ours): the triangle's tight bounding sphere (centre and radius pre-computed); test
//!   the triangle only when the ray's line passes within the radius of the centre and the sphere is
//!   not wholly behind the origin. Conservative for the same reason, and tighter: the sphere is at
//!   most as large as the distance test's ball of radius "longest side" around the first vertex.
//! - `Bvh`: no per-triangle pre-test; a bounding volume hierarchy decides which triangles are
//!   tested (see [`crate::bvh`]). Listed here so that one enum names every mode.

use crate::ray::Ray;
use glam::Vec3;

/// How the angle comparison is computed. Both make the same decisions up to rounding exactly at
/// the threshold (a test checks it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AngleForm {
    /// The paper's: normalise both vectors, dot product, `acos`, compare in degrees.
    #[default]
    Acos,
    /// `dir . a >= cos(angle) |dir| |a|`, squared with the sign checked: no sqrt, no acos.
    Cosine,
}

impl AngleForm {
    pub fn name(self) -> &'static str {
        match self {
            AngleForm::Acos => "acos",
            AngleForm::Cosine => "cosine",
        }
    }
}

/// A culling mode: which pre-test runs before the full triangle test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CullMode {
    None,
    Angle {
        angle_deg: f32,
        form: AngleForm,
    },
    Distance,
    Sphere,
    Bvh,
    /// Embree 3 (cargo feature `embree`).
    Embree,
}

impl CullMode {
    /// The mode's name as used on the command line and in tables.
    pub fn name(&self) -> &'static str {
        match self {
            CullMode::None => "none",
            CullMode::Angle { .. } => "angle",
            CullMode::Distance => "distance",
            CullMode::Sphere => "sphere",
            CullMode::Bvh => "bvh",
            CullMode::Embree => "embree",
        }
    }

    /// Whether the mode is an accelerator (`Bvh`, `Embree`): it has one kernel of its own, so the
    /// brute-force kernel choice (scalar or SIMD) does not apply, and it needs no per-triangle
    /// pre-test data.
    pub fn is_accelerator(&self) -> bool {
        matches!(self, CullMode::Bvh | CullMode::Embree)
    }

    /// Whether the mode promises the same closest hit as `None` on every ray, bit for bit.
    /// Embree finds the same surfaces with its own triangle test, so its images may differ in
    /// the last bits; they are diffed and reported, but not held to bit-identity.
    pub fn is_conservative(&self) -> bool {
        !matches!(self, CullMode::Angle { .. } | CullMode::Embree)
    }

    /// Whether the mode skips triangles by a conservative per-triangle predicate (its margin
    /// covers origins up to [`COVERED_REACH_RATIO`] longest sides away).
    pub fn is_predicate_cull(&self) -> bool {
        matches!(self, CullMode::Distance | CullMode::Sphere)
    }

    /// The angle parameter, for modes that have one.
    pub fn angle_deg(&self) -> Option<f32> {
        match self {
            CullMode::Angle { angle_deg, .. } => Some(*angle_deg),
            _ => None,
        }
    }
}

/// Relative inflation of the longest side before squaring, so that rounding in the predicate can
/// never reject a triangle the full test hits. The distance from the ray to the vertex is computed
/// from `a = v0 - origin`, whose rounding error grows with `|a|`; 1e-3 covers origins up to ~10^4
/// longest sides away, far beyond any scene here, and changes how many triangles pass by a
/// negligible amount (the counters show it).
pub const REACH_MARGIN: f32 = 1e-3;

/// How far (in the triangle's own longest sides) a ray's origin may be from a triangle for the
/// margin above to keep the conservative predicates exact, with room to spare: a hostile review
/// built needles (apex 0.1 degree) that the sphere test lost at 8,300 longest sides from the
/// camera and the distance test at 16,600 (the default scenes stay under a few hundred). Past
/// it the runner warns; the image diff against `none` says whether pixels were lost.
pub const COVERED_REACH_RATIO: f32 = 2000.0;

/// Cold: the largest distance from `eye` to a triangle's first vertex over that triangle's
/// longest side, over the mesh (0 for a mesh without triangles; degenerate triangles skipped).
pub fn farthest_in_longest_sides(eye: Vec3, positions: &[Vec3], indices: &[[u32; 3]]) -> f32 {
    let mut worst = 0.0f32;
    for t in indices {
        let (a, b, c) = (positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]);
        let longest_sq = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
        if longest_sq > 0.0 {
            worst = worst.max((a - eye).length() / longest_sq.sqrt());
        }
    }
    worst
}

/// Cold: each triangle's squared reach for the distance comparison: its longest side (the paper's
/// pre-computation), inflated by [`REACH_MARGIN`], squared.
pub fn reach_sq(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<f32> {
    indices
        .iter()
        .map(|t| {
            let a = positions[t[0] as usize];
            let b = positions[t[1] as usize];
            let c = positions[t[2] as usize];
            let longest_sq = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
            let r = longest_sq.sqrt() * (1.0 + REACH_MARGIN);
            r * r
        })
        .collect()
}

/// Cold: each triangle's tight bounding sphere as `(centre, radius)`: the circumsphere of an acute
/// triangle, else the sphere on its longest edge; the radius is then the largest distance (in f32)
/// from the centre to a vertex, inflated by [`REACH_MARGIN`], so rounding cannot leave a vertex
/// (or a hit point) outside.
pub fn bounding_spheres(positions: &[Vec3], indices: &[[u32; 3]]) -> (Vec<Vec3>, Vec<f32>) {
    let mut centres = Vec::with_capacity(indices.len());
    let mut radii = Vec::with_capacity(indices.len());
    for t in indices {
        let p = [positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]];
        let q = p.map(|v| v.as_dvec3());
        // Edge opposite each vertex, squared.
        let l = [(q[1] - q[2]).length_squared(), (q[2] - q[0]).length_squared(), (q[0] - q[1]).length_squared()];
        let k = (0..3).max_by(|&a, &b| l[a].total_cmp(&l[b])).unwrap_or(0);
        // Obtuse or right at vertex k (or degenerate): the longest edge's midpoint.
        let (a, b) = (l[(k + 1) % 3], l[(k + 2) % 3]);
        let centre = if l[k] >= a + b {
            0.5 * (q[(k + 1) % 3] + q[(k + 2) % 3])
        } else {
            let (ab, ac) = (q[1] - q[0], q[2] - q[0]);
            let n = ab.cross(ac);
            q[0] + (ac.length_squared() * n.cross(ab) + ab.length_squared() * ac.cross(n)) / (2.0 * n.length_squared())
        };
        let c = centre.as_vec3();
        let r = p.iter().map(|v| (*v - c).length()).fold(0.0f32, f32::max) * (1.0 + REACH_MARGIN);
        centres.push(c);
        radii.push(r);
    }
    (centres, radii)
}

/// Cold: [`bounding_spheres`] in the layout [`SphereCull`] reads: the centres split into one array
/// per coordinate (`[x, y, z]`), and the radii.
pub fn bounding_spheres_soa(positions: &[Vec3], indices: &[[u32; 3]]) -> ([Vec<f32>; 3], Vec<f32>) {
    let (c, r) = bounding_spheres(positions, indices);
    ([c.iter().map(|v| v.x).collect(), c.iter().map(|v| v.y).collect(), c.iter().map(|v| v.z).collect()], r)
}

// ---------------------------------------------------------------------------------------------
// The predicates as free functions: one per mode, the single source of truth that the kernels and
// the table-driven tests both call.

/// Coefficients of `acos(x) ~ sqrt(1 - x) (A[0] + A[1] x + ... + A[7] x^7)` on `[0, 1]`,
/// Abramowitz and Stegun, Handbook of Mathematical Functions, formula 4.4.46 (absolute error at
/// most 2e-8).
#[allow(clippy::excessive_precision)] // the book's digits, as printed; rounded to f32 here
pub const ACOS_COEFFS: [f32; 8] = [
    1.570_796_305_0,
    -0.214_598_801_6,
    0.088_978_987_4,
    -0.050_174_304_6,
    0.030_891_881_0,
    -0.017_088_125_6,
    0.006_670_090_1,
    -0.001_262_491_1,
];

/// `acos(x)` for `x` in `[-1, 1]`, in radians: [`ACOS_COEFFS`] by Horner's rule (a multiply, then
/// an add: no fused multiply-add), `pi - acos(-x)` for negative `x`. The angle test uses this
/// rather than the platform's `acosf`, so that the SIMD kernel can compute the same numbers in
/// its lanes, and every platform decides the same. `acos(1) = 0` and `acos(-1) = pi` (as f32)
/// exactly; within 5e-7 of the true value on a grid of 2,000,001 points (4.0e-7 at worst; an f32
/// step is 2.4e-7 near pi), and monotone there (tests/cull.rs).
#[inline(always)]
pub fn acos(x: f32) -> f32 {
    let a = x.abs();
    let c = &ACOS_COEFFS;
    let p = ((((((c[7] * a + c[6]) * a + c[5]) * a + c[4]) * a + c[3]) * a + c[2]) * a + c[1]) * a + c[0];
    let r = (1.0 - a).sqrt() * p;
    if x < 0.0 { std::f32::consts::PI - r } else { r }
}

/// The paper's angle comparison, as the paper computes it (normalise, dot, arc cosine, compare
/// degrees; the arc cosine is [`acos`]). `dir_unit` is the normalised ray direction.
/// A ray that starts exactly on the vertex (`|a| = 0`) passes: the angle is undefined and the
/// triangle may be hit, so it is tested (the cosine form decides the same).
#[inline(always)]
pub fn angle_acos_pass(origin: Vec3, dir_unit: Vec3, v0: Vec3, angle_deg: f32) -> bool {
    let a = v0 - origin;
    let la = a.length();
    if la == 0.0 {
        return true;
    }
    let cos = (dir_unit.dot(a) / la).clamp(-1.0, 1.0);
    acos(cos).to_degrees() <= angle_deg
}

/// The angle comparison without sqrt or acos: `dir . a >= k |dir| |a|` with `k = cos(angle)`,
/// squared with the sign checked. `k2_dd = k * k * (dir . dir)` is computed once per ray.
#[inline(always)]
pub fn angle_cos_pass(origin: Vec3, dir: Vec3, v0: Vec3, k: f32, k2_dd: f32) -> bool {
    let a = v0 - origin;
    let dot = dir.dot(a);
    let rhs = k2_dd * a.length_squared();
    if k >= 0.0 { dot >= 0.0 && dot * dot >= rhs } else { dot >= 0.0 || dot * dot <= rhs }
}

/// The distance comparison: `|dir x a|^2 <= reach^2 |dir|^2` (no square root, no division).
/// `dd = dir . dir` is computed once per ray.
#[inline(always)]
pub fn distance_pass(origin: Vec3, dir: Vec3, dd: f32, v0: Vec3, reach_sq: f32) -> bool {
    let a = v0 - origin;
    dir.cross(a).length_squared() <= reach_sq * dd
}

/// Our sphere test: the line passes within `r` of the centre `c` (`|dir x (c - o)|^2 <= r^2 dd`)
/// and the sphere is not wholly behind the origin (`dir . (c - o) >= -r |dir|`). `dd = dir . dir`
/// and `len = |dir|` are computed once per ray.
#[inline(always)]
pub fn sphere_pass(origin: Vec3, dir: Vec3, dd: f32, len: f32, c: Vec3, r: f32) -> bool {
    let a = c - origin;
    dir.cross(a).length_squared() <= r * r * dd && dir.dot(a) >= -r * len
}

// ---------------------------------------------------------------------------------------------
// The predicates as types, for monomorphised kernels.

/// A per-triangle pre-test. `RayData` is computed once per ray; `pass` runs per triangle.
pub trait Predicate: Sync {
    /// False only for the no-op predicate: its evaluations are not counted as cull tests.
    const CULLS: bool;
    type RayData: Copy;
    fn ray_data(&self, ray: &Ray) -> Self::RayData;
    fn pass(&self, rd: &Self::RayData, i: usize, v0: Vec3) -> bool;
}

/// Mode `none`.
#[derive(Clone, Copy, Debug)]
pub struct NoCull;

impl Predicate for NoCull {
    const CULLS: bool = false;
    type RayData = ();
    #[inline(always)]
    fn ray_data(&self, _ray: &Ray) {}
    #[inline(always)]
    fn pass(&self, _rd: &(), _i: usize, _v0: Vec3) -> bool {
        true
    }
}

/// Mode `angle`, the paper's form.
#[derive(Clone, Copy, Debug)]
pub struct AngleAcos {
    pub angle_deg: f32,
}

impl Predicate for AngleAcos {
    const CULLS: bool = true;
    type RayData = (Vec3, Vec3);
    #[inline(always)]
    fn ray_data(&self, ray: &Ray) -> (Vec3, Vec3) {
        (ray.origin, ray.dir.normalize())
    }
    #[inline(always)]
    fn pass(&self, rd: &(Vec3, Vec3), _i: usize, v0: Vec3) -> bool {
        angle_acos_pass(rd.0, rd.1, v0, self.angle_deg)
    }
}

/// Mode `angle`, the sqrt-free form.
#[derive(Clone, Copy, Debug)]
pub struct AngleCosine {
    /// `cos(angle_deg)`.
    pub k: f32,
}

impl AngleCosine {
    pub fn new(angle_deg: f32) -> Self {
        AngleCosine { k: angle_deg.to_radians().cos() }
    }
}

impl Predicate for AngleCosine {
    const CULLS: bool = true;
    type RayData = (Vec3, Vec3, f32);
    #[inline(always)]
    fn ray_data(&self, ray: &Ray) -> (Vec3, Vec3, f32) {
        (ray.origin, ray.dir, self.k * self.k * ray.dir.length_squared())
    }
    #[inline(always)]
    fn pass(&self, rd: &(Vec3, Vec3, f32), _i: usize, v0: Vec3) -> bool {
        angle_cos_pass(rd.0, rd.1, v0, self.k, rd.2)
    }
}

/// Mode `distance`; `reach_sq[i]` from [`reach_sq`].
#[derive(Clone, Copy, Debug)]
pub struct DistanceCull<'a> {
    pub reach_sq: &'a [f32],
}

impl Predicate for DistanceCull<'_> {
    const CULLS: bool = true;
    type RayData = (Vec3, Vec3, f32);
    #[inline(always)]
    fn ray_data(&self, ray: &Ray) -> (Vec3, Vec3, f32) {
        (ray.origin, ray.dir, ray.dir.length_squared())
    }
    #[inline(always)]
    fn pass(&self, rd: &(Vec3, Vec3, f32), i: usize, v0: Vec3) -> bool {
        distance_pass(rd.0, rd.1, rd.2, v0, self.reach_sq[i])
    }
}

/// Slack of the shared-origin form ([`EyeTable`]), relative to `|w|^2`: `(d . w)^2` with a unit
/// `d` in f32 (its length off 1 by a rounding or two, the dot product's and the square's
/// roundings, `w`'s own and `k`'s) is within about `12 * 2^-24 |w|^2` of the exact
/// `|w|^2 - dist^2`; the threshold is lowered by `32 * 2^-24 |w|^2`, so the form passes every
/// triangle the exact comparison passes (tests/cull.rs aims lines just inside the reach of
/// vertices up to 10^4 reaches away) and a few more, which the full test then rejects.
pub const EYE_SLACK: f64 = 32.0 / (1u64 << 24) as f64;

/// The width of a light's [`EyeTable`] band ([`EyeTable::toward`]), relative to the distance
/// from the world origin to the light plus the farthest vertex from it: a shadow ray's line passes
/// within a few roundings of that of its light (`p + dist * l` against the light's position), far
/// inside this band.
pub const LIGHT_BAND: f32 = 1e-5;

/// The distance comparison's per-triangle data for rays through one point (the `eye` kernel,
/// [`DistanceEye`]): with `w = v0 - eye` and a unit direction `d`, Lagrange's identity gives
/// `|d x w|^2 = |w|^2 - (d . w)^2`, so "distance from `v0` to the line through `eye` at most the
/// reach" is `(d . w)^2 >= |w|^2 - reach^2`: one dot product per triangle instead of a
/// subtraction, a cross product and its squared length. `w` and `k` are computed once per point,
/// `k` in f64. A pinhole camera's primary rays all start at the eye ([`EyeTable::new`]); a shadow
/// ray's line passes through its light up to rounding ([`EyeTable::toward`], whose band `delta`
/// widens the reach: a line within `delta` of the point is within `reach + delta` of `v0` when
/// the ray's own line is within `reach`). So `k = |w|^2 - (reach + delta)^2`, lowered by
/// [`EYE_SLACK`] for the cancellation when the line passes near a far vertex. Not bit-identical
/// to [`distance_pass`]; never run by the `scalar` or `simd` kernels.
#[derive(Clone, Debug, Default)]
pub struct EyeTable {
    /// The shared point; a table with no triangles (`k` empty) matches no ray.
    pub eye: Vec3,
    /// How far from `eye` a ray's line may pass and take the table (0: rays from `eye` only).
    pub delta: f32,
    pub wx: Vec<f32>,
    pub wy: Vec<f32>,
    pub wz: Vec<f32>,
    pub k: Vec<f32>,
}

impl EyeTable {
    /// Cold: the table for rays from `eye` over first vertices `v0` and squared reaches `reach_sq`.
    pub fn new(v0: [&[f32]; 3], reach_sq: &[f32], eye: Vec3) -> Self {
        Self::with_band(v0, reach_sq, eye, 0.0)
    }

    /// Cold: the table for rays towards a light at `light` (their segments end there): band
    /// [`LIGHT_BAND`] times `|light| + max |v0 - light|`. Coordinates so large that the band is
    /// not finite give an empty table, which no ray takes (they keep the cross-product form).
    pub fn toward(v0: [&[f32]; 3], reach_sq: &[f32], light: Vec3) -> Self {
        let far = (0..reach_sq.len())
            .map(|i| (Vec3::new(v0[0][i], v0[1][i], v0[2][i]) - light).as_dvec3().length())
            .fold(0.0f64, f64::max);
        let band = (LIGHT_BAND as f64 * (light.as_dvec3().length() + far)) as f32;
        if !band.is_finite() {
            return EyeTable::default();
        }
        Self::with_band(v0, reach_sq, light, band)
    }

    /// Cold: the table for lines that pass within `delta` of `eye`.
    pub fn with_band(v0: [&[f32]; 3], reach_sq: &[f32], eye: Vec3, delta: f32) -> Self {
        let n = reach_sq.len();
        assert!(v0.iter().all(|a| a.len() == n), "EyeTable: arrays of different lengths");
        assert!(delta >= 0.0 && delta.is_finite(), "EyeTable: band {delta}");
        let (wx, wy, wz): (Vec<f32>, Vec<f32>, Vec<f32>) = (
            v0[0].iter().map(|x| x - eye.x).collect(),
            v0[1].iter().map(|y| y - eye.y).collect(),
            v0[2].iter().map(|z| z - eye.z).collect(),
        );
        let k = (0..n)
            .map(|i| {
                let ww = (wx[i] as f64).powi(2) + (wy[i] as f64).powi(2) + (wz[i] as f64).powi(2);
                let r = (reach_sq[i] as f64).sqrt() + delta as f64;
                (ww - r * r - EYE_SLACK * ww) as f32
            })
            .collect();
        EyeTable { eye, delta, wx, wy, wz, k }
    }

    /// Whether a ray from `origin` along `dir` whose segment ends at `t_end` takes this table:
    /// it starts at the eye, or (a finite `t_end`, a band) its end is within the band of it, with
    /// room for the rounding of the end point. Either way its line passes within `delta`.
    #[inline(always)]
    pub fn matches(&self, origin: Vec3, dir: Vec3, t_end: f32) -> bool {
        if self.k.is_empty() {
            return false;
        }
        if origin == self.eye {
            return true;
        }
        if self.delta == 0.0 || !t_end.is_finite() {
            return false;
        }
        let end = origin + t_end * dir;
        // |end - eye| plus a bound on the rounding of `end` (a few units of 2^-24 of its terms).
        let err = 1e-6 * (origin.abs().max_element() + t_end * dir.abs().max_element());
        (end - self.eye).length() + err <= self.delta
    }
}

/// `(d . w)^2 >= k` for a unit `d` ([`EyeTable`]).
#[inline(always)]
pub fn eye_pass(du: Vec3, w: Vec3, k: f32) -> bool {
    let dt = du.dot(w);
    dt * dt >= k
}

/// Mode `distance` in the `eye` kernel: the shared-point form ([`EyeTable`]) for a ray that one
/// of `tables` matches (the camera's eye, each light), the cross-product form with the ray's
/// direction scaled to unit length (the `fma` kernel's) for every other ray and for the padded
/// last step of a scan. The scalar [`Predicate::pass`] is that cross-product form.
#[derive(Clone, Copy, Debug)]
pub struct DistanceEye<'a> {
    pub reach_sq: &'a [f32],
    pub tables: &'a [EyeTable],
}

impl DistanceEye<'_> {
    /// The first table that ray (`origin`, `dir`) with segment end `t_end` takes, if any.
    #[inline(always)]
    pub fn table_of(&self, origin: Vec3, dir: Vec3, t_end: f32) -> Option<usize> {
        self.tables.iter().position(|t| t.matches(origin, dir, t_end))
    }
}

impl Predicate for DistanceEye<'_> {
    const CULLS: bool = true;
    /// Origin, direction, `|dir|^2` and the unit direction.
    type RayData = (Vec3, Vec3, f32, Vec3);
    #[inline(always)]
    fn ray_data(&self, ray: &Ray) -> Self::RayData {
        let dd = ray.dir.length_squared();
        (ray.origin, ray.dir, dd, ray.dir * (1.0 / dd.sqrt()))
    }
    #[inline(always)]
    fn pass(&self, rd: &Self::RayData, i: usize, v0: Vec3) -> bool {
        rd.3.cross(v0 - rd.0).length_squared() <= self.reach_sq[i]
    }
}

/// Mode `sphere`; per-triangle centres and radii from [`bounding_spheres_soa`], one array per
/// coordinate.
#[derive(Clone, Copy, Debug)]
pub struct SphereCull<'a> {
    pub cx: &'a [f32],
    pub cy: &'a [f32],
    pub cz: &'a [f32],
    pub r: &'a [f32],
}

impl Predicate for SphereCull<'_> {
    const CULLS: bool = true;
    type RayData = (Vec3, Vec3, f32, f32);
    #[inline(always)]
    fn ray_data(&self, ray: &Ray) -> (Vec3, Vec3, f32, f32) {
        let dd = ray.dir.length_squared();
        (ray.origin, ray.dir, dd, dd.sqrt())
    }
    #[inline(always)]
    fn pass(&self, rd: &(Vec3, Vec3, f32, f32), i: usize, _v0: Vec3) -> bool {
        let c = Vec3::new(self.cx[i], self.cy[i], self.cz[i]);
        sphere_pass(rd.0, rd.1, rd.2, rd.3, c, self.r[i])
    }
}
