//! Reading what a user hands us: every input file (experiment, scene, paper figures, a run
//! folder's CSVs and manifest) is read through [`read_input`], which refuses what is not a regular
//! file (a folder, a FIFO that would block for ever, a device such as `/dev/zero` that never ends)
//! and caps how much is read. Mesh files are read by the tracer under the same rules.

use anyhow::{Result, bail};
use std::io::Read;
use std::path::Path;

/// The most bytes read from an experiment or scene file (they are a few kilobytes).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;
/// The most bytes read from a CSV or manifest of a run folder or the paper's figures.
pub const MAX_TABLE_BYTES: u64 = 256 << 20;

/// The whole of a regular file of at most `max` bytes; `what` names it in messages
/// (`experiment file`, `summary`).
pub fn read_input(path: &Path, what: &str, max: u64) -> Result<Vec<u8>> {
    let p = path.display();
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!("{p}: {what} does not exist"),
        Err(e) => bail!("{p}: cannot read {what}: {e}"),
    };
    if meta.is_dir() {
        bail!("{p}: {what} is a folder, not a file");
    }
    if !meta.is_file() {
        bail!("{p}: {what} is not a regular file (a FIFO, socket or device); give a file");
    }
    if meta.len() > max {
        bail!("{p}: {what} is {} bytes, over the limit of {max} bytes", meta.len());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    match std::fs::File::open(path).and_then(|f| f.take(max + 1).read_to_end(&mut bytes)) {
        Ok(_) if bytes.len() as u64 > max => bail!("{p}: {what} grew past the limit of {max} bytes while read"),
        Ok(_) => Ok(bytes),
        Err(e) => bail!("{p}: cannot read {what}: {e}"),
    }
}

/// [`read_input`] as UTF-8 text.
pub fn read_text(path: &Path, what: &str, max: u64) -> Result<String> {
    String::from_utf8(read_input(path, what, max)?)
        .map_err(|_| anyhow::anyhow!("{}: {what} is not UTF-8 text", path.display()))
}
