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

/// Unique names: a name already taken gets the first free `-2`, `-3`, ... (`x.obj`, `x-2.obj`
/// and `sub/x.obj` become `x`, `x-2`, `x-3`); a mesh's own name wins over a suffix made for an
/// earlier mesh, so no two meshes share a name and no cell is lost.
pub fn unique_slugs(base: &[String]) -> Vec<String> {
    let mut slugs: Vec<String> = Vec::new();
    for (i, s) in base.iter().enumerate() {
        let mut name = s.clone();
        let mut k = 2;
        while slugs.contains(&name) || (name != *s && base[i + 1..].contains(&name)) {
            name = format!("{s}-{k}");
            k += 1;
        }
        slugs.push(name);
    }
    slugs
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
        // One name per group (mesh x condition): the mesh's, unique, then `@condition` if any.
        let mesh_names = unique_slugs(&exp.meshes.iter().map(|(spec, _)| mesh_slug(spec)).collect::<Vec<_>>());
        let slugs = exp
            .groups()
            .iter()
            .map(|&(m, c)| match exp.conditions[c].name.as_str() {
                "" => mesh_names[m].clone(),
                name => format!("{}@{name}", mesh_names[m]),
            })
            .collect();
        Plan { cells, ref_of, labels, slugs }
    }

    /// The groups (indices into `Experiment::groups`) still to run: this shard's, without those
    /// whose every cell is in `done`.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colliding_mesh_names_all_stay_distinct() {
        let v = |xs: &[&str]| xs.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(unique_slugs(&v(&["x", "x-2", "x"])), v(&["x", "x-2", "x-3"]));
        assert_eq!(unique_slugs(&v(&["x", "x", "x-2"])), v(&["x", "x-3", "x-2"]));
        assert_eq!(unique_slugs(&v(&["a", "a", "a"])), v(&["a", "a-2", "a-3"]));
        assert_eq!(mesh_slug("sub/x.obj"), "x");
        assert_eq!(mesh_slug("generated:sphere:600"), "sphere-600");
    }
}
