//! Advisory locks on run folders: every command that writes a run folder (`run`, `reproduce`,
//! `report`, `merge`'s output) holds an exclusive lock on `FOLDER/.cullbench.lock` while it
//! writes, and commands that only read one (`compare`, `merge`'s inputs) take a shared lock when
//! the file exists. A second writer is refused at once with the holder's pid and command, so
//! `run --resume` beside a running run cannot measure the same cells twice under contention, and
//! two `--overwrite` runs cannot interleave their files.
//!
//! The lock is `flock(2)` (std's `File::try_lock`): the kernel drops it when its process dies,
//! however it dies, so there is never a stale lock to clean up. The file stays, empty (removing
//! a lock file races with a process about to lock it; writing the holder into it would change a
//! folder that a refused command must leave as it was); every folder check ignores it. Who holds
//! it is read from the kernel's table (`/proc/locks`, matched by the file's inode).

use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

/// The lock file's name inside a run folder.
pub const LOCK_FILE: &str = ".cullbench.lock";

/// A held lock; released when dropped (or when the process ends).
#[derive(Debug)]
pub struct FolderLock {
    _file: std::fs::File,
    pub path: PathBuf,
    /// A writer's folder is a guarded root while the lock is held (`results::atomic`): nothing
    /// is written, copied or removed inside it through a link.
    _guard: Option<super::atomic::Guarded>,
}

/// The lock file, created when `create` (a writer's); opened read-only otherwise, as `flock`
/// needs no write access (a reader of a read-only folder still gets its lock). Never through a
/// link, never blocking (a FIFO planted as the lock hung every reader), and only a regular file.
fn open(path: &Path, create: bool) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    let f = std::fs::OpenOptions::new()
        .read(true)
        .write(create)
        .create(create)
        .truncate(false)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(path)?;
    if !f.metadata()?.is_file() {
        return Err(std::io::Error::other("is not a regular file (a FIFO, socket or device)"));
    }
    Ok(f)
}

/// Who holds the lock on `f`: the pid and command line of the process the kernel's lock table
/// names for the file's inode (`pid 123: cullbench run ...`).
fn holder(f: &std::fs::File) -> String {
    use std::os::unix::fs::MetadataExt;
    let Ok(ino) = f.metadata().map(|m| m.ino()) else { return "another process".into() };
    let locks = std::fs::read_to_string("/proc/locks").unwrap_or_default();
    // `1: FLOCK  ADVISORY  WRITE 12345 fd:01:1234567 0 EOF`: the pid, then major:minor:inode.
    let pid = locks.lines().find_map(|l| {
        let f: Vec<&str> = l.split_whitespace().collect();
        let at = f.iter().position(|w| *w == "FLOCK")?;
        let (pid, dev) = (f.get(at + 3)?, f.get(at + 4)?);
        (dev.rsplit(':').next()? == ino.to_string()).then(|| pid.to_string())
    });
    let Some(pid) = pid else { return "another process".into() };
    let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
    let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
    crate::results::escape::excerpt(&format!("pid {pid}: {}", cmd.trim()), 200)
}

fn busy(dir: &Path, f: &std::fs::File, what: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: {what} ({}); wait for it to finish or stop it, or use another folder",
        dir.display(),
        holder(f)
    )
}

/// The exclusive lock of run folder `dir` (created if needed) for a command that writes it.
pub fn lock_exclusive(dir: &Path) -> Result<FolderLock> {
    // A folder inside another one this process writes (a reproduction's sub-run) is reached
    // only through real folders: a linked `OUT/table1` is refused before anything in it is
    // created, cleared or locked.
    super::atomic::check_guarded(dir, false)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot create the output folder: {e}", dir.display()))?;
    let path = dir.join(LOCK_FILE);
    let f = match open(&path, true) {
        Ok(f) => f,
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
            bail!("{}: is a symbolic link; a run folder's lock must be a file of its own", path.display())
        }
        Err(e) => bail!("{}: cannot create the lock file: {e}", path.display()),
    };
    match f.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => return Err(busy(dir, &f, "is in use by another cullbench")),
        Err(std::fs::TryLockError::Error(e)) => bail!("{}: cannot lock: {e}", path.display()),
    }
    Ok(FolderLock { _file: f, path, _guard: Some(super::atomic::guard(dir)) })
}

/// A shared lock of run folder `dir` for a command that reads it, or `None` when the folder has
/// no lock file (no cullbench has written it since locks existed). Refused while a writer holds
/// the exclusive lock.
pub fn lock_shared(dir: &Path) -> Result<Option<FolderLock>> {
    let path = dir.join(LOCK_FILE);
    let f = match open(&path, false) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
            bail!("{}: is a symbolic link; a run folder's lock must be a file of its own", path.display())
        }
        Err(e) => bail!("{}: cannot open the lock file: {e}", path.display()),
    };
    match f.try_lock_shared() {
        Ok(()) => Ok(Some(FolderLock { _file: f, path, _guard: None })),
        Err(std::fs::TryLockError::WouldBlock) => Err(busy(dir, &f, "is being written by another cullbench")),
        Err(std::fs::TryLockError::Error(e)) => bail!("{}: cannot lock: {e}", path.display()),
    }
}

/// Whether `dir`'s lock is free (no process holds it), for removing stale partial folders.
pub fn is_abandoned(dir: &Path) -> bool {
    match open(&dir.join(LOCK_FILE), false) {
        Ok(f) => f.try_lock().is_ok(),
        Err(e) => e.kind() == std::io::ErrorKind::NotFound,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_and_readers_wait_for_writers() {
        let d = std::env::temp_dir().join(format!("cullbench-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        assert!(lock_shared(&d.join("none")).unwrap().is_none());
        let held = lock_exclusive(&d).unwrap();
        // flock locks belong to the open file, so a second open in this process conflicts too.
        let e = lock_exclusive(&d).unwrap_err().to_string();
        assert!(e.contains("in use by another cullbench") && e.contains(&format!("pid {}", std::process::id())), "{e}");
        assert!(lock_shared(&d).unwrap_err().to_string().contains("being written"));
        assert!(!is_abandoned(&d));
        drop(held);
        // Another test of this binary that forks a child in the instant the lock was held gives
        // the child a copy of the descriptor until it execs (the lock is the open file's):
        // allow that child a moment.
        let free =
            (0..200).any(|_| is_abandoned(&d) || (std::thread::sleep(std::time::Duration::from_millis(10)), false).1);
        assert!(free);
        let r1 = lock_shared(&d).unwrap().unwrap();
        let r2 = lock_shared(&d).unwrap().unwrap();
        assert!(lock_exclusive(&d).is_err());
        drop((r1, r2));
        lock_exclusive(&d).unwrap();
        std::fs::remove_dir_all(&d).unwrap();
    }
}
