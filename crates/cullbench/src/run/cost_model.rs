//! The cost model's per-test costs (see `tracer::calibrate`), measured on a mesh after its timed
//! rounds, and each cell's predicted ratio to `none`:
//! `(c_pred x cull_tests + c_full' x triangle_tests) / (c_full x triangle_tests of none)`.
//! Only scalar brute-force cells whose reference is `none`, with the group's full test.

use super::measure::Group;
use crate::results::SummaryRow;
use tracer::{CullMode, Kernel};

/// Adds the cost columns to a group's rows (`rows[k]` is cell `k` of the plan).
pub fn add_costs(g: &Group, rows: &mut [SummaryRow]) {
    let plan = g.plan;
    let model_cells: Vec<usize> = (0..plan.cells.len())
        .filter(|&k| {
            let (mode, kernel) = plan.cells[k];
            kernel == Kernel::Scalar && !mode.is_accelerator() && plan.cells[plan.ref_of[k]].0 == CullMode::None
        })
        .collect();
    if model_cells.is_empty() {
        return;
    }
    g.progress.detail(format!("{}: per-test costs for the cost model", g.slug));
    let modes: Vec<CullMode> = model_cells.iter().map(|&k| plan.cells[k].0).collect();
    // About 4 million (ray, triangle) pairs per timed pass.
    let target_rays = (4_000_000 / g.triangles.max(1)).max(64);
    let costs = tracer::calibrate::measure(g.mesh, &g.scene.camera, &modes, target_rays, g.condition.triangle_test);
    for &k in &model_cells {
        let ref_tests = rows[plan.ref_of[k]].triangle_tests as f64;
        let Some(c) = costs.modes.iter().find(|c| c.mode == plan.cells[k].0) else { continue };
        let (pred, after) = (c.pred_ns, c.after_pass_ns.unwrap_or(costs.full_ns));
        let surface = c.after_pass_surface_ns.unwrap_or(after);
        let r = &mut rows[k];
        // By ray kind: primary rays' kept tests cost what the camera's rays' do, the other kinds'
        // (which leave a surface) what rays leaving the mesh's surface pay; a run without the
        // counters by kind counts every kept test as a primary one.
        let primary = if r.has_by_kind() { r.triangle_tests_primary } else { r.triangle_tests } as f64;
        let secondary = r.triangle_tests as f64 - primary;
        r.predicted_ratio =
            Some((pred * r.cull_tests as f64 + after * primary + surface * secondary) / (costs.full_ns * ref_tests));
        r.cost_pred_ns = Some(pred);
        r.cost_full_ns = Some(costs.full_ns);
        r.cost_full_after_pass_ns = Some(after);
        r.cost_full_after_pass_surface_ns = c.after_pass_surface_ns;
    }
}
