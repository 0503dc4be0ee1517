//! Pure analysis of measurements: timing statistics, per-pixel image diffs, and the cell by cell
//! comparison of two runs. Functions of their inputs; no Markdown, no progress output.

pub mod ab;
pub mod cells;
pub mod changepoint;
pub mod compare;
pub mod estimate;
pub mod image_diff;
pub mod significance;
pub mod timing;
