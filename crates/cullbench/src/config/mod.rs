//! The files a user writes: experiment files (what to sweep), scene files (what to render) and
//! the paper's figures a run shows beside its own. Parsed and checked here, with errors that name
//! the file and the key; nothing here runs or writes anything.

pub mod experiment;
pub mod paper;
pub mod scene_file;
