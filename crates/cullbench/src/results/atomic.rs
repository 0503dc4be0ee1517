//! Whole files or nothing: every file a command writes goes through a temporary file in the same
//! folder and a rename, so an interrupted or failed write never leaves a truncated file.

use anyhow::{Context, Result};
use std::path::Path;

/// The suffix of a temporary file: `<name>.tmp<pid>`.
fn tmp_path(path: &Path) -> std::path::PathBuf {
    path.with_extension(format!(
        "{}.tmp{}",
        path.extension().and_then(|e| e.to_str()).unwrap_or(""),
        std::process::id()
    ))
}

/// Creates `path` anew for writing: `O_EXCL` (so a file or a symbolic link planted at the
/// temporary name is never written through; it is removed and the create tried once more) and
/// `O_NOFOLLOW`.
fn create_new(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    let open = || {
        std::fs::OpenOptions::new().write(true).create_new(true).custom_flags(libc::O_NOFOLLOW).mode(0o644).open(path)
    };
    match open() {
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            std::fs::remove_file(path)?;
            open()
        }
        r => r,
    }
}

/// Writes a whole file or nothing: a temporary file in the same folder, then a rename. A failed
/// write (a full disk, say) removes its temporary file and leaves `path` as it was. The rename
/// replaces a symbolic link at `path` itself, never the file it points to.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let tmp = tmp_path(path);
    let written = create_new(&tmp)
        .and_then(|mut f| f.write_all(bytes))
        .with_context(|| format!("{}: cannot write", path.display()))
        .and_then(|()| std::fs::rename(&tmp, path).with_context(|| format!("{}: cannot write", path.display())));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// `create_dir_all` with the folder named in the error.
pub fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))
}

/// `remove_dir_all` with the folder named in the error.
pub fn remove_dir(dir: &Path) -> Result<()> {
    std::fs::remove_dir_all(dir).with_context(|| format!("{}: cannot remove the folder", dir.display()))
}

/// Encodes an image as PNG in memory and writes it with [`write_atomic`].
pub fn save_png(path: &Path, img: &image::RgbImage) -> Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .with_context(|| format!("{}: cannot encode the PNG", path.display()))?;
    write_atomic(path, &bytes)
}

/// Creates `dir` if needed and checks that a file can be written into it.
pub fn check_writable(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output folder", dir.display()))?;
    let probe = dir.join(format!(".cullbench-write-test{}", std::process::id()));
    create_new(&probe).with_context(|| format!("{}: the output folder is not writable", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// The folders a command writes inside a run folder (`images/`, `plots/`): each must be a real
/// folder or absent, never a symbolic link (a linked `images/` made `run --overwrite` write every
/// render outside `--out`) or a file.
pub fn check_output_folders(dir: &Path) -> Result<()> {
    for sub in ["images", "plots", "plots/zoom"] {
        let p = dir.join(sub);
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => anyhow::bail!(
                "{}: is a symbolic link; cullbench writes only into real folders inside the run folder (remove the \
                 link)",
                p.display()
            ),
            Ok(m) if !m.is_dir() => anyhow::bail!("{}: is not a folder (remove it)", p.display()),
            _ => {}
        }
    }
    Ok(())
}

/// Removes what an atomic write killed between writing and renaming left behind
/// (`summary.csv.tmp<pid>`, `images/x.png.tmp<pid>` and the like; see [`write_atomic`]), in `dir`
/// and its `images/` and `plots/`.
pub fn remove_stale_temporaries(dir: &Path) {
    for sub in ["images", "plots"] {
        remove_stale_in(&dir.join(sub));
    }
    remove_stale_in(dir);
}

fn remove_stale_in(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let stale = name
            .rsplit_once(".tmp")
            .is_some_and(|(stem, pid)| !stem.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()));
        if stale {
            let _ = std::fs::remove_file(e.path());
        }
    }
}
