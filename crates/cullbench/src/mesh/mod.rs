//! Meshes as the runner sees them: where they come from (OBJ paths or `generated:` specs), the
//! project's generated stand-ins, and the paper's mesh properties.

pub mod generator;
pub mod properties;
pub mod source;
