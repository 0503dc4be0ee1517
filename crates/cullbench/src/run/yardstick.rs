//! The yardstick and the machine's load: what tells a slower machine from slower code.
//!
//! **The yardstick** is a fixed workload timed once in every round beside the cells (its row in
//! raw.csv is `yardstick`): on each of the renderer's threads, chains of dependent multiply-adds,
//! square roots and compares over an L1-resident array, the brute-force kernels' kind of work
//! (compute-bound: a memory-bound walk tried first read the neighbours' cache traffic, not the
//! renders' speed, and was three times noisier than the cells it was to normalise). Its code
//! never changes with cullbench's (do not edit it: every stored run's absolute times are judged
//! against it), so between two runs a change of the yardstick's time is the machine's, and a
//! cell's time over the yardstick's in the same round is what its code costs on whatever machine
//! state the round met (`analysis::cells`, the absolute-time verdicts of `compare` and `ab`).
//!
//! **The load** of a round is the CPU time that other processes (and the hypervisor's steal)
//! took while the round ran, in cores: the machine's busy time from `/proc/stat` less this
//! process's own CPU time. A `yes` hog on a 2-core machine reads about 1.0; an idle one a few
//! hundredths. A round above [`BUSY_CORES`] ran on a busy machine, and the gate says so.

use std::time::Instant;

pub use crate::results::limits::BUSY_CORES;

/// Floats per thread: 4,096 (16 KiB, in L1).
const LEN: usize = 4096;
/// Passes over the array per run (about 20 ms a thread on the 2-core EPYC this was tuned on).
const PASSES: usize = 600;

/// The per-thread work, built once (its setup is not timed).
pub struct Yardstick {
    data: Vec<Vec<f32>>,
}

impl Yardstick {
    /// The yardstick for `threads` threads.
    pub fn new(threads: usize) -> Yardstick {
        let data =
            (0..threads.max(1)).map(|t| (0..LEN).map(|i| 1.0 + ((i * 7 + t) % 101) as f32 * 0.01).collect()).collect();
        Yardstick { data }
    }

    /// One run of one thread's work; returns a value that depends on all of it.
    #[inline(never)]
    fn pass(v: &mut [f32]) -> f32 {
        let mut acc = 0.0f32;
        for p in 0..PASSES {
            let k = 1.0 + (p % 7) as f32 * 1e-4;
            for x in v.iter_mut() {
                // A ray-triangle test's mix: multiply-adds, a square root, a compare and select.
                let y = (*x).mul_add(k, -0.5e-4);
                let r = (y * y + 1.0).sqrt();
                *x = if r > 1.5 { y * 0.5 } else { y + 1e-3 };
                acc += r;
            }
        }
        acc
    }

    /// Times one run of the yardstick on `renderer`'s threads (every thread one run), in seconds.
    pub fn time(&mut self, renderer: &tracer::Renderer) -> f64 {
        use rayon::prelude::*;
        let data = &mut self.data;
        let t0 = Instant::now();
        let sum: f32 = renderer.install(|| data.par_iter_mut().map(|v| Yardstick::pass(v)).sum());
        let dt = t0.elapsed().as_secs_f64();
        std::hint::black_box(sum);
        dt
    }
}

/// This process's CPU time (all threads) in seconds.
pub fn process_cpu_s() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: a valid pointer to a timespec; the clock id is a constant.
    if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// The machine's busy CPU time so far (every core: user, nice, system, irq, softirq, steal), in
/// seconds, from `/proc/stat`; NaN where it cannot be read.
pub fn machine_busy_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/stat") else { return f64::NAN };
    let Some(line) = stat.lines().find(|l| l.starts_with("cpu ")) else { return f64::NAN };
    let f: Vec<f64> = line.split_whitespace().skip(1).filter_map(|x| x.parse().ok()).collect();
    if f.len() < 8 {
        return f64::NAN;
    }
    // user nice system idle iowait irq softirq steal: all but idle and iowait are busy.
    let busy = f[0] + f[1] + f[2] + f[5] + f[6] + f[7];
    // SAFETY: sysconf with a constant name.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    if hz > 0.0 { busy / hz } else { f64::NAN }
}

/// Measures the load of a stretch of time: start it, then [`LoadMeter::cores`] at its end.
pub struct LoadMeter {
    t0: Instant,
    busy0: f64,
    own0: f64,
}

impl LoadMeter {
    pub fn start() -> LoadMeter {
        LoadMeter { t0: Instant::now(), busy0: machine_busy_s(), own0: process_cpu_s() }
    }

    /// Other processes' CPU time since the start, per second of wall time (cores); NaN when the
    /// machine's counters cannot be read. `/proc/stat` counts in clock ticks (10 ms), so a
    /// stretch of a second or more reads to a few hundredths.
    pub fn cores(&self) -> f64 {
        let wall = self.t0.elapsed().as_secs_f64();
        let others = (machine_busy_s() - self.busy0) - (process_cpu_s() - self.own0);
        if wall > 0.0 { (others / wall).max(0.0) } else { f64::NAN }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_yardstick_runs_and_the_load_sees_another_process_spinning() {
        let r = tracer::Renderer::new(2).unwrap();
        let mut y = Yardstick::new(r.threads());
        let t = y.time(&r);
        assert!(t > 0.0 && t < 5.0, "{t}");
        // Another process spinning is load (whatever else the machine runs, at least this).
        let m = LoadMeter::start();
        let mut hog = std::process::Command::new("sh").args(["-c", "while :; do :; done"]).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let load = m.cores();
        hog.kill().unwrap();
        hog.wait().unwrap();
        assert!(load.is_nan() || load > 0.5, "a spinning process read as {load} cores");
    }
}
