//! The loop thread: real-time setup, the plant link, and the clock of the two timing modes
//! around [`ControlLoop::cycle`].
//!
//! realtime: absolute `clock_nanosleep(CLOCK_MONOTONIC)` deadlines every period. After a late
//! wake-up the schedule skips the deadlines already past (counted as misses) rather than
//! running cycles back to back on stale data; the phase never drifts.
//!
//! fast: no sleeping. Each cycle waits for the plant's answer to the previous command (the
//! sample whose `command_seq` matches) and runs on simulated time `cycle * period`, so the
//! state sequence is bit-for-bit the same on every run and the same as a realtime run without
//! missed deadlines.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use armd_core::record::CycleRecord;
use armd_core::wire::{Fault, Faults, JointState, Percentiles, Status};
use armd_ipc::clock::{monotonic_ns, sleep_until, unix_time_of_monotonic};
use armd_ipc::link::{LinkError, LinkRobot};
use armd_ipc::rt;

use crate::commands::LoopEnds;
use crate::config::LoopMode;
use crate::control_loop::plant_link::{DaemonLink, Drain};
use crate::control_loop::{ControlLoop, CycleTiming, LoopSetup};
use crate::shared::Shared;

/// Called on the loop thread after every cycle (tests use it to mark the steady state for the
/// counting allocator). Must not allocate or block.
pub trait CycleObserver: Send {
    fn after_cycle(&mut self, cycle: u64);
    /// The loop has left its last cycle (teardown follows).
    fn loop_ended(&mut self) {}
}

/// Why the loop did not run.
#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    #[error("real-time scheduling not available ({problems}); refusing to run (--strict-rt)")]
    StrictRt { problems: String },
    #[error(transparent)]
    Link(#[from] LinkError),
}

/// Everything the loop thread needs.
pub struct RunnerSetup<const N: usize> {
    pub loop_setup: LoopSetup<N>,
    pub commands: Option<LoopEnds<N>>,
    /// Producer side of the recorder ring (None: nobody records).
    pub recorder: Option<rtrb::Producer<CycleRecord>>,
    pub shared: Arc<Shared>,
    pub instance: String,
    pub mode: LoopMode,
    pub cpu: i32,
    pub priority: i32,
    pub mlockall: bool,
    /// CPU idle-latency request held while the loop runs in realtime mode, us (None: none).
    pub cpu_dma_latency_us: Option<i32>,
    pub strict_rt: bool,
    /// Fast mode: wall time to wait for the plant's answer.
    pub fast_sample_timeout: Duration,
    /// Fast mode: wall time a cycle waits for room in a full recorder ring before it drops
    /// the record ([`FAST_RECORDER_WAIT`]; zero: drop at once, as in realtime).
    pub fast_recorder_wait: Duration,
    /// Stop after this much loop time, s (benchmarks, tests).
    pub duration: Option<f64>,
    pub observer: Option<Box<dyn CycleObserver>>,
}

/// What the loop reports when it ends.
#[derive(Clone, Copy, Debug)]
pub struct LoopSummary {
    pub cycles: u64,
    /// Loop time reached, s.
    pub loop_time: f64,
    /// Wall time from the first controlled cycle to the end, s.
    pub wall_time: f64,
    /// FNV-1a digest of every fresh joint state used (q, qd, tau, wrench bits): equal
    /// digests mean bit-identical state sequences.
    pub state_digest: u64,
    pub final_state: JointState,
    pub rt_active: bool,
    /// Deadlines missed (control periods without a cycle), as in the status.
    pub deadline_misses: u64,
    /// Cycles without a fresh joint state, and samples skipped (more than one in a drain), as
    /// in the status: a realtime run with none of these and no deadline miss used the same
    /// states in the same cycles as a fast run.
    pub missing_samples: u64,
    pub skipped_samples: u64,
    /// Faults present when the loop ended.
    pub faults: Faults,
    /// Controller cycle (state in, command out) over the run, ns (1 us bins).
    pub compute: Percentiles,
    /// Whole loop cycle (wake-up, or in fast mode the answer's arrival, to the end of the
    /// cycle's bookkeeping) over the run, ns. In fast mode the rest of a simulated period is
    /// the wait for the plant's answer.
    pub cycle: Percentiles,
}

/// FNV-1a over 64-bit words.
#[derive(Clone, Copy, Debug)]
pub struct Digest(pub u64);

impl Digest {
    pub const fn new() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// The measured values of a sample (not its sequence number, which counts the plant's
    /// idle publications before the first command and so depends on start-up timing).
    pub fn state(&mut self, s: &JointState) {
        let n = s.dof as usize;
        for v in s.q[..n]
            .iter()
            .chain(&s.qd[..n])
            .chain(&s.tau[..n])
            .chain(&s.wrench)
        {
            self.word(v.to_bits());
        }
    }
}

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

/// Fast mode: the longest a cycle waits for room in the recorder ring (wall time): long
/// enough for any disk hiccup a run should ride out, short enough that a dead recorder costs
/// seconds, not the run.
pub const FAST_RECORDER_WAIT: Duration = Duration::from_secs(2);

struct Cycle<'a, const N: usize> {
    ctl: ControlLoop<N>,
    link: &'a DaemonLink,
    recorder: Option<rtrb::Producer<CycleRecord>>,
    /// Fast mode: how long (wall time, ns) a cycle waits for room in a full recorder ring
    /// before counting a drop; None in realtime, where the loop never waits.
    recorder_wait_ns: Option<u64>,
    shared: &'a Shared,
    status: Status,
    digest: Digest,
    observer: Option<Box<dyn CycleObserver>>,
}

impl<const N: usize> Cycle<'_, N> {
    /// One cycle after the wake-up at `wake_ns`: control, publish, record, share.
    fn run(&mut self, drain: &Drain, timing: CycleTiming, wake_ns: u64) {
        let fresh = drain.newest.as_ref();
        if drain.count > 1 {
            self.ctl.stats_mut().skipped_samples += (drain.count - 1) as u64;
        }
        if let (Some(other), Some(s)) = (drain.other_session, fresh) {
            self.ctl.note_mixed_drain(other, s.session);
        }
        if let Some(s) = fresh {
            self.digest.state(s);
        }
        let control_start = monotonic_ns();
        let sent = match self.ctl.cycle(fresh, timing) {
            Some(cmd) => {
                let control_end = monotonic_ns();
                if self.link.publish(cmd).is_err() {
                    // Counted here, logged by the status thread (the loop never logs).
                    self.shared
                        .command_publish_failures
                        .fetch_add(1, Ordering::Relaxed);
                }
                Some(control_end - control_start)
            }
            None => None,
        };
        if let Some(compute) = sent {
            let cycle = monotonic_ns().saturating_sub(wake_ns);
            self.ctl.record_mut().compute_ns = compute.min(u32::MAX as u64) as u32;
            self.shared.compute.record(compute);
            self.shared.cycle.record(cycle);
            if timing.wake_latency_ns > 0 || timing.t_ns > 0 {
                self.shared.wake_latency.record(timing.wake_latency_ns);
            }
            self.shared.note_torque_step(self.ctl.last_torque_step());
            if let Some(p) = self.recorder.as_mut() {
                let record = *self.ctl.record();
                let mut pushed = p.push(record).is_ok();
                if let (false, Some(bound)) = (pushed, self.recorder_wait_ns) {
                    // Fast mode: simulated time has no deadline, so it waits for the recorder
                    // rather than lose cycles the run's recording is for (regression: a fast
                    // live run on a busy machine dropped 6927 records and its window analysis
                    // failed). A recorder that does not drain within the bound (a stalled
                    // disk, a dead thread) is counted as in realtime.
                    let since = monotonic_ns();
                    while !pushed && monotonic_ns().saturating_sub(since) < bound {
                        std::thread::yield_now();
                        pushed = p.push(record).is_ok();
                    }
                }
                if !pushed {
                    self.shared.recorder_drops.fetch_add(1, Ordering::Relaxed);
                    self.ctl.stats_mut().recorder_drops += 1;
                    self.ctl.set_fault(Fault::RecorderDrops, true);
                }
            }
            if !self.shared.ready.load(Ordering::Relaxed) {
                self.shared.ready.store(true, Ordering::Release);
            }
        }
        if let Some(note) = self.ctl.take_bad_state_note() {
            self.shared.bad_state.write(&note);
        }
        self.ctl.fill_status(&mut self.status);
        self.shared.status.write(&self.status);
        self.shared.note_faults(self.status.faults);
        self.shared.heartbeat.fetch_add(1, Ordering::Relaxed);
        if let Some(o) = self.observer.as_mut() {
            o.after_cycle(self.ctl.cycles());
        }
    }
}

/// Run the loop on the calling thread until stopped. Call on a dedicated thread.
pub fn run_loop<const N: usize>(mut setup: RunnerSetup<N>) -> Result<LoopSummary, LoopError> {
    let rt_setup = match setup.mode {
        LoopMode::Realtime => Some(rt::setup_realtime(&rt::RtSettings {
            cpu: setup.cpu,
            priority: setup.priority,
            mlockall: setup.mlockall,
            cpu_dma_latency_us: setup.cpu_dma_latency_us,
        })),
        // Fast mode never runs SCHED_FIFO: it does not sleep, and a FIFO thread that does not
        // sleep starves the plant. Its results do not depend on wake-up latency either, so it
        // holds no idle-latency request.
        LoopMode::Fast => None,
    };
    // Held until the loop returns: the kernel drops the request when the file closes.
    let (rt_report, _cpu_latency) = match rt_setup {
        Some(s) => (Some(s.report), s.cpu_latency),
        None => (None, None),
    };
    let rt_active = rt_report.as_ref().is_some_and(|r| r.active());
    let rt_degraded = rt_report.as_ref().is_some_and(|r| r.degraded());
    if let Some(r) = &rt_report {
        if !r.complete() {
            if setup.strict_rt {
                return Err(LoopError::StrictRt {
                    problems: r.problems(),
                });
            }
            tracing::warn!(
                "running without full real-time scheduling: {}",
                r.problems()
            );
        } else {
            tracing::info!(
                cpu = setup.cpu,
                priority = setup.priority,
                cpu_dma_latency_us = ?setup.cpu_dma_latency_us,
                "loop thread: SCHED_FIFO, pinned, memory locked, CPU idle-latency request held"
            );
        }
    }
    let robot_name = setup.loop_setup.model.name();
    let mut link = DaemonLink::open(&LinkRobot {
        instance: &setup.instance,
        name: robot_name,
        dof: N,
        this: "this armd controls",
    })?;
    link.set_fast(setup.mode == LoopMode::Fast);
    setup.loop_setup.rt_active = rt_active;
    let mut ctl = ControlLoop::new(setup.loop_setup, setup.commands.take());
    if !rt_active && setup.mode == LoopMode::Realtime {
        ctl.set_fault(Fault::RtUnavailable, true);
    }
    if rt_degraded {
        ctl.set_fault(Fault::RtDegraded, true);
    }
    let period_ns = {
        let mut s = Status::zeroed();
        ctl.fill_status(&mut s);
        setup.shared.status.write(&s);
        (setup_period(&setup.fast_sample_timeout, &ctl)).max(1)
    };
    let duration_ns = setup.duration.map(|d| (d * 1e9) as u64);
    let mut c = Cycle {
        ctl,
        link: &link,
        recorder: setup.recorder.take(),
        recorder_wait_ns: (setup.mode == LoopMode::Fast && !setup.fast_recorder_wait.is_zero())
            .then(|| setup.fast_recorder_wait.as_nanos().min(u64::MAX as u128) as u64),
        shared: &setup.shared,
        status: Status::zeroed(),
        digest: Digest::new(),
        observer: setup.observer.take(),
    };
    let mut wall_start: Option<u64> = None;
    let mut stopping = false;
    // Lock again now that the plant link and everything the loop touches are mapped (rt.rs).
    if rt_report.as_ref().is_some_and(|r| r.mlocked.is_ok()) {
        if let Err(e) = rt::lock_loop_memory() {
            tracing::warn!("locking the loop's memory at its start: {e}");
        }
    }
    crate::control_loop::loop_pool::enter_loop();
    let mut loop_t_ns = 0u64;

    match setup.mode {
        LoopMode::Realtime => {
            let mut next = monotonic_ns() + period_ns;
            let mut t0: Option<u64> = None;
            let mut missed = 0u64;
            loop {
                sleep_until(next);
                let wake = monotonic_ns();
                let d = link.drain();
                if t0.is_none() && d.newest.is_some() {
                    t0 = Some(next);
                    wall_start = Some(wake);
                    // Loop time 0 is this deadline: its Unix time stamps the recording.
                    setup
                        .shared
                        .loop_epoch_unix_ns
                        .store(unix_time_of_monotonic(next).max(1), Ordering::Relaxed);
                }
                let t_ns = t0.map_or(0, |t0| next - t0);
                loop_t_ns = t_ns;
                let timing = CycleTiming {
                    t_ns,
                    wake_latency_ns: wake.saturating_sub(next),
                    missed_deadlines: missed,
                };
                c.run(&d, timing, wake);
                if stopping {
                    break;
                }
                // The same end as fast mode: stop once the loop time of the *next* cycle
                // reaches the duration (cycles at 0 .. d - T, then the stopping cycle at d), so
                // that a realtime run without late samples runs the cycles a fast run runs
                // (regression: realtime ran one cycle more, and its state digest differed).
                if setup.shared.stop_requested()
                    || duration_ns.is_some_and(|d| t0.is_some() && t_ns + period_ns >= d)
                {
                    c.ctl.begin_stop();
                    stopping = true;
                }
                next += period_ns;
                let now = monotonic_ns();
                missed = 0;
                if now >= next {
                    // Overran into the next period: skip every deadline already past.
                    let behind = (now - next) / period_ns + 1;
                    next += behind * period_ns;
                    missed = behind;
                }
            }
        }
        LoopMode::Fast => {
            let mut expected: Option<u64> = None;
            let mut sim_t = 0u64;
            loop {
                if !c.ctl.have_plant() && setup.shared.stop_requested() {
                    break;
                }
                let d = link.wait_for_answer(expected, setup.fast_sample_timeout, monotonic_ns);
                let wake = monotonic_ns();
                if wall_start.is_none() && d.newest.is_some() {
                    wall_start = Some(wake);
                    // Simulated time 0 is put at the wall-clock time of the first cycle: the
                    // recording shows the right date, its stamps advance at simulated rate.
                    setup
                        .shared
                        .loop_epoch_unix_ns
                        .store(unix_time_of_monotonic(wake).max(1), Ordering::Relaxed);
                }
                let had_plant = c.ctl.have_plant();
                let timing = CycleTiming {
                    t_ns: sim_t,
                    wake_latency_ns: 0,
                    missed_deadlines: 0,
                };
                loop_t_ns = sim_t;
                c.run(&d, timing, wake);
                if c.ctl.have_plant() {
                    expected = Some(c.ctl.last_command().seq);
                    if had_plant || d.newest.is_some() {
                        sim_t += period_ns;
                    }
                }
                if stopping {
                    break;
                }
                if setup.shared.stop_requested()
                    || duration_ns.is_some_and(|d| c.ctl.have_plant() && sim_t >= d)
                {
                    c.ctl.begin_stop();
                    stopping = true;
                }
            }
        }
    }
    crate::control_loop::loop_pool::leave_loop();
    if let Some(o) = c.observer.as_mut() {
        o.loop_ended();
    }
    let wall_time = wall_start.map_or(0.0, |w| (monotonic_ns() - w) as f64 * 1e-9);
    // After the loop: the percentiles' scratch may allocate here.
    let mut scratch = vec![0u32; crate::shared::histogram::BINS];
    c.ctl.fill_status(&mut c.status);
    setup.shared.status.write(&c.status);
    setup.shared.loop_done.store(true, Ordering::Release);
    Ok(LoopSummary {
        cycles: c.ctl.cycles(),
        loop_time: loop_t_ns as f64 * 1e-9,
        wall_time,
        state_digest: c.digest.0,
        final_state: *c.ctl.last_state(),
        rt_active,
        deadline_misses: c.ctl.stats_mut().deadline_misses,
        missing_samples: c.ctl.stats_mut().missing_samples,
        skipped_samples: c.ctl.stats_mut().skipped_samples,
        faults: c.ctl.faults(),
        compute: setup.shared.compute.percentiles(&mut scratch),
        cycle: setup.shared.cycle.percentiles(&mut scratch),
    })
}

fn setup_period<const N: usize>(_timeout: &Duration, ctl: &ControlLoop<N>) -> u64 {
    (ctl.period() * 1e9).round() as u64
}
