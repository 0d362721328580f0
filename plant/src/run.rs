//! The plant process loop: stepped or free-running, with fault injection.

use std::time::Duration;

use armd_core::model::{default_pose, JVec, RobotModel, UnknownRobotError};
use armd_core::wire::{JointState, TorqueCommand, WireError};
use armd_ipc::clock::{monotonic_ns, sleep_until};
use armd_ipc::link::{LinkError, LinkRobot};
use armd_ipc::notify::Notifier;
use armd_ipc::rt;
use armd_ipc::signals::terminate_requested;

use crate::config::{PlantConfig, PlantMode};
use crate::link::{PlantLink, PlantLinkError};
use crate::sim_plant::{IdleOutcome, SimPlant};

/// Why the plant stopped with an error (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error("robot: {0}")]
    UnknownRobot(#[from] UnknownRobotError),
    #[error(transparent)]
    InitialPose(#[from] InitialPoseError),
    #[error(transparent)]
    Link(#[from] LinkError),
    #[error(transparent)]
    Transport(#[from] PlantLinkError),
    #[error(
        "the simulation diverged at plant time {t:.3} s (joint state not finite): check the \
         [environment] and [faults] settings"
    )]
    Diverged { t: f64 },
    #[error("real-time set-up incomplete ({problems}); refusing to run (--strict-rt)")]
    StrictRt { problems: String },
}

/// A configured initial pose the robot cannot start in.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InitialPoseError {
    #[error("q0: {given} values given, robot {robot} has {joints} joints")]
    JointCount {
        given: usize,
        robot: String,
        joints: usize,
    },
    #[error("q0: joint {joint}: {value:.3} rad outside the limits [{min:.3}, {max:.3}]")]
    OutsideLimits {
        joint: usize,
        value: f64,
        min: f64,
        max: f64,
    },
}

/// The configured initial pose as a joint vector, checking its length and limits; none
/// configured: the robot's default pose (`armd_core::model::default_pose`).
pub fn initial_pose<const N: usize>(
    model: &dyn RobotModel<N>,
    q0: &[f64],
) -> Result<JVec<N>, InitialPoseError> {
    if q0.is_empty() {
        return Ok(default_pose(model));
    }
    if q0.len() != N {
        return Err(InitialPoseError::JointCount {
            given: q0.len(),
            robot: model.name().to_owned(),
            joints: N,
        });
    }
    let q = JVec::<N>::from_column_slice(q0);
    let l = model.limits();
    for i in 0..N {
        // Written so that NaN (and a NaN limit) fails the check.
        if !(q[i].is_finite() && q[i] >= l.q_min[i] && q[i] <= l.q_max[i]) {
            return Err(InitialPoseError::OutsideLimits {
                joint: i + 1,
                value: q[i],
                min: l.q_min[i],
                max: l.q_max[i],
            });
        }
    }
    Ok(q)
}

/// What the fault injection does to one publication.
struct Publication {
    drop_every: u64,
    delay_ns: u64,
    stop_after_ns: Option<u64>,
    published: u64,
    stopped_logged: bool,
}

impl Publication {
    fn publish(&mut self, link: &PlantLink, s: &JointState) -> Result<(), PlantLinkError> {
        if let Some(stop) = self.stop_after_ns {
            if s.t_ns >= stop {
                if !self.stopped_logged {
                    tracing::warn!(t_ns = s.t_ns, "fault injection: stopped publishing");
                    self.stopped_logged = true;
                }
                return Ok(());
            }
        }
        self.published += 1;
        if self.drop_every > 0 && self.published.is_multiple_of(self.drop_every) {
            return Ok(());
        }
        if self.delay_ns > 0 {
            sleep_until(monotonic_ns() + self.delay_ns);
        }
        link.publish(s)
    }
}

/// Logs refused commands without flooding the log at 1 kHz: the first refusal of a run of
/// refusals is logged with its reason, then one summary line per second while they go on,
/// and one when commands are accepted again.
#[derive(Default)]
struct Refusals {
    count: u64,
    since_log: u64,
    last_log_ns: u64,
}

impl Refusals {
    const SUMMARY_NS: u64 = 1_000_000_000;

    fn refused(&mut self, cmd: &TorqueCommand, e: &WireError) {
        self.count += 1;
        self.since_log += 1;
        let now = monotonic_ns();
        if self.count == 1 {
            tracing::warn!(
                "refused command {}: {e} (further refusals are summarised)",
                cmd.seq
            );
            self.since_log = 0;
            self.last_log_ns = now;
        } else if now - self.last_log_ns >= Self::SUMMARY_NS {
            tracing::warn!(
                "refused {} more commands in the last {:.1} s, the latest (seq {}): {e}",
                self.since_log,
                (now - self.last_log_ns) as f64 * 1e-9,
                cmd.seq
            );
            self.since_log = 0;
            self.last_log_ns = now;
        }
    }

    fn accepted(&mut self) {
        if self.count > 0 {
            tracing::info!("commands accepted again after {} refused", self.count);
            *self = Refusals::default();
        }
    }
}

/// Run the plant until SIGTERM/SIGINT or `faults.exit_after`.
pub fn run<const N: usize>(mut plant: SimPlant<N>, cfg: &PlantConfig) -> Result<(), PlantError> {
    // The private iceoryx2 root, created and checked before the first node (issue 17).
    armd_ipc::iceoryx::use_root(cfg.ipc.root.as_deref()).map_err(|e| LinkError::Node(e.into()))?;
    let link = PlantLink::open(&LinkRobot {
        instance: &cfg.instance,
        name: plant.model().name(),
        dof: N,
        this: "this armd-plant simulates",
    })?;
    // Real-time set-up once the services are mapped (so that mlockall locks them); the
    // idle-latency request lives as long as this function (the process's stepping).
    let rt_setup = rt::setup_realtime(&cfg.rt.settings());
    let _cpu_latency = rt_setup.cpu_latency;
    let report = rt_setup.report;
    if !report.complete() {
        if cfg.rt.strict {
            return Err(PlantError::StrictRt {
                problems: report.problems(),
            });
        }
        tracing::warn!(
            "running without full real-time scheduling: {}",
            report.problems()
        );
    } else {
        tracing::info!(
            cpu = cfg.rt.cpu,
            priority = cfg.rt.priority,
            "step thread: SCHED_FIFO, pinned, memory locked, CPU idle-latency request held"
        );
    }
    let mut scheduling = Scheduling {
        fifo: report.fifo.is_ok(),
        priority: cfg.rt.priority,
        spinning: false,
    };
    // systemd: ready once the services are open; the watchdog is petted from this loop, so a
    // stuck plant stops petting.
    let notifier = Notifier::from_env();
    notifier.send("READY=1");
    let watchdog_ns = Notifier::watchdog_interval().map(|w| w.as_nanos() as u64 / 2);
    let mut last_pet = monotonic_ns();
    let period_ns = (cfg.period * 1e9).round() as u64;
    let exit_after_ns = cfg.faults.exit_after.map(|t| (t * 1e9) as u64);
    let mut publication = Publication {
        drop_every: cfg.faults.drop_every,
        delay_ns: (cfg.faults.delay * 1e9) as u64,
        stop_after_ns: cfg.faults.stop_publishing_after.map(|t| (t * 1e9) as u64),
        published: 0,
        stopped_logged: false,
    };
    let freerun = cfg.mode == PlantMode::Freerun;
    let mut refusals = Refusals::default();
    tracing::info!(robot = plant.model().name(), instance = %cfg.instance, mode = ?cfg.mode, "plant running");
    // Once running (a refused start says only why it was refused).
    armd_ipc::iceoryx::warn_unless_on_ram_filesystem();
    // Periods counted on the plant's own clock while no command arrives; also the free-run
    // clock. Absolute deadlines, re-armed after every command in stepped mode.
    let mut next_tick = monotonic_ns() + period_ns;
    publication.publish(&link, &plant.sample(freerun))?;
    let mut exit_reason = "signal";
    // Wall time of the last accepted command, for the brake log line.
    let mut last_command_wall = monotonic_ns();
    // Time from publishing a state to receiving the next command: short in fast mode (the
    // daemon answers at once), about a period in realtime mode. Consecutive answers within the
    // spin window decide whether to spin (several, so that one on-time cycle right after a
    // late one in realtime mode does not make the step thread leave SCHED_FIFO).
    let mut last_published_ns = monotonic_ns();
    let mut fast_answers: u32 = 0;
    while !terminate_requested() {
        if plant.diverged() {
            // Publishing would only feed the daemon states it refuses (bad_state); a robot
            // driver whose sensors fail stops the same way.
            return Err(PlantError::Diverged { t: plant.state().t });
        }
        if let Some(limit) = exit_after_ns {
            if (plant.state().t * 1e9) as u64 >= limit {
                exit_reason = "fault injection exit_after";
                break;
            }
        }
        let now = monotonic_ns();
        if let Some(w) = watchdog_ns {
            if now - last_pet >= w {
                notifier.send("WATCHDOG=1");
                last_pet = now;
            }
        }
        if freerun {
            sleep_until(next_tick);
            next_tick += period_ns;
            let now = monotonic_ns();
            if now > next_tick {
                // Overran by more than a period: keep the phase, skip the lost ticks.
                next_tick += (now - next_tick) / period_ns * period_ns + period_ns;
            }
            match link.newest_command()? {
                Some(cmd) => {
                    match plant.accept(&cmd) {
                        Ok(()) => {
                            last_command_wall = monotonic_ns();
                            refusals.accepted();
                        }
                        Err(e) => refusals.refused(&cmd, &e),
                    }
                    plant.advance();
                }
                None => match plant.idle_period() {
                    IdleOutcome::BrakeEngaged => log_brake(&plant, cfg, last_command_wall),
                    IdleOutcome::Waiting if plant.started() => plant.advance(),
                    _ => {}
                },
            }
            publication.publish(&link, &plant.sample(true))?;
            continue;
        }
        // Stepped: wait for a command, but no longer than the next tick of our own clock.
        if now < next_tick {
            let spinning = fast_answers >= FAST_ANSWERS_TO_SPIN;
            scheduling.set_spinning(spinning);
            let spin = if spinning {
                Duration::from_nanos(SPIN_WINDOW_NS)
            } else {
                Duration::ZERO
            };
            link.wait_for_command(Duration::from_nanos(next_tick - now), spin)?;
        }
        match link.newest_command()? {
            Some(cmd) => {
                let was_braking = plant.braking() && plant.started();
                match plant.accept(&cmd) {
                    Ok(()) => {
                        last_command_wall = monotonic_ns();
                        refusals.accepted();
                        if was_braking {
                            tracing::info!(seq = cmd.seq, "commands resumed: brake released");
                        }
                        let gap = monotonic_ns().saturating_sub(last_published_ns);
                        fast_answers = if gap < SPIN_WINDOW_NS {
                            fast_answers.saturating_add(1)
                        } else {
                            0
                        };
                        plant.advance();
                        let mut s = plant.sample(false);
                        if fast_answers >= FAST_ANSWERS_TO_SPIN {
                            // We spin for the next command (the top of the loop): the daemon
                            // need not wake us.
                            s.flags |= JointState::FLAG_PLANT_SPINNING;
                        }
                        publication.publish(&link, &s)?;
                        last_published_ns = monotonic_ns();
                    }
                    Err(e) => refusals.refused(&cmd, &e),
                }
                next_tick = monotonic_ns() + period_ns;
            }
            None if monotonic_ns() >= next_tick => {
                // A period without a command: nobody drives the plant fast now (a fast-mode
                // daemon that ended, or stalled); back to sleeping, and to SCHED_FIFO.
                fast_answers = 0;
                let outcome = plant.idle_period();
                if outcome == IdleOutcome::BrakeEngaged {
                    log_brake(&plant, cfg, last_command_wall);
                }
                // Before the first command and while braking the plant keeps publishing on its
                // own clock, so a (re)starting daemon finds samples.
                if plant.braking() {
                    publication.publish(&link, &plant.sample(false))?;
                }
                next_tick += period_ns;
                let now = monotonic_ns();
                if now > next_tick + period_ns {
                    next_tick = now + period_ns;
                }
            }
            None => {}
        }
    }
    notifier.send("STOPPING=1");
    tracing::info!(reason = exit_reason, "plant stopping");
    Ok(())
}

/// A daemon that answers a published state within this window is driving the plant faster
/// than real time; the plant then spins up to this long for the next command before blocking.
const SPIN_WINDOW_NS: u64 = 200_000;

/// Consecutive answers within [`SPIN_WINDOW_NS`] before the plant spins (and leaves SCHED_FIFO).
const FAST_ANSWERS_TO_SPIN: u32 = 3;

/// The step thread's scheduling: SCHED_FIFO while it sleeps between commands (realtime), normal
/// priority while it spins for a fast-mode daemon (a spinning FIFO thread starves its CPU).
/// Changes only when the driving changes: a system call per transition, none per period.
struct Scheduling {
    /// SCHED_FIFO was had at start.
    fifo: bool,
    priority: i32,
    spinning: bool,
}

impl Scheduling {
    fn set_spinning(&mut self, spinning: bool) {
        if spinning == self.spinning || !self.fifo {
            self.spinning = spinning;
            return;
        }
        self.spinning = spinning;
        let r = if spinning {
            rt::set_normal()
        } else {
            rt::set_fifo(self.priority)
        };
        match r {
            Ok(()) => tracing::debug!(spinning, "step thread scheduling changed"),
            Err(e) => {
                // Staying on the policy it has is safe either way: FIFO with a bounded spin, or
                // normal priority. Said once; no further attempts.
                tracing::warn!(spinning, "changing the step thread's scheduling: {e}");
                self.fifo = false;
            }
        }
    }
}

fn log_brake<const N: usize>(plant: &SimPlant<N>, cfg: &PlantConfig, last_command_wall_ns: u64) {
    tracing::warn!(
        "braking: no command for {} periods ({:.1} ms), last command seq {}, {:.1} ms of wall time since it",
        plant.brake_after_periods(),
        plant.brake_after_periods() as f64 * cfg.period * 1e3,
        plant.last_command_seq(),
        (monotonic_ns() - last_command_wall_ns) as f64 * 1e-6
    );
}
