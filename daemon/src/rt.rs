//! Real-time setup of the loop thread: CPU affinity, SCHED_FIFO, mlockall, stack prefault.

/// What could be set up. Failures are reported once, by the caller.
#[derive(Clone, Debug)]
pub struct RtReport {
    pub pinned: Result<(), String>,
    pub fifo: Result<(), String>,
    pub mlocked: Result<(), String>,
}

impl RtReport {
    /// SCHED_FIFO and mlockall both in effect.
    pub fn active(&self) -> bool {
        self.fifo.is_ok() && self.mlocked.is_ok()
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
        v.join("; ")
    }
}

fn errno_text() -> String {
    std::io::Error::last_os_error().to_string()
}

/// Pin the calling thread to `cpu`.
pub fn pin_current_thread(cpu: i32) -> Result<(), String> {
    if cpu < 0 {
        return Ok(());
    }
    let ncpu = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    if cpu as usize >= ncpu {
        return Err(format!("cpu {cpu} does not exist ({ncpu} CPUs)"));
    }
    // SAFETY: cpu_set_t is plain data; CPU_SET writes inside it; sched_setaffinity(0) applies
    // to the calling thread.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu as usize, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(errno_text());
        }
    }
    Ok(())
}

/// SCHED_FIFO at `priority` for the calling thread.
pub fn set_fifo(priority: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: valid pointer to a sched_param for the calling thread.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    if rc != 0 {
        return Err(std::io::Error::from_raw_os_error(rc).to_string());
    }
    Ok(())
}

/// Lock current and future pages in memory.
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: no pointers involved.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(errno_text());
    }
    Ok(())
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

/// Full real-time setup for the loop thread (realtime mode).
pub fn setup_realtime(cpu: i32, priority: i32, mlock: bool) -> RtReport {
    let pinned = pin_current_thread(cpu);
    let mlocked = if mlock {
        lock_memory()
    } else {
        Err("disabled in config".into())
    };
    let fifo = set_fifo(priority);
    prefault_stack();
    RtReport {
        pinned,
        fifo,
        mlocked,
    }
}

/// Nice value for the calling thread (Linux keeps nice per thread). Background threads that
/// share the housekeeping core with the plant (the recorder compressing a chunk) run at a
/// positive nice so that the plant's 1 ms answer is not delayed behind them.
pub fn set_current_thread_nice(nice: i32) -> Result<(), String> {
    // SAFETY: gettid has no preconditions; setpriority with PRIO_PROCESS and a thread id
    // changes only that thread's nice value.
    let rc = unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, nice)
    };
    if rc != 0 {
        return Err(errno_text());
    }
    Ok(())
}
