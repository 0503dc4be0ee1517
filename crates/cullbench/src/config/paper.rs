//! The paper's figures (results/paper/*.csv), matched to our cells by triangle count, mode and angle.

use anyhow::{Context, Result};
use std::collections::HashMap;
use std::path::Path;
use tracer::CullMode;

#[derive(Clone, Debug)]
pub struct PaperRow {
    /// The paper's name for the mesh.
    pub mesh: String,
    pub triangles: u64,
    pub mode: String,
    pub angle_deg: Option<f64>,
    pub time_s: f64,
}

#[derive(Clone, Debug)]
pub struct PaperFigures {
    pub rows: Vec<PaperRow>,
}

impl PaperFigures {
    /// Reads a CSV with at least the columns `mesh, triangles, mode, time_s` (and `angle_deg` for
    /// angle rows).
    pub fn load(path: &Path) -> Result<PaperFigures> {
        let mut r = csv::Reader::from_path(path).with_context(|| format!("{}: cannot read", path.display()))?;
        let mut rows = Vec::new();
        for (i, rec) in r.deserialize::<HashMap<String, String>>().enumerate() {
            let rec = rec.with_context(|| format!("{}: row {}: malformed", path.display(), i + 2))?;
            let get = |k: &str| {
                rec.get(k).cloned().with_context(|| format!("{}: row {}: no column `{k}`", path.display(), i + 2))
            };
            let num = |k: &str| -> Result<f64> {
                get(k)?
                    .trim()
                    .parse::<f64>()
                    .with_context(|| format!("{}: row {}: `{k}` is not a number", path.display(), i + 2))
            };
            rows.push(PaperRow {
                mesh: get("mesh")?,
                triangles: num("triangles")? as u64,
                mode: get("mode")?,
                angle_deg: rec.get("angle_deg").and_then(|s| s.trim().parse().ok()),
                time_s: num("time_s")?,
            });
        }
        Ok(PaperFigures { rows })
    }

    /// The paper's time for this mesh size and mode, and its ratio to the paper's `none` time of
    /// the same mesh. Both angle forms map to the paper's angle rows.
    pub fn lookup(&self, triangles: u64, mode: &CullMode) -> (Option<f64>, Option<f64>) {
        let find = |name: &str, angle: Option<f32>| {
            self.rows.iter().find(|r| {
                r.triangles == triangles
                    && r.mode == name
                    && match angle {
                        Some(a) => r.angle_deg.is_some_and(|p| (p - a as f64).abs() < 1e-6),
                        None => true,
                    }
            })
        };
        let t = find(mode.name(), mode.angle_deg()).map(|r| r.time_s);
        let none = find("none", None).map(|r| r.time_s);
        (t, t.zip(none).map(|(a, b)| a / b))
    }

    /// The paper's name for a mesh of this size.
    pub fn mesh_name(&self, triangles: u64) -> Option<&str> {
        self.rows.iter().find(|r| r.triangles == triangles).map(|r| r.mesh.as_str())
    }
}
