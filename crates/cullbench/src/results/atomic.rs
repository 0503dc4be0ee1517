//! Whole files or nothing: every file a command writes goes through a temporary file in the same
//! folder and a rename, so an interrupted or failed write never leaves a truncated file.
//!
//! Writing inside someone else's folder: a run folder, a store, an engine's work folder or an
//! `ab` folder may hold links planted to make cullbench write, copy or remove outside it (a
//! linked `rounds/`, a link at a temporary name, a linked log). The command that writes such a
//! folder holds its lock ([`super::lock::lock_exclusive`]), and the lock makes the folder a
//! *guarded root* for as long as it is held: every folder this module creates or removes, every
//! file it writes or copies below a guarded root, is refused when a component below the root is
//! a symbolic link (the root itself is the user's to choose). Files are created with `O_EXCL`
//! and `O_NOFOLLOW`, so a link planted at the final name is never written through either.

use anyhow::{Context, Result};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The folders whose insides this process writes while it holds their lock (absolute paths).
static GUARDED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The absolute form of `p` (against the current folder; `..` kept, as the callers build every
/// path by joining plain names onto the root they locked).
fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Makes `root` a guarded root until the returned value is dropped.
pub fn guard(root: &Path) -> Guarded {
    let root = absolute(root);
    GUARDED.lock().unwrap_or_else(|e| e.into_inner()).push(root.clone());
    Guarded(root)
}

/// A guarded root (see the module's text); unguarded when dropped.
#[derive(Debug)]
pub struct Guarded(PathBuf);

impl Drop for Guarded {
    fn drop(&mut self) {
        let mut g = GUARDED.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = g.iter().position(|r| *r == self.0) {
            g.remove(i);
        }
    }
}

/// Refuses `path` when it lies below a guarded root and a component between the root and it
/// (`path` itself too unless `last_may_be_link`: a rename onto a link replaces the link) is a
/// symbolic link, or a component before the last is not a folder.
pub fn check_guarded(path: &Path, last_may_be_link: bool) -> Result<()> {
    let abs = absolute(path);
    let roots: Vec<PathBuf> = GUARDED.lock().unwrap_or_else(|e| e.into_inner()).clone();
    for root in roots {
        let Ok(rel) = abs.strip_prefix(&root) else { continue };
        let rel = if last_may_be_link { rel.parent().unwrap_or(Path::new("")) } else { rel };
        if rel.as_os_str().is_empty() {
            continue;
        }
        super::input::check_no_links(&root, rel).map_err(|e| {
            anyhow::anyhow!("{e} (refused: cullbench writes inside {} only through real folders)", root.display())
        })?;
    }
    Ok(())
}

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
    check_guarded(path, true)?;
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

/// `create_dir_all` with the folder named in the error; below a guarded root, refused through a
/// link (checked before and after: a link is never created through, and one that already
/// stands at `dir` is not taken for a folder).
pub fn create_dir(dir: &Path) -> Result<()> {
    check_guarded(dir, false)?;
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    check_guarded(dir, false)
}

/// `remove_dir_all` with the folder named in the error; below a guarded root, refused when a
/// folder on the way is a link (a link at `dir` itself is removed as a link, never followed).
pub fn remove_dir(dir: &Path) -> Result<()> {
    check_guarded(dir, true)?;
    std::fs::remove_dir_all(dir).with_context(|| format!("{}: cannot remove the folder", dir.display()))
}

/// Copies the file `src` to `dest` whole or not at all (a temporary created with `O_EXCL` and
/// `O_NOFOLLOW` in `dest`'s folder, then a rename), with `src`'s permissions: never through a
/// link planted at `dest` or at the temporary name.
pub fn copy_file(src: &Path, dest: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    check_guarded(dest, true)?;
    let tmp = tmp_path(dest);
    let copied = (|| -> std::io::Result<()> {
        let mut from = std::fs::File::open(src)?;
        let mode = from.metadata()?.permissions().mode() & 0o777;
        let mut to = create_new(&tmp)?;
        std::io::copy(&mut from, &mut to)?;
        to.set_permissions(std::fs::Permissions::from_mode(mode))?;
        to.sync_all()?;
        drop(to);
        std::fs::rename(&tmp, dest)
    })();
    if let Err(e) = copied {
        let _ = std::fs::remove_file(&tmp);
        anyhow::bail!("{}: cannot copy {} there: {e}", dest.display(), src.display());
    }
    Ok(())
}

/// Creates (or empties) the file `path` for writing, never through a link: an existing entry at
/// `path` (a file, or a planted link) is removed first, then the file is made with `O_EXCL` and
/// `O_NOFOLLOW`.
pub fn create_file(path: &Path) -> Result<std::fs::File> {
    check_guarded(path, true)?;
    create_new(path).with_context(|| format!("{}: cannot create", path.display()))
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
    // Not through a link (a linked `images/` is refused by the command, but not before this).
    if std::fs::symlink_metadata(dir).is_ok_and(|m| m.file_type().is_symlink()) || check_guarded(dir, false).is_err() {
        return;
    }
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
