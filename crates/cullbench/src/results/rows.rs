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
    pub time_s: f64,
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
    #[serde(default)]
    pub cost_full_ns: Option<f64>,
    #[serde(default)]
    pub cost_full_after_pass_ns: Option<f64>,
    #[serde(default)]
    pub predicted_ratio: Option<f64>,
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
                Counters { $($name: self.$name,)* }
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
);

impl SummaryRow {
    /// Whether the cell ran the SIMD brute-force kernel.
    pub fn is_simd(&self) -> bool {
        self.kernel == Kernel::Simd.name()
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
        };
        let mut r = SummaryRow::default();
        r.set_counters(&c);
        assert_eq!(r.counters(), c);
        assert_eq!(r.rays_total, 10);
        let named = named_counters(&c);
        assert_eq!(named.iter().map(|x| x.0).collect::<Vec<_>>(), COUNTER_NAMES);
        assert_eq!(named.iter().map(|x| x.1).sum::<u64>(), 45);
    }
}
