//! Instruction counts of each cell's render, under Valgrind's callgrind (issue 31): a
//! deterministic measure of the work a build does, beside its time. When the environment holds
//! [`ENV`] and the process runs under Valgrind, the runner renders each cell once more after its
//! warm-up with callgrind's instrumentation switched on for that render only, and dumps the
//! count under the cell's name (`cullbench-cell <mesh> <mode>`); `cullbench ab --metric
//! instructions` starts the runs under `valgrind --tool=callgrind --instr-atstart=no` and reads
//! the dumps (`analysis::ab::parse_callgrind`). Outside Valgrind the requests are a few no-op
//! instructions and nothing is rendered twice.
//!
//! The client requests are Valgrind's documented magic sequence for amd64 (valgrind.h,
//! `VALGRIND_DO_CLIENT_REQUEST_EXPR`), written here instead of taken from a crate: the crates
//! that wrap them compile valgrind.h with a C compiler (and one of them with libclang), which
//! would make Valgrind's headers a build dependency of every user of cullbench. On other
//! architectures the requests do nothing, and no count is dumped.

/// Set (to anything) in a run's environment to have each cell's render counted.
pub const ENV: &str = "CULLBENCH_COUNT_INSTRUCTIONS";

use crate::results::labels::INSTRUCTIONS_DUMP_PREFIX as DUMP_PREFIX;

/// Valgrind's client request `request` with arguments; `default` outside Valgrind.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn client_request(default: usize, request: usize, arg1: usize) -> usize {
    let args: [usize; 6] = [request, arg1, 0, 0, 0, 0];
    let result: usize;
    // SAFETY: the four rotations of rdi add up to 128 bits (rdi unchanged) and `xchg rbx, rbx`
    // changes nothing: natively the sequence is a no-op that leaves rdx (`default`) as it was;
    // under Valgrind it performs the request whose arguments rax points to, and sets rdx.
    // `args` lives until after the asm block; flags are clobbered (no `preserves_flags`), memory
    // may be read (no `nomem`).
    unsafe {
        std::arch::asm!(
            "rol rdi, 3",
            "rol rdi, 13",
            "rol rdi, 61",
            "rol rdi, 51",
            "xchg rbx, rbx",
            inout("rdx") default => result,
            in("rax") args.as_ptr(),
            options(nostack),
        );
    }
    std::hint::black_box(&args);
    result
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn client_request(default: usize, _request: usize, _arg1: usize) -> usize {
    default
}

const RUNNING_ON_VALGRIND: usize = 0x1001;
/// `VG_USERREQ_TOOL_BASE('C', 'T')`, callgrind's requests in callgrind.h's order.
const CALLGRIND: usize = ((b'C' as usize) << 24) | ((b'T' as usize) << 16);
const ZERO_STATS: usize = CALLGRIND + 1;
const DUMP_STATS_AT: usize = CALLGRIND + 3;
const START_INSTRUMENTATION: usize = CALLGRIND + 4;
const STOP_INSTRUMENTATION: usize = CALLGRIND + 5;

/// Whether this process runs under Valgrind.
pub fn running_on_valgrind() -> bool {
    client_request(0, RUNNING_ON_VALGRIND, 0) > 0
}

/// Whether each cell's render is to be counted: [`ENV`] set, and under Valgrind.
pub fn wanted() -> bool {
    std::env::var_os(ENV).is_some() && running_on_valgrind()
}

/// Runs `f` with callgrind's instrumentation on, and dumps its count as `DUMP_PREFIX` + `name`
/// (`name` without a newline or NUL: the mesh and mode labels, which are checked safe names).
pub fn count(name: &str, f: impl FnOnce()) {
    let label: String = format!("{DUMP_PREFIX}{name}").chars().filter(|c| !c.is_control()).collect();
    let c = std::ffi::CString::new(label).unwrap_or_default();
    client_request(0, START_INSTRUMENTATION, 0);
    client_request(0, ZERO_STATS, 0);
    f();
    client_request(0, DUMP_STATS_AT, c.as_ptr() as usize);
    client_request(0, STOP_INSTRUMENTATION, 0);
}

#[cfg(test)]
mod tests {
    #[test]
    fn outside_valgrind_the_requests_do_nothing() {
        assert!(!super::running_on_valgrind() || std::env::var_os("VALGRIND_LIB").is_some());
        let mut ran = false;
        super::count("mesh mode", || ran = true);
        assert!(ran);
    }
}
