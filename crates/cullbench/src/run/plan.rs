//! What a run will do: its cells (mode x kernel, each with its reference), their labels, the
//! meshes' folder-safe names, and which meshes are left to run.

use crate::config::experiment::Experiment;
use crate::mesh::source;
use crate::results::SummaryRow;
use crate::results::labels::cell_label;
use std::path::Path;
use tracer::{CullMode, Kernel};

pub struct Plan {
    /// Every mode with every kernel (an accelerator once, as scalar).
    pub cells: Vec<(CullMode, Kernel)>,
    /// Index of each cell's reference: the reference mode run with the same kernel.
    pub ref_of: Vec<usize>,
    /// Each cell's label (`distance-simd`).
    pub labels: Vec<String>,
    /// Each mesh's name in the folder (`summary.csv`'s `mesh`, image file names), unique.
    pub slugs: Vec<String>,
}

/// A short file-name-safe name for a mesh spec: the file stem, or `sphere-N`.
pub fn mesh_slug(spec: &str) -> String {
    let base = match spec.strip_prefix(source::GENERATED_PREFIX) {
        Some(rest) => rest.replace(':', "-"),
        None => Path::new(spec).file_stem().and_then(|s| s.to_str()).unwrap_or("mesh").to_string(),
    };
    base.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

impl Plan {
    pub fn new(exp: &Experiment) -> Plan {
        let mut cells: Vec<(CullMode, Kernel)> = Vec::new();
        for (ki, &k) in exp.kernels.iter().enumerate() {
            for &m in &exp.modes {
                if m.is_accelerator() && ki > 0 {
                    continue;
                }
                cells.push((m, if m.is_accelerator() { Kernel::Scalar } else { k }));
            }
        }
        let ref_of = cells
            .iter()
            .map(|&(_, k)| cells.iter().position(|&(m, k2)| m == exp.modes[0] && k2 == k).unwrap_or(0))
            .collect();
        let labels = cells.iter().map(|(m, k)| cell_label(m, *k)).collect();
        let mut slugs: Vec<String> = Vec::new();
        for (spec, _) in &exp.meshes {
            let mut s = mesh_slug(spec);
            if slugs.contains(&s) {
                s = format!("{s}-{}", slugs.len());
            }
            slugs.push(s);
        }
        Plan { cells, ref_of, labels, slugs }
    }

    /// The meshes (indices) still to run: this shard's, without those whose every cell is in `done`.
    pub fn todo(&self, done: &[SummaryRow], shard: Option<(usize, usize)>) -> Vec<usize> {
        (0..self.slugs.len())
            .filter(|i| shard.is_none_or(|(k, n)| i % n == k - 1))
            .filter(|&i| !self.labels.iter().all(|l| done.iter().any(|r| r.mesh == self.slugs[i] && &r.mode == l)))
            .collect()
    }

    /// The experiment's row order (mesh order, then cell order), whatever order meshes ran in.
    pub fn order(&self, r: &SummaryRow) -> (usize, usize) {
        (
            self.slugs.iter().position(|s| *s == r.mesh).unwrap_or(usize::MAX),
            self.labels.iter().position(|l| *l == r.mode).unwrap_or(usize::MAX),
        )
    }
}
