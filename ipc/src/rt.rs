//! Real-time setup of the loop thread: CPU affinity, SCHED_FIFO, memory locking, stack prefault;
//! and the priorities of the background threads.
//!
//! Memory locking locks what the loop needs, not the whole process's future: `mlockall` with
//! `MCL_CURRENT` only (never `MCL_FUTURE`, which made every later allocation and every mapped
//! client request permanent and resident: 12.9 GB locked for one large request, issue 9),
//! called when the loop thread sets up and again just before its first cycle
//! ([`lock_loop_memory`]), when everything the loop touches is mapped: its prefaulted stack,
//! the static loop pool, the controllers, rings and shared state built for it, the iceoryx2
//! segments of the plant link and the status service, the code. Address-space reservations
//! (no access rights: malloc arenas not yet grown into, guard pages) are unlocked again, so
//! that a heap growing into them later is not locked either. Later allocations (validation,
//! trajectories, recorder buffers, the mappings of client requests) are never locked. That
//! suffices because the loop allocates nothing after its start (the counting-allocator test,
//! daemon/tests/runtime_alloc.rs) and maps nothing new. See docs/runtime.md.

use crate::cpu_latency::CpuLatencyRequest;

/// Why a piece of the real-time set-up was not had.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RtError {
    #[error("cpu {cpu} does not exist ({count} CPUs)")]
    NoSuchCpu { cpu: i32, count: usize },
    /// The system call refused (the OS error's text: "Operation not permitted (os error 1)").
    #[error("{}", std::io::Error::from_raw_os_error(*errno))]
    Os { errno: i32 },
    #[error("SCHED_BATCH: {}", std::io::Error::from_raw_os_error(*errno))]
    Batch { errno: i32 },
    #[error("nice {nice}: {}", std::io::Error::from_raw_os_error(*errno))]
    Nice { nice: i32, errno: i32 },
    #[error("disabled in config")]
    Disabled,
    #[error(transparent)]
    CpuLatency(#[from] crate::cpu_latency::CpuLatencyError),
}

impl RtError {
    fn last_os_error() -> Self {
        RtError::Os {
            errno: std::io::Error::last_os_error().raw_os_error().unwrap_or(0),
        }
    }
}

/// What could be set up. Failures are reported once, by the caller.
#[derive(Clone, Debug)]
pub struct RtReport {
    pub pinned: Result<(), RtError>,
    pub fifo: Result<(), RtError>,
    pub mlocked: Result<(), RtError>,
    /// The CPU idle-latency request (`Disabled` when `rt.cpu_dma_latency_us = -1`).
    pub cpu_latency: Result<(), RtError>,
}

impl RtReport {
    /// SCHED_FIFO and mlockall both in effect.
    pub fn active(&self) -> bool {
        self.fifo.is_ok() && self.mlocked.is_ok()
    }

    /// Active, but pinning or the configured CPU idle-latency request is missing (status
    /// flag `rt_degraded`). A request turned off in the configuration is not a degradation.
    pub fn degraded(&self) -> bool {
        self.active()
            && (self.pinned.is_err()
                || matches!(self.cpu_latency, Err(ref e) if *e != RtError::Disabled))
    }

    /// Everything asked for was had (nothing to warn about, nothing for `--strict-rt`).
    pub fn complete(&self) -> bool {
        self.active() && !self.degraded()
    }

    /// The problems, one line.
    pub fn problems(&self) -> String {
        let mut v = Vec::new();
        if let Err(e) = &self.pinned {
            v.push(format!("affinity: {e}"));
        }
        if let Err(e) = &self.fifo {
            v.push(format!("SCHED_FIFO: {e}"));
        }
        if let Err(e) = &self.mlocked {
            v.push(format!("mlockall: {e}"));
        }
        match &self.cpu_latency {
            Err(RtError::Disabled) | Ok(()) => {}
            Err(e) => v.push(format!("CPU idle-latency request: {e}")),
        }
        v.join("; ")
    }
}

/// Number of CPUs configured on this machine (`_SC_NPROCESSORS_CONF`), independent of the
/// calling thread's affinity mask.
pub fn cpu_count() -> usize {
    // SAFETY: sysconf has no preconditions.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_CONF) };
    if n > 0 {
        n as usize
    } else {
        1
    }
}

/// Pin the calling thread to `cpu`.
pub fn pin_current_thread(cpu: i32) -> Result<(), RtError> {
    if cpu < 0 {
        return Ok(());
    }
    // The machine's CPUs, not this process's affinity mask: under systemd `CPUAffinity=1` the
    // mask holds one CPU, and CPU 1 must still count as existing (regression: pinning to CPU 1
    // was refused as "does not exist" under such a unit).
    let ncpu = cpu_count();
    if cpu as usize >= ncpu {
        return Err(RtError::NoSuchCpu { cpu, count: ncpu });
    }
    // SAFETY: cpu_set_t is plain data; CPU_SET writes inside it; sched_setaffinity(0) applies
    // to the calling thread.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu as usize, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(RtError::last_os_error());
        }
    }
    Ok(())
}

/// SCHED_FIFO at `priority` for the calling thread.
pub fn set_fifo(priority: i32) -> Result<(), RtError> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: valid pointer to a sched_param for the calling thread.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc != 0 {
        return Err(RtError::Os { errno: rc });
    }
    Ok(())
}

/// Lock every page mapped now (not future ones), then unlock the reservations; see the module
/// docs. Reads /proc/self/maps: call before the loop's first cycle, never in it.
pub fn lock_loop_memory() -> Result<(), RtError> {
    // SAFETY: no pointers involved.
    if unsafe { libc::mlockall(libc::MCL_CURRENT) } != 0 {
        return Err(RtError::last_os_error());
    }
    unlock_reservations();
    Ok(())
}

/// `munlock` every mapping without access rights (`---p`): reservations that a heap may grow
/// into (glibc arenas `mprotect` their reserved space to read-write as they grow, and a locked
/// reservation would lock that growth).
fn unlock_reservations() {
    let Ok(maps) = std::fs::read_to_string("/proc/self/maps") else {
        return;
    };
    for line in maps.lines() {
        let mut fields = line.split_whitespace();
        let (Some(range), Some(perms)) = (fields.next(), fields.next()) else {
            continue;
        };
        if !perms.starts_with("---") {
            continue;
        }
        let Some((start, end)) = range.split_once('-') else {
            continue;
        };
        let (Ok(start), Ok(end)) = (
            usize::from_str_radix(start, 16),
            usize::from_str_radix(end, 16),
        ) else {
            continue;
        };
        if end > start {
            // SAFETY: munlock only changes the lock flag of pages in our own address space;
            // an address range that is not mapped any more is reported, not faulted.
            unsafe { libc::munlock(start as *const libc::c_void, end - start) };
        }
    }
}

/// Kibibytes of locked memory of this process (`VmLck` of /proc/self/status), for reports.
pub fn locked_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmLck:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// Touch `bytes` of stack so that the loop never page-faults on it.
#[inline(never)]
pub fn prefault_stack() {
    const BYTES: usize = 256 * 1024;
    let mut buf = [0u8; BYTES];
    for i in (0..BYTES).step_by(4096) {
        // SAFETY: in-bounds volatile write keeps the optimiser from removing the touch.
        unsafe { std::ptr::write_volatile(buf.as_mut_ptr().add(i), 1) };
    }
    std::hint::black_box(&buf);
}

/// The real-time settings of a process's real-time thread (`[rt]` of the daemon and the plant).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RtSettings {
    /// CPU to pin the thread to (`-1`: no pinning).
    pub cpu: i32,
    /// SCHED_FIFO priority.
    pub priority: i32,
    pub mlockall: bool,
    /// CPU idle-latency request, us (`None`: none).
    pub cpu_dma_latency_us: Option<i32>,
}

/// What [`setup_realtime`] got: the report, and the idle-latency request to keep alive (the
/// kernel drops the request when it is dropped).
#[derive(Debug)]
pub struct RtSetup {
    pub report: RtReport,
    pub cpu_latency: Option<CpuLatencyRequest>,
}

/// Full real-time setup for the calling thread (realtime mode): pin, prefault the stack, lock
/// memory, SCHED_FIFO, and the CPU idle-latency request.
pub fn setup_realtime(s: &RtSettings) -> RtSetup {
    let pinned = pin_current_thread(s.cpu);
    // Prefault first, so that the stack pages the loop uses are resident and locked.
    prefault_stack();
    let mlocked = if s.mlockall {
        lock_loop_memory()
    } else {
        Err(RtError::Disabled)
    };
    let fifo = set_fifo(s.priority);
    let (cpu_latency, request) = match s.cpu_dma_latency_us {
        None => (Err(RtError::Disabled), None),
        Some(us) => match CpuLatencyRequest::hold(us) {
            Ok(r) => (Ok(()), Some(r)),
            Err(e) => (Err(RtError::CpuLatency(e)), None),
        },
    };
    RtSetup {
        report: RtReport {
            pinned,
            fifo,
            mlocked,
            cpu_latency,
        },
        cpu_latency: request,
    }
}

/// SCHED_OTHER (nice 0) for the calling thread: a real-time thread that is about to spin (the
/// plant driven faster than real time) leaves SCHED_FIFO, so that it cannot starve its core.
pub fn set_normal() -> Result<(), RtError> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: valid pointer to a sched_param for the calling thread.
    let rc =
        unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_OTHER, &param) };
    if rc != 0 {
        return Err(RtError::Os { errno: rc });
    }
    Ok(())
}

/// Nice value for the calling thread (Linux keeps nice per thread). Background threads that
/// share the housekeeping core with the plant (the recorder compressing a chunk) run at a
/// positive nice so that the plant's 1 ms answer is not delayed behind them.
pub fn set_current_thread_nice(nice: i32) -> Result<(), RtError> {
    // SAFETY: gettid has no preconditions; setpriority with PRIO_PROCESS and a thread id
    // changes only that thread's nice value.
    let rc = unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, nice)
    };
    if rc != 0 {
        return Err(RtError::Nice {
            nice,
            errno: std::io::Error::last_os_error().raw_os_error().unwrap_or(0),
        });
    }
    Ok(())
}

/// SCHED_BATCH at `nice` for the calling thread: a CPU-bound background thread (the validation
/// worker) that the scheduler treats as such and that never preempts interactive ones.
pub fn set_current_thread_batch(nice: i32) -> Result<(), RtError> {
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: valid pointer to a sched_param for the calling thread.
    let rc =
        unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_BATCH, &param) };
    if rc != 0 {
        return Err(RtError::Batch { errno: rc });
    }
    set_current_thread_nice(nice)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: under systemd `CPUAffinity=1` the process may run on CPU 1 only, and
    /// pinning the loop to CPU 1 was refused because the CPU count came from the affinity mask.
    #[test]
    fn regression_pinning_inside_a_narrow_affinity_mask_counts_every_cpu() {
        let last = cpu_count() - 1;
        let handle = std::thread::spawn(move || {
            // Narrow this thread's mask to the last CPU, as CPUAffinity= does for a unit.
            pin_current_thread(last as i32).unwrap();
            assert_eq!(
                std::thread::available_parallelism().unwrap().get(),
                1,
                "the mask now holds one CPU"
            );
            // Pinning to that CPU again must still be accepted.
            pin_current_thread(last as i32)
        });
        assert_eq!(handle.join().unwrap(), Ok(()));
        assert!(pin_current_thread(cpu_count() as i32).is_err());
    }
}
