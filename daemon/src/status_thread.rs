//! The status thread (normal priority): publishes `Status` at `status.rate`, fills in the
//! timing percentiles, and drives sd_notify (READY once the loop controls a plant, WATCHDOG
//! only while the loop's heartbeat moves).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use armd_core::wire::{ServiceKind, Status};
use armd_plant::clock::{monotonic_ns, sleep_until};
use armd_plant::link::protocol_verifier;
use iceoryx2::prelude::*;

use crate::histogram::BINS;
use crate::notify::Notifier;
use crate::plant_link::{node, service_name};
use crate::shared::Shared;

pub struct StatusThreadSetup {
    pub instance: String,
    pub rate: f64,
    pub watchdog_fraction: f64,
    pub shared: Arc<Shared>,
    pub housekeeping_cpu: i32,
}

/// Open the status service and spawn the thread; it ends once the loop is done (after
/// publishing the final status).
pub fn spawn(setup: StatusThreadSetup) -> Result<std::thread::JoinHandle<Result<()>>> {
    let handle = std::thread::Builder::new()
        .name("armd-status".into())
        .spawn(move || run(setup))
        .context("spawning the status thread")?;
    Ok(handle)
}

fn run(setup: StatusThreadSetup) -> Result<()> {
    if let Err(e) = crate::rt::pin_current_thread(setup.housekeeping_cpu) {
        tracing::debug!("status thread not pinned: {e}");
    }
    let node = node(&format!("armd-{}-status", setup.instance))?;
    let name = service_name(&setup.instance, ServiceKind::Status)?;
    let service = node
        .service_builder(&name)
        .publish_subscribe::<Status>()
        .max_publishers(2)
        .max_subscribers(16)
        .history_size(1)
        .subscriber_max_buffer_size(4)
        .enable_safe_overflow(true)
        .open_or_create_with_attributes(&protocol_verifier()?)
        .with_context(|| {
            format!("opening service {name} (is another armd running as this instance?)")
        })?;
    let publisher = service
        .publisher_builder()
        .backpressure_strategy(BackpressureStrategy::DiscardData)
        .create()
        .context("creating the status publisher")?;

    let notifier = Notifier::from_env();
    let watchdog =
        Notifier::watchdog_interval().map(|w| w.mul_f64(setup.watchdog_fraction.clamp(0.05, 0.9)));
    let mut last_pet = Instant::now();
    let mut last_heartbeat = u64::MAX;
    let mut ready_sent = false;
    let mut scratch = vec![0u32; BINS];
    let period_ns = (1e9 / setup.rate) as u64;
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
