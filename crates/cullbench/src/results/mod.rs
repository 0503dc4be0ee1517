//! The lowest layer of the runner: what a run folder holds and how it is read and written. Row
//! types (`summary.csv`, `raw.csv`), the manifest, cell and mode labels, CSV I/O and atomic
//! writes. Everything above (config, run, analysis, report, commands) may use this; it uses only
//! the tracer.

pub mod atomic;
pub mod build;
pub mod escape;
pub mod folders;
pub mod input;
pub mod labels;
pub mod limits;
pub mod lock;
pub mod manifest;
pub mod rows;

pub use atomic::write_atomic;
pub use build::BuildInfo;
pub use folders::{read_csv, write_csv};
pub use manifest::Manifest;
pub use rows::{RawRow, SummaryRow};
