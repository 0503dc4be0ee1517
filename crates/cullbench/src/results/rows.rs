//! The rows of a run folder: `raw.csv` (one timing sample per row) and `summary.csv` (one cell,
//! mesh x mode, per row). Flat structs in long format with units in the column names, so the csv
//! crate writes them as they are; the work counters' column list is written once, in
//! [`counter_columns!`].

use serde::{Deserialize, Serialize};
use tracer::{Counters, Kernel};

/// One timing sample.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RawRow {
    pub experiment: String,
    pub mesh: String,
    pub mode: String,
    pub angle_deg: Option<f32>,
    pub width: u32,
    pub height: u32,
    pub threads: usize,
    /// 0-based repetition (round) index.
    pub repetition: u32,
    /// Position of this render within its round (0 = first).
    pub position: u32,
    /// Seconds per render: the sample's total time over its `iterations`.
    pub time_s: f64,
    /// Renders in the sample (runs made before batching: 1).
    #[serde(default = "one")]
    pub iterations: u32,
    /// Other processes' CPU load during the sample's round, in cores (`run::yardstick`); empty
    /// in runs made before it was measured, or where `/proc/stat` cannot be read.
    #[serde(default)]
    pub load_cores: Option<f64>,
    /// Timed passes of the round this sample is the fastest of (the experiment's `passes`; runs
    /// made before passes: 1).
    #[serde(default = "one")]
    pub passes: u32,
}

fn one() -> u32 {
    1
}

/// One cell (mesh x mode): flat, long format, units in the column names.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct SummaryRow {
    pub experiment: String,
    pub mesh: String,
    pub mesh_spec: String,
    pub triangles: u64,
    pub vertices: u64,
    pub longest_side_avg: f64,
    pub neighbors_avg: f64,
    /// The mode's label: none, distance, angle-30, angle-30-cosine.
    pub mode: String,
    /// The mode's family: none, angle, distance.
    pub mode_kind: String,
    pub angle_deg: Option<f32>,
    pub angle_form: Option<String>,
    /// `scalar` or `simd` (`bvh` has one kernel, reported as scalar).
    pub kernel: String,
    pub reference: String,
    pub conservative: bool,
    pub width: u32,
    pub height: u32,
    pub threads: usize,
    pub repetitions: u32,
    pub warmup: u32,
    pub time_median_s: f64,
    pub time_min_s: f64,
    pub time_max_s: f64,
    pub time_mad_s: f64,
    pub ratio_vs_ref: f64,
    pub ratio_ci_low: f64,
    pub ratio_ci_high: f64,
    pub preprocess_s: f64,
    pub rays_total: u64,
    pub rays_primary: u64,
    pub rays_shadow: u64,
    pub rays_reflection: u64,
    pub rays_refraction: u64,
    pub cull_tests: u64,
    pub triangle_tests: u64,
    pub triangle_hits: u64,
    pub object_tests: u64,
    pub nodes_visited: u64,
    /// `cull_tests` and `triangle_tests` by ray kind (0 in runs made before they existed).
    #[serde(default)]
    pub cull_tests_primary: u64,
    #[serde(default)]
    pub cull_tests_shadow: u64,
    #[serde(default)]
    pub cull_tests_reflection: u64,
    #[serde(default)]
    pub cull_tests_refraction: u64,
    #[serde(default)]
    pub triangle_tests_primary: u64,
    #[serde(default)]
    pub triangle_tests_shadow: u64,
    #[serde(default)]
    pub triangle_tests_reflection: u64,
    #[serde(default)]
    pub triangle_tests_refraction: u64,
    pub tests_ratio_vs_ref: f64,
    pub pixels_differing: u64,
    pub pixels_differing_fraction: f64,
    pub max_abs_diff: u8,
    pub mean_abs_diff: f64,
    pub psnr_db: f64,
    pub ssim: f64,
    pub hit_id_mismatches: u64,
    pub corrupted: bool,
    /// The paper's mesh of the same triangle count, when the experiment names a paper CSV.
    pub paper_mesh: Option<String>,
    pub paper_time_s: Option<f64>,
    pub paper_ratio: Option<f64>,
    pub image: String,
    pub diff_image: String,
    pub tests_image: String,
    /// Measurement warnings, separated by "; ".
    pub warnings: String,
    /// The cost model (scalar brute-force cells with the Möller–Trumbore test and reference
    /// `none`; see `tracer::calibrate`): this mode's predicate cost, the full test's cost on any
    /// triangle and on a triangle that passed the predicate, ns per (ray, triangle) on one thread,
    /// measured on this mesh after the timed rounds; and the predicted ratio to `none`,
    /// `(pred x cull_tests + full_after_pass x triangle_tests) / (full x triangle_tests of none)`.
    #[serde(default)]
    pub cost_pred_ns: Option<f64>,
    /// The instructions of the cell's render counted by Valgrind's callgrind on one thread
    /// (`run --metric instructions`, `run::instructions`): the work, not the time. Empty
    /// otherwise.
    #[serde(default)]
    pub instructions: Option<u64>,
    #[serde(default)]
    pub cost_full_ns: Option<f64>,
    #[serde(default)]
    pub cost_full_after_pass_ns: Option<f64>,
    #[serde(default)]
    pub predicted_ratio: Option<f64>,
    /// The full test's cost on a triangle that passed the predicate for rays leaving the mesh's
    /// surface (`tracer::calibrate::surface_rays`): the kept tests of secondary and shadow rays.
    #[serde(default)]
    pub cost_full_after_pass_surface_ns: Option<f64>,
    /// The experiment's condition this cell ran under (`conditions`; empty without them) and its
    /// full ray/triangle test (`mt`, `watertight`, `geometric`; empty in older runs).
    #[serde(default)]
    pub condition: String,
    #[serde(default)]
    pub triangle_test: String,
    /// The relative half-width of the 95 % interval of `ratio_vs_ref` the run reached (0.021:
    /// +-2.1 %); empty for a reference cell and in runs made before it existed.
    #[serde(default)]
    pub precision_reached: Option<f64>,
    /// The first preparation of the cell's mesh (cold); `preprocess_s` is the median of
    /// `repetitions` more (warm). Empty in runs made before it existed, whose `preprocess_s` was
    /// the cold one.
    #[serde(default)]
    pub preprocess_cold_s: Option<f64>,
    /// The order-statistic interval of the median time (`analysis::cells`), and the exact
    /// confidence of the cell's intervals (0.9375 with 5 rounds). Empty in older runs.
    #[serde(default)]
    pub time_ci_low_s: Option<f64>,
    #[serde(default)]
    pub time_ci_high_s: Option<f64>,
    #[serde(default)]
    pub ci_confidence: Option<f64>,
    /// The median per-round time over the yardstick's (absolute time on the round's machine);
    /// empty in runs made before the yardstick.
    #[serde(default)]
    pub time_vs_yardstick: Option<f64>,
    /// The smallest change a comparison with an equal run would detect (power 0.8, level 1 %),
    /// relative: of the ratio, and of the time against the yardstick.
    #[serde(default)]
    pub detectable_ratio: Option<f64>,
    #[serde(default)]
    pub detectable_time: Option<f64>,
    /// Rounds run while another process loaded the machine (`results::limits::BUSY_CORES`).
    #[serde(default)]
    pub busy_rounds: Option<u32>,
    /// Renders per timed sample (the sample lasts at least the experiment's `min_sample_s`).
    #[serde(default)]
    pub iterations: Option<u32>,
    /// The SHA-256 of the render's RGB pixels (`analysis::image_diff::digest`, 64 hex digits), so
    /// a copy of the run that keeps no renders (results/) still compares images exactly; empty
    /// in runs made before it (`report` fills it from the PNG where the folder has it).
    #[serde(default)]
    pub image_sha256: String,
}

/// The work counters a cell records: one list, from which the conversions to and from the tracer's
/// [`Counters`] and the named values (`render --json`, `compare`) are made.
macro_rules! counter_columns {
    ($($name:ident),* $(,)?) => {
        /// The counters' column names, in column order.
        pub const COUNTER_NAMES: &[&str] = &[$(stringify!($name)),*];

        /// The counters as (column name, value), in column order.
        pub fn named_counters(c: &Counters) -> Vec<(&'static str, u64)> {
            vec![$((stringify!($name), c.$name)),*]
        }

        impl SummaryRow {
            /// The cell's counters as the tracer's type.
            pub fn counters(&self) -> Counters {
                Counters { $($name: self.$name,)* ..Counters::default() }
            }

            /// Sets the cell's counter columns from a counting render.
            pub fn set_counters(&mut self, c: &Counters) {
                $(self.$name = c.$name;)*
                self.rays_total = c.rays_total();
            }
        }
    };
}

counter_columns!(
    rays_primary,
    rays_shadow,
    rays_reflection,
    rays_refraction,
    cull_tests,
    triangle_tests,
    triangle_hits,
    object_tests,
    nodes_visited,
    cull_tests_primary,
    cull_tests_shadow,
    cull_tests_reflection,
    cull_tests_refraction,
    triangle_tests_primary,
    triangle_tests_shadow,
    triangle_tests_reflection,
    triangle_tests_refraction,
);

/// The per-kind counter columns (a run made before they existed has them all 0).
pub const BY_KIND: [&str; 8] = [
    "cull_tests_primary",
    "cull_tests_shadow",
    "cull_tests_reflection",
    "cull_tests_refraction",
    "triangle_tests_primary",
    "triangle_tests_shadow",
    "triangle_tests_reflection",
    "triangle_tests_refraction",
];

impl SummaryRow {
    /// Ray kind `k`'s (cull tests, full tests): 0 primary, 1 shadow, 2 reflection, 3 refraction.
    pub fn tests_of_kind(&self, k: usize) -> (u64, u64) {
        match k {
            0 => (self.cull_tests_primary, self.triangle_tests_primary),
            1 => (self.cull_tests_shadow, self.triangle_tests_shadow),
            2 => (self.cull_tests_reflection, self.triangle_tests_reflection),
            _ => (self.cull_tests_refraction, self.triangle_tests_refraction),
        }
    }

    /// The tests by ray kind, summed: (cull tests, full tests).
    fn by_kind_sums(&self) -> (u64, u64) {
        (0..4).map(|k| self.tests_of_kind(k)).fold((0, 0), |(a, b), (c, t)| (a + c, b + t))
    }

    /// Whether the row records its tests by ray kind (runs made before that have the columns 0).
    pub fn has_by_kind(&self) -> bool {
        self.by_kind_sums() != (0, 0)
    }

    /// Whether the cell ran the SIMD brute-force kernel.
    pub fn is_simd(&self) -> bool {
        self.kernel == Kernel::Simd.name()
    }

    /// Whether the cell ran the SIMD kernel's fma form (or its eye variant, which differs only in
    /// the distance comparison of primary rays).
    pub fn is_fma(&self) -> bool {
        self.kernel == Kernel::Fma.name() || self.kernel == Kernel::Eye.name()
    }

    /// Whether the cell ran the scalar kernel (the paper's algorithm; the BVH reports as scalar).
    pub fn is_scalar(&self) -> bool {
        self.kernel == Kernel::Scalar.name()
    }

    /// Whether this cell is its own reference (`none` against `none`).
    pub fn is_reference(&self) -> bool {
        self.mode == self.reference
    }

    /// A conservative cell whose image or primary hits differ from its reference's.
    pub fn conservative_failure(&self) -> bool {
        self.conservative && (self.pixels_differing > 0 || self.hit_id_mismatches > 0)
    }
}

/// The largest time in seconds a row may hold (about four months): anything larger is a corrupt
/// or hand-edited file, and would only break the plots' axes.
pub const MAX_TIME_S: f64 = 1e7;
/// Ratios outside `[1 / MAX_RATIO, MAX_RATIO]` are corrupt for the same reason.
pub const MAX_RATIO: f64 = 1e9;

/// Whether `s` is a render digest as summary.csv's `image_sha256` holds it: 64 lowercase hex
/// digits (`analysis::image_diff::digest`).
pub fn is_digest(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
}

/// A path a run folder names (an image) that stays inside the folder and is inert in every sink
/// it reaches (a file name, a Markdown link, an HTML attribute): `images/NAME.png` with NAME of
/// letters, digits and `. _ @ -`, the characters of the names runs write (mesh slug, condition,
/// cell label).
pub fn is_safe_image_path(p: &str) -> bool {
    p.strip_prefix("images/").and_then(|n| n.strip_suffix(".png")).is_some_and(|name| {
        !name.is_empty()
            && !name.starts_with('.')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '@' | '-'))
    })
}

/// The smallest time other than 0 a row may hold: a nanosecond, the clock's resolution. Below it
/// (5e-324, a denormal) a value is corrupt, and a log axis from it to a real time spans over
/// 300 decades (the plots hung on one).
pub const MIN_TIME_S: f64 = 1e-9;

fn check_time(name: &str, t: f64) -> Result<(), String> {
    if t == 0.0 || (t.is_finite() && (MIN_TIME_S..=MAX_TIME_S).contains(&t)) {
        Ok(())
    } else {
        Err(format!("`{name}` = {t} is not a time in [{MIN_TIME_S}, {MAX_TIME_S}] s (or 0)"))
    }
}

fn check_ratio(name: &str, r: f64) -> Result<(), String> {
    if (1.0 / MAX_RATIO..=MAX_RATIO).contains(&r) {
        Ok(())
    } else {
        Err(format!("`{name}` = {r} is not a ratio in [1e-9, 1e9]"))
    }
}

fn check_angle(a: Option<f32>) -> Result<(), String> {
    match a {
        Some(a) if !(a > 0.0 && a <= 180.0) => Err(format!("`angle_deg` = {a} is outside (0, 180]")),
        _ => Ok(()),
    }
}

fn check_size(width: u32, height: u32) -> Result<(), String> {
    let side = 1..=super::limits::MAX_IMAGE_SIDE;
    if side.contains(&width) && side.contains(&height) {
        Ok(())
    } else {
        Err(format!("{width}x{height} is not an image size (1 to {} per side)", super::limits::MAX_IMAGE_SIDE))
    }
}

impl SummaryRow {
    /// Whether the row's values can be trusted to be what a run writes: times, ratios and angles
    /// in range, image paths inside the run folder. `Err` says which column is wrong.
    pub fn check(&self) -> Result<(), String> {
        check_size(self.width, self.height)?;
        check_angle(self.angle_deg)?;
        for (name, t) in [
            ("time_median_s", self.time_median_s),
            ("time_min_s", self.time_min_s),
            ("time_max_s", self.time_max_s),
            ("time_mad_s", self.time_mad_s),
            ("preprocess_s", self.preprocess_s),
        ] {
            check_time(name, t)?;
        }
        self.preprocess_cold_s.map_or(Ok(()), |t| check_time("preprocess_cold_s", t))?;
        self.paper_time_s.map_or(Ok(()), |t| check_time("paper_time_s", t))?;
        for (name, r) in [
            ("ratio_vs_ref", self.ratio_vs_ref),
            ("ratio_ci_low", self.ratio_ci_low),
            ("ratio_ci_high", self.ratio_ci_high),
        ] {
            check_ratio(name, r)?;
        }
        for (name, r) in [("paper_ratio", self.paper_ratio), ("predicted_ratio", self.predicted_ratio)] {
            r.map_or(Ok(()), |r| check_ratio(name, r))?;
        }
        for (name, c) in [
            ("cost_pred_ns", self.cost_pred_ns),
            ("cost_full_ns", self.cost_full_ns),
            ("cost_full_after_pass_ns", self.cost_full_after_pass_ns),
        ] {
            // Nanoseconds per test: 0 for a mode without a predicate.
            c.map_or(Ok(()), |c| check_time(name, c))?;
        }
        let (cull, tri) = self.by_kind_sums();
        if (cull, tri) != (0, 0) && (cull != self.cull_tests || tri != self.triangle_tests) {
            return Err(format!(
                "the tests by ray kind ({cull} cull, {tri} full) do not sum to `cull_tests` = {} and \
                 `triangle_tests` = {}",
                self.cull_tests, self.triangle_tests
            ));
        }
        for (name, v) in [
            ("longest_side_avg", self.longest_side_avg),
            ("neighbors_avg", self.neighbors_avg),
            ("mean_abs_diff", self.mean_abs_diff),
            ("ssim", self.ssim),
        ] {
            if !v.is_finite() || (v != 0.0 && v.abs() < f64::MIN_POSITIVE) {
                return Err(format!("`{name}` = {v} is not a finite number"));
            }
        }
        if self.psnr_db.is_nan() {
            return Err("`psnr_db` is not a number".into());
        }
        if let Some(p) = self.precision_reached
            && !(p.is_finite() && p >= 0.0)
        {
            return Err(format!("`precision_reached` = {p} is not a relative width"));
        }
        if !(self.tests_ratio_vs_ref.is_finite() && self.tests_ratio_vs_ref >= 0.0) {
            return Err(format!("`tests_ratio_vs_ref` = {} is not a ratio", self.tests_ratio_vs_ref));
        }
        if !(0.0..=1.0).contains(&self.pixels_differing_fraction) {
            return Err(format!("`pixels_differing_fraction` = {} is not in [0, 1]", self.pixels_differing_fraction));
        }
        if !(self.image_sha256.is_empty() || is_digest(&self.image_sha256)) {
            return Err(format!(
                "`image_sha256` = {:?} is not 64 lowercase hex digits",
                crate::results::escape::excerpt(&self.image_sha256, 70)
            ));
        }
        if self.mesh.is_empty() || self.mode.is_empty() {
            return Err("`mesh` and `mode` must not be empty".into());
        }
        for (name, p) in [("image", &self.image), ("diff_image", &self.diff_image), ("tests_image", &self.tests_image)]
        {
            let required = name == "image";
            if (required || !p.is_empty()) && !is_safe_image_path(p) {
                return Err(format!("`{name}` = {p:?} is not a PNG under images/ inside the run folder"));
            }
        }
        Ok(())
    }
}

impl RawRow {
    /// As [`SummaryRow::check`].
    pub fn check(&self) -> Result<(), String> {
        check_size(self.width, self.height)?;
        check_angle(self.angle_deg)?;
        check_time("time_s", self.time_s)?;
        if self.iterations == 0 {
            return Err("`iterations` = 0: a sample has at least one render".into());
        }
        if !(1..=super::limits::MAX_PASSES).contains(&self.passes) {
            return Err(format!("`passes` = {} is not a number of passes", self.passes));
        }
        match self.load_cores {
            Some(l) if !(l.is_finite() && (0.0..=1e6).contains(&l)) => Err(format!("`load_cores` = {l} is not a load")),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_round_trip_through_a_row() {
        let c = Counters {
            rays_primary: 1,
            rays_shadow: 2,
            rays_reflection: 3,
            rays_refraction: 4,
            cull_tests: 5,
            triangle_tests: 6,
            triangle_hits: 7,
            object_tests: 8,
            nodes_visited: 9,
            cull_tests_primary: 1,
            cull_tests_shadow: 1,
            cull_tests_reflection: 1,
            cull_tests_refraction: 2,
            triangle_tests_primary: 1,
            triangle_tests_shadow: 2,
            triangle_tests_reflection: 2,
            triangle_tests_refraction: 1,
            ..Counters::default()
        };
        let mut r = SummaryRow::default();
        r.set_counters(&c);
        assert_eq!(r.counters(), c);
        assert_eq!(r.rays_total, 10);
        assert!(r.has_by_kind());
        let named = named_counters(&c);
        assert_eq!(named.iter().map(|x| x.0).collect::<Vec<_>>(), COUNTER_NAMES);
        assert_eq!(named.iter().map(|x| x.1).sum::<u64>(), 45 + 11);
    }

    fn good_row() -> SummaryRow {
        SummaryRow {
            mesh: "m".into(),
            mode: "none".into(),
            width: 8,
            height: 6,
            time_median_s: 0.5,
            ratio_vs_ref: 1.0,
            ratio_ci_low: 1.0,
            ratio_ci_high: 1.0,
            image: "images/m__none.png".into(),
            ..SummaryRow::default()
        }
    }

    #[test]
    fn rows_out_of_range_or_pointing_outside_the_folder_are_refused() {
        assert_eq!(good_row().check(), Ok(()));
        let bad: [fn(&mut SummaryRow); 11] = [
            |r| r.triangle_tests_shadow = r.triangle_tests + 1,
            |r| r.time_median_s = f64::INFINITY,
            |r| r.time_max_s = 1e308,
            |r| r.ratio_vs_ref = 5e-324,
            |r| r.time_median_s = 5e-324,
            |r| r.ratio_ci_high = f64::NAN,
            |r| r.angle_deg = Some(f32::INFINITY),
            |r| r.image = "../../etc/passwd.png".into(),
            |r| r.image = "/tmp/x.png".into(),
            |r| r.diff_image = "images/../../x.png".into(),
            |r| r.width = 0,
        ];
        for (i, f) in bad.iter().enumerate() {
            let mut r = good_row();
            f(&mut r);
            assert!(r.check().is_err(), "case {i} passed: {r:?}");
        }
        assert!(is_safe_image_path("images/a__b.png"));
        assert!(!is_safe_image_path("images/sub/a.png"));
        assert!(!is_safe_image_path("images/a.txt"));
        assert!(!is_safe_image_path("images/..png") && !is_safe_image_path("images/a b.png"));
        assert!(!is_safe_image_path("images/<img src=x>.png") && !is_safe_image_path("images/a)(.png"));
        assert!(is_safe_image_path("images/sphere-600@mt__angle-22.5-cosine__diff.png"));
    }
}
