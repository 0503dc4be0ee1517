//! The paper's figures (results/paper/*.csv), matched to our cells by triangle count, mode and angle.

use crate::results::input::{MAX_TABLE_BYTES, read_input};
use crate::results::rows::{MAX_TIME_S, MIN_TIME_S};
use anyhow::{Context, Result, bail};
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
        let bytes = read_input(path, "paper figures", MAX_TABLE_BYTES)?;
        let mut r = csv::Reader::from_reader(bytes.as_slice());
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
            let triangles = num("triangles")?;
            if !((1.0..=1e12).contains(&triangles) && triangles.fract() == 0.0) {
                bail!(
                    "{}: row {}: `triangles` = {triangles} is not a whole number in [1, 1e12]",
                    path.display(),
                    i + 2
                );
            }
            let row = PaperRow {
                mesh: get("mesh")?,
                triangles: triangles as u64,
                mode: get("mode")?,
                angle_deg: rec.get("angle_deg").and_then(|s| s.trim().parse().ok()),
                time_s: num("time_s")?,
            };
            if !(row.time_s.is_finite() && row.time_s >= MIN_TIME_S && row.time_s <= MAX_TIME_S) {
                bail!(
                    "{}: row {}: `time_s` = {} is not a time in [{MIN_TIME_S}, {MAX_TIME_S}] s",
                    path.display(),
                    i + 2,
                    row.time_s
                );
            }
            if row.angle_deg.is_some_and(|a| !(a > 0.0 && a <= 180.0)) {
                bail!("{}: row {}: `angle_deg` is outside (0, 180]", path.display(), i + 2);
            }
            // One figure a cell: a second row of the same mesh size, mode and angle would be
            // chosen silently over the first (or the other way round).
            let same =
                |p: &PaperRow| p.triangles == row.triangles && p.mode == row.mode && p.angle_deg == row.angle_deg;
            if let Some(k) = rows.iter().position(same) {
                bail!(
                    "{}: rows {} and {}: the same mesh size, mode and angle twice ({} triangles, mode {})",
                    path.display(),
                    k + 2,
                    i + 2,
                    row.triangles,
                    crate::results::escape::excerpt(&row.mode, 40)
                );
            }
            rows.push(row);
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
