//! Child processes that never outlive cullbench: shards on an engine, the commits' runs of
//! `history`, cargo building a commit.
//!
//! - [`spawn`] starts a child in a process group of its own, with `PR_SET_PDEATHSIG`, so it is
//!   sent SIGTERM when this process dies, even by SIGKILL; the group is registered while it runs.
//! - [`install_signal_handlers`] (called by `main`): on SIGINT, SIGTERM or SIGHUP every
//!   registered group is sent SIGTERM before this process ends with the signal, so cargo and
//!   its rustc processes, GNU parallel and its jobs, `sbatch --wait` all end with it.
//! - Between cullbench and a shard there are programs that do not forward anything (`sh`,
//!   GNU parallel, slurmd), so each child is told who supervises it: `CULLBENCH_SUPERVISOR`
//!   (host, pid and start time of the first cullbench of the tree) and, for engine tasks,
//!   `CULLBENCH_HEARTBEAT` (a file the supervisor touches every second, on the shared folder a
//!   Slurm node also sees). [`watch_supervisor`] (called by `main`) ends a cullbench whose
//!   supervisor is gone (same host) or whose heartbeat stopped for [`HEARTBEAT_STALE`].

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::time::{Duration, SystemTime};

/// The process groups of running children (0: a free slot).
static GROUPS: [AtomicI32; 64] = [const { AtomicI32::new(0) }; 64];

/// The environment variable naming the supervising process (`host:pid:start`).
pub const SUPERVISOR_ENV: &str = "CULLBENCH_SUPERVISOR";
/// The environment variable naming the heartbeat file of an engine's tasks.
pub const HEARTBEAT_ENV: &str = "CULLBENCH_HEARTBEAT";
/// A heartbeat older than this means the supervisor is gone.
pub const HEARTBEAT_STALE: Duration = Duration::from_secs(20);

fn register(pgid: i32) {
    for g in &GROUPS {
        if g.compare_exchange(0, pgid, Ordering::SeqCst, Ordering::SeqCst).is_ok() {
            return;
        }
    }
}

fn unregister(pgid: i32) {
    for g in &GROUPS {
        let _ = g.compare_exchange(pgid, 0, Ordering::SeqCst, Ordering::SeqCst);
    }
}

/// SIGTERM to every registered group (async-signal-safe: atomics and `killpg` only).
fn terminate_children() {
    for g in &GROUPS {
        let pgid = g.load(Ordering::SeqCst);
        if pgid > 0 {
            // SAFETY: killpg is async-signal-safe and takes plain integers.
            unsafe {
                libc::killpg(pgid, libc::SIGTERM);
            }
        }
    }
}

extern "C" fn on_signal(sig: libc::c_int) {
    terminate_children();
    // SAFETY: signal and raise are async-signal-safe; the default action then ends the process
    // with the signal, as if no handler had been installed.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        libc::raise(sig);
    }
}

/// Forwards SIGINT, SIGTERM and SIGHUP to every child's process group, then ends with the signal.
pub fn install_signal_handlers() {
    for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: the handler only touches atomics and async-signal-safe calls.
        unsafe {
            libc::signal(sig, on_signal as *const () as libc::sighandler_t);
        }
    }
}

/// This process's start time in clock ticks since boot (field 22 of /proc/PID/stat), which
/// tells a live process from a later one that reuses its pid.
fn start_time(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after the last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19)?.parse().ok()
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname").map(|s| s.trim().to_string()).unwrap_or_default()
}

/// The supervisor every child is given: this process's parent chain's first cullbench, or this one.
fn supervisor() -> String {
    std::env::var(SUPERVISOR_ENV).unwrap_or_else(|_| {
        let pid = std::process::id();
        format!("{}:{pid}:{}", hostname(), start_time(pid).unwrap_or(0))
    })
}

/// Starts `cmd` supervised (see the module doc); the caller must end with [`wait`] or
/// [`wait_output`].
pub fn spawn(cmd: &mut Command) -> std::io::Result<Child> {
    use std::os::unix::process::CommandExt;
    cmd.env(SUPERVISOR_ENV, supervisor());
    // SAFETY: getpid is async-signal-safe.
    let parent = unsafe { libc::getpid() };
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(move || {
            if libc::setpgid(0, 0) != 0 || libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The parent died between fork and prctl: nobody is left to signal this child.
            if libc::getppid() != parent {
                libc::_exit(143);
            }
            Ok(())
        });
    }
    let child = cmd.spawn()?;
    register(child.id() as i32);
    Ok(child)
}

/// Waits for a child of [`spawn`] and forgets its group.
pub fn wait(mut child: Child) -> std::io::Result<ExitStatus> {
    let pgid = child.id() as i32;
    let r = child.wait();
    unregister(pgid);
    r
}

/// As [`wait`], with the child's captured output.
pub fn wait_output(child: Child) -> std::io::Result<Output> {
    let pgid = child.id() as i32;
    let r = child.wait_with_output();
    unregister(pgid);
    r
}

/// `cmd.status()`, supervised.
pub fn status(cmd: &mut Command) -> std::io::Result<ExitStatus> {
    wait(spawn(cmd)?)
}

/// `cmd.output()`, supervised.
pub fn output(cmd: &mut Command) -> std::io::Result<Output> {
    cmd.stdin(std::process::Stdio::null()).stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped());
    wait_output(spawn(cmd)?)
}

/// `cmd.output()`, supervised, killed (its whole group) after `limit`: `Ok(None)` then.
pub fn output_within(cmd: &mut Command, limit: Duration) -> std::io::Result<Option<Output>> {
    use std::io::Read;
    cmd.stdin(std::process::Stdio::null()).stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped());
    let mut child = spawn(cmd)?;
    let pgid = child.id() as i32;
    // Drain both pipes on threads, so a chatty child cannot block on a full pipe.
    let mut out = child.stdout.take();
    let mut err = child.stderr.take();
    let t_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        if let Some(o) = out.as_mut() {
            let _ = o.read_to_end(&mut v);
        }
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = Vec::new();
        if let Some(e) = err.as_mut() {
            let _ = e.read_to_end(&mut v);
        }
        v
    });
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break Some(s);
        }
        if t0.elapsed() > limit {
            // SAFETY: killpg with the child's own group id.
            unsafe {
                libc::killpg(pgid, libc::SIGKILL);
            }
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    unregister(pgid);
    let (stdout, stderr) = (t_out.join().unwrap_or_default(), t_err.join().unwrap_or_default());
    Ok(status.map(|status| Output { status, stdout, stderr }))
}

/// Ends this process when its supervisor is gone: a background thread that checks every half
/// second (see the module doc). Nothing happens without the environment variables.
pub fn watch_supervisor() {
    let sup = std::env::var(SUPERVISOR_ENV).ok().and_then(|s| {
        let mut p = s.rsplitn(3, ':');
        let (start, pid, host) = (p.next()?.parse::<u64>().ok()?, p.next()?.parse::<u32>().ok()?, p.next()?);
        (pid != std::process::id()).then(|| (host.to_string(), pid, start))
    });
    let heartbeat = std::env::var_os(HEARTBEAT_ENV).map(PathBuf::from);
    if sup.is_none() && heartbeat.is_none() {
        return;
    }
    let here = hostname();
    let _ = std::thread::Builder::new().name("supervisor-watch".into()).spawn(move || {
        loop {
            std::thread::sleep(Duration::from_millis(500));
            let gone = sup.as_ref().is_some_and(|(host, pid, start)| *host == here && start_time(*pid) != Some(*start));
            let stale = heartbeat.as_deref().is_some_and(|h| !beating(h));
            if gone || stale {
                terminate_children();
                // SAFETY: ends the process at once; every file cullbench writes is written whole
                // (temporary file and rename), so nothing is left half written.
                unsafe { libc::_exit(143) };
            }
        }
    });
}

fn beating(h: &Path) -> bool {
    let age = std::fs::metadata(h).and_then(|m| m.modified()).map(|t| SystemTime::now().duration_since(t));
    matches!(age, Ok(Ok(a)) if a < HEARTBEAT_STALE) || matches!(age, Ok(Err(_)))
}

/// Touches `path` every second until dropped: the heartbeat of an engine's tasks.
pub struct Heartbeat {
    stop: std::sync::Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Heartbeat {
    /// Creates `path` anew (a link planted there is removed, never written through: see
    /// `results::atomic::create_file`) and touches the file it made, through its own handle.
    pub fn start(path: &Path) -> anyhow::Result<Heartbeat> {
        let f = crate::results::atomic::create_file(path)?;
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let thread = std::thread::spawn(move || {
            while !s.load(Ordering::SeqCst) {
                let _ = f.set_modified(SystemTime::now());
                std::thread::sleep(Duration::from_secs(1));
            }
        });
        Ok(Heartbeat { stop, thread: Some(thread) })
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
