//! The status thread (normal priority): publishes `Status` at `status.rate`, fills in the
//! timing percentiles, drives sd_notify (READY once the loop controls a plant, WATCHDOG only
//! while the loop's heartbeat moves), and logs every fault when it is raised and when it
//! clears, with its context (the loop never logs; it only counts transitions, see
//! `Shared::note_faults`).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use armd_core::wire::{from_wire_name, DaemonState, Fault, Faults, Status, TrajectoryState};
use armd_ipc::clock::{monotonic_ns, sleep_until};
use armd_ipc::node::{self, NodeRole};
use armd_ipc::notify::Notifier;
use armd_ipc::services::{create_status_publisher, ServiceLimits};

use crate::server::{spawn_thread, ServerError};
use crate::shared::histogram::BINS;
use crate::shared::{FaultCounts, Shared};

pub struct StatusContext {
    pub instance: String,
    pub rate: f64,
    pub watchdog_fraction: f64,
    pub shared: Arc<Shared>,
    pub housekeeping_cpu: i32,
    /// Subscriber and node limits of the status service (`[control]`).
    pub limits: ServiceLimits,
}

/// Open the status service and spawn the thread; it ends once the loop is done (after
/// publishing the final status).
pub fn spawn(
    setup: StatusContext,
) -> Result<std::thread::JoinHandle<Result<(), ServerError>>, ServerError> {
    spawn_thread("armd-status", move || run(setup))
}

fn run(setup: StatusContext) -> Result<(), ServerError> {
    if let Err(e) = armd_ipc::rt::pin_current_thread(setup.housekeeping_cpu) {
        tracing::debug!("status thread not pinned: {e}");
    }
    let node = node::for_role(NodeRole::Status, &setup.instance)?;
    let publisher = create_status_publisher(&node, &setup.instance, setup.limits)?;

    let notifier = Notifier::from_env();
    // `clamp` keeps NaN, and `mul_f64(NaN)` panics: a NaN fraction (refused by the config
    // validation, defended here too) pets at half the interval.
    let fraction = if setup.watchdog_fraction.is_nan() {
        0.5
    } else {
        setup.watchdog_fraction.clamp(0.05, 0.9)
    };
    let watchdog = Notifier::watchdog_interval().map(|w| w.mul_f64(fraction));
    let mut last_pet = Instant::now();
    let mut last_heartbeat = u64::MAX;
    let mut ready_sent = false;
    let mut scratch = vec![0u32; BINS];
    let mut faults_seen = FaultLog::default();
    let mut publish_failures_seen = 0u64;
    // At most 1 kHz, whatever the rate (a NaN or huge rate would make this 0: a busy loop).
    let period_ns = ((1e9 / setup.rate) as u64).max(1_000_000);
    let mut next = monotonic_ns();
    loop {
        next += period_ns;
        sleep_until(next);
        let done = setup.shared.loop_done.load(Ordering::Acquire);
        let mut s = setup.shared.status.read();
        s.timing.wake_latency_ns = setup.shared.wake_latency.percentiles(&mut scratch);
        s.timing.compute_ns = setup.shared.compute.percentiles(&mut scratch);
        s.timing.cycle_ns = setup.shared.cycle.percentiles(&mut scratch);
        s.torque_step_max = setup.shared.take_torque_step_max();
        s.faults |= setup.shared.external_faults.load(Ordering::Relaxed);
        // The servers' slot (the loop leaves `last_command` zeroed); a panicked holder left a
        // whole value.
        s.last_command = *setup
            .shared
            .last_command
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        faults_seen.log_transitions(&setup.shared, &s);
        let failures = setup
            .shared
            .command_publish_failures
            .load(Ordering::Relaxed);
        if failures > publish_failures_seen {
            tracing::warn!(
                "{} torque commands could not be published since the previous status ({failures} in all); the plant held the previous torque for those periods",
                failures - publish_failures_seen
            );
            publish_failures_seen = failures;
        }
        // A status that cannot be published (no memory for the sample) is replaced by the
        // next one a period later; subscribers see the newest.
        setup.shared.published.write(&s);
        if let Ok(sample) = publisher.loan_uninit() {
            let _ = sample.write_payload(s).send();
        }
        if !ready_sent && setup.shared.ready.load(Ordering::Acquire) {
            notifier.send("READY=1");
            ready_sent = true;
            tracing::info!("ready: the loop controls the plant");
        }
        if let Some(interval) = watchdog {
            let hb = setup.shared.heartbeat.load(Ordering::Relaxed);
            if hb != last_heartbeat && last_pet.elapsed() >= interval {
                notifier.send("WATCHDOG=1");
                last_pet = Instant::now();
                last_heartbeat = hb;
            }
        }
        if done {
            notifier.send("STOPPING=1");
            // Let subscribers see the final state before the service goes away.
            std::thread::sleep(Duration::from_millis(2 * (1000.0 / setup.rate) as u64));
            break;
        }
    }
    Ok(())
}

/// What the status thread has logged of each fault so far.
#[derive(Default)]
struct FaultLog {
    seen: [FaultCounts; 32],
}

impl FaultLog {
    /// Log the transitions since the previous sample: one line per transition (with its
    /// context), or one summary line for a fault that flapped more than twice in between.
    fn log_transitions(&mut self, shared: &Shared, s: &Status) {
        for fault in Fault::ALL {
            let i = fault.bit().trailing_zeros() as usize;
            let now = shared.fault_counts(fault.bit());
            let seen = std::mem::replace(&mut self.seen[i], now);
            let raised = now.raised - seen.raised;
            let cleared = now.cleared - seen.cleared;
            let transitions = raised + cleared;
            if transitions == 0 {
                continue;
            }
            let set_now = Faults(s.faults).contains(fault);
            if transitions > 2 {
                tracing::warn!(
                    fault = fault.name(),
                    cycle = s.cycles,
                    "fault {}: raised {raised} and cleared {cleared} times since the previous status sample; now {}",
                    fault.name(),
                    if set_now { "raised" } else { "cleared" }
                );
                continue;
            }
            // Transitions alternate and end in the current state.
            let first_is_raise = set_now == (transitions == 1);
            for k in 0..transitions {
                let is_raise = first_is_raise == (k % 2 == 0);
                let context = fault_context(fault, is_raise, s);
                if is_raise {
                    tracing::warn!(
                        fault = fault.name(),
                        cycle = s.cycles,
                        "fault raised: {} ({context})",
                        fault.name()
                    );
                } else {
                    tracing::info!(
                        fault = fault.name(),
                        cycle = s.cycles,
                        "fault cleared: {} ({context})",
                        fault.name()
                    );
                }
            }
        }
    }
}

/// What a user needs to know about a fault transition, from the status snapshot.
fn fault_context(fault: Fault, raised: bool, s: &Status) -> String {
    let n = (s.dof as usize).min(armd_core::MAX_DOF);
    let q = s.q[..n]
        .iter()
        .map(|v| format!("{v:.4}"))
        .collect::<Vec<_>>()
        .join(", ");
    let tr = &s.trajectory;
    let trajectory = match TrajectoryState::from_u8(tr.state) {
        Some(TrajectoryState::None) | None => "no trajectory".to_string(),
        Some(state) => format!("trajectory {} {}", tr.id, state.name()),
    };
    let state = DaemonState::from_u8(s.state).map_or("unknown", DaemonState::name);
    let controller = from_wire_name(&s.controller);
    match (fault, raised) {
        // Fields that belong to the transition itself (a fault may have come and gone since).
        (Fault::PlantLost, true) => format!(
            "at cycle {}: no joint state for `loop.plant_lost_after` cycles; holding at the last desired position; {trajectory}",
            s.plant_lost_cycle
        ),
        (Fault::PlantLost, false) => format!(
            "the plant answers again; re-anchored at the measured position ({} re-anchors so far); newest joint state at cycle {}",
            s.reanchors, s.last_state_cycle
        ),
        (Fault::NonFiniteTorque, true) => format!(
            "controller {controller} produced a non-finite torque; fault hold at the measured position q = [{q}], {trajectory}; `armctl resume` clears it"
        ),
        (Fault::BadState, true) => format!(
            "the plant sent an invalid joint state (protocol version, joint count or non-finite values) after cycle {}; {trajectory}; state {state}",
            s.last_state_cycle
        ),
        (Fault::WrenchLimit, true) => format!(
            "the measured end-effector wrench exceeded [guard] wrench_max; compliant stop (gravity compensation and damping, no stiffness) from q = [{q}], {trajectory}; `armctl resume` releases it once the wrench is below {:.0} % of the limit",
            100.0 * crate::control_loop::wrench_guard::RELEASE_FRACTION
        ),
        (Fault::WrenchLimit, false) => {
            format!("released by resume; holding at q = [{q}] with controller {controller}")
        }
        (Fault::NonFiniteTorque | Fault::BadState, false) => {
            format!("cleared by resume; holding at q = [{q}] with controller {controller}")
        }
        (Fault::RtUnavailable, true) => {
            "the loop runs without full real-time scheduling (SCHED_FIFO, memory locking or CPU affinity refused; see the line above)".into()
        }
        (Fault::RtDegraded, true) => {
            "the loop runs SCHED_FIFO with its memory locked, but without the CPU idle-latency request (/dev/cpu_dma_latency) or its CPU pinning (see the line above): wake-ups are slower than this machine allows".into()
        }
        (Fault::RecorderError, true) => {
            "the recorder stopped on an I/O error (see its log line); control continues, cycles are not recorded".into()
        }
        (Fault::RecorderDrops, true) => format!(
            "the recorder ring overflowed: {} cycle records dropped so far",
            s.timing.recorder_drops
        ),
        // Faults without a context of their own (and clearing of the others).
        _ => format!("at cycle {}; state {state}", s.cycles),
    }
}
