//! Reading what a user hands us: every input file (experiment, scene, paper figures, a run
//! folder's CSVs and manifest) is read through [`read_input`], which refuses what is not a regular
//! file (a folder, a FIFO that would block for ever, a device such as `/dev/zero` that never ends)
//! and caps how much is read. Mesh files are read by the tracer under the same rules.
//!
//! A run folder is someone else's data (it travels between colleagues and is attached to
//! papers), so what is read from inside one never follows a symbolic link: [`read_in_folder`]
//! refuses a link at any component below the folder (`images/` itself, or `images/x.png`), and
//! opens the file with `O_NOFOLLOW`, so a link swapped in after the check fails too.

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

/// The `O_NOFOLLOW` open flag: the open fails on a symbolic link instead of following it.
fn open_nofollow(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new().read(true).custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK).open(path)
}

/// Refuses `rel` unless it is a relative path of plain components (no `..`, no root).
fn plain_relative(rel: &Path) -> Result<()> {
    use std::path::Component;
    if rel.as_os_str().is_empty() || !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        bail!("{}: not a plain path inside the run folder", rel.display());
    }
    Ok(())
}

/// Refuses a symbolic link (or anything but a folder) at every folder component of `rel` below
/// `dir`; `Ok` when they are real folders or do not exist.
pub fn check_no_links(dir: &Path, rel: &Path) -> Result<()> {
    plain_relative(rel)?;
    let mut at = dir.to_path_buf();
    let parts: Vec<_> = rel.components().collect();
    for (i, c) in parts.iter().enumerate() {
        at.push(c);
        match std::fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                bail!("{}: is a symbolic link; files in a run folder are read without following links", at.display())
            }
            Ok(m) if i + 1 < parts.len() && !m.is_dir() => bail!("{}: is not a folder", at.display()),
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => bail!("{}: cannot read: {e}", at.display()),
        }
    }
    Ok(())
}

/// Refuses a file with another name: a hard link can name a private file outside the folder, so
/// a file of a run folder or store must have no other name (copy a folder with `cp -r`, not
/// `cp -al`).
pub fn refuse_other_names(path: &Path, meta: &std::fs::Metadata) -> Result<()> {
    let n = std::os::unix::fs::MetadataExt::nlink(meta);
    if n > 1 {
        bail!(
            "{}: has {n} hard links; a file inside a run folder or store is read only when it has no other name",
            path.display()
        );
    }
    Ok(())
}

/// A file inside a run folder (`summary.csv`, `images/x.png`): as [`read_input`], and no
/// component of `rel` may be a symbolic link.
pub fn read_in_folder(dir: &Path, rel: &str, what: &str, max: u64) -> Result<Vec<u8>> {
    let relp = Path::new(rel);
    check_no_links(dir, relp)?;
    let path = dir.join(relp);
    let p = path.display();
    let mut f = match open_nofollow(&path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!("{p}: {what} does not exist"),
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
            bail!("{p}: is a symbolic link; files in a run folder are read without following links")
        }
        Err(e) => bail!("{p}: cannot read {what}: {e}"),
    };
    let meta = f.metadata().map_err(|e| anyhow::anyhow!("{p}: cannot read {what}: {e}"))?;
    if meta.is_dir() {
        bail!("{p}: {what} is a folder, not a file");
    }
    if !meta.is_file() {
        bail!("{p}: {what} is not a regular file (a FIFO, socket or device); give a file");
    }
    refuse_other_names(&path, &meta)?;
    if meta.len() > max {
        bail!("{p}: {what} is {} bytes, over the limit of {max} bytes", meta.len());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    match (&mut f).take(max + 1).read_to_end(&mut bytes) {
        Ok(_) if bytes.len() as u64 > max => bail!("{p}: {what} grew past the limit of {max} bytes while read"),
        Ok(_) => Ok(bytes),
        Err(e) => bail!("{p}: cannot read {what}: {e}"),
    }
}

/// The most bytes read from one image of a run folder (a 16384-pixel-square PNG compresses far
/// below this).
pub const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// A PNG inside a run folder, read as [`read_in_folder`] does and decoded to RGB.
pub fn read_image(dir: &Path, rel: &str) -> Result<image::RgbImage> {
    let bytes = read_in_folder(dir, rel, "image", MAX_IMAGE_BYTES)?;
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| anyhow::anyhow!("{}: not a PNG image: {e}", dir.join(rel).display()))?;
    Ok(img.to_rgb8())
}

/// The bytes of an image inside a run folder, read as [`read_in_folder`] does, for copying or
/// inlining: only when they are what the name says (a PNG that decodes; an SVG document), so a
/// file of any other kind under an image's name is never carried into a report or a merge.
pub fn read_image_bytes(dir: &Path, rel: &str) -> Result<Vec<u8>> {
    let bytes = read_in_folder(dir, rel, "image", MAX_IMAGE_BYTES)?;
    let p = dir.join(rel);
    if rel.ends_with(".svg") {
        let svg = std::str::from_utf8(&bytes).ok().filter(|t| {
            let t = t.trim_start();
            (t.starts_with("<svg") || t.starts_with("<?xml")) && t.contains("<svg")
        });
        if svg.is_none() {
            bail!("{}: not an SVG document", p.display());
        }
    } else if let Err(e) = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png) {
        bail!("{}: not a PNG image: {e}", p.display());
    }
    Ok(bytes)
}

/// The folder of a file path: its parent, or `.` for a bare name (`Path::parent` gives an empty
/// path for `e.toml`, which names no folder: `absolute` and `join` of it went wrong).
pub fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// [`read_input`] as UTF-8 text.
pub fn read_text(path: &Path, what: &str, max: u64) -> Result<String> {
    String::from_utf8(read_input(path, what, max)?)
        .map_err(|_| anyhow::anyhow!("{}: {what} is not UTF-8 text", path.display()))
}
