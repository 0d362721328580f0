//! One control cycle, without clocks or IPC: newest joint state in, guarded torque command and
//! cycle record out. The runner (`runner.rs`) supplies time and moves the samples; tests drive
//! this directly.

use std::sync::Arc;

use armd_core::control::{
    ControlDiagnostics, ControlInput, ControllerTable, Reference, CONTACT_MARGIN_DIAGNOSTIC,
};
use armd_core::model::{JVec, RobotModel};
use armd_core::record::CycleRecord;
use armd_core::wire::{
    to_wire_array, to_wire_name, AbortReason, DaemonState, Fault, Faults, JointState, ObstacleSet,
    Status, StatusWarnings, TimingMode, TimingStats, TorqueCommand, TrajectoryState,
    PROTOCOL_VERSION, STATUS_CONTROLLER_NAME,
};
use armd_core::MAX_DOF;
use nalgebra::Vector6;

use crate::commands::{LoopCommand, LoopEnds, Returned};
use crate::control_loop::guard::TorqueGuard;
use crate::control_loop::motion::Motion;
use crate::control_loop::state_screen::{BadStateNote, BadStateReason, StateScreen, Verdict};
use crate::control_loop::tracking_switch::TrackingSwitch;

/// Everything the loop needs, built before it starts.
pub struct LoopSetup<const N: usize> {
    pub model: Arc<dyn RobotModel<N>>,
    pub controllers: ControllerTable<N>,
    /// Index of the controller active at start.
    pub initial_controller: usize,
    /// Index of the `hold` controller, used for fault holds.
    pub hold_controller: usize,
    pub guard: TorqueGuard<N>,
    /// Control period, s.
    pub period: f64,
    /// Consecutive missing samples before `plant_lost`.
    pub plant_lost_after: u32,
    /// Compute end-effector poses for the cycle record (only worth it when recording).
    pub record_poses: bool,
    /// How the runner clocks the loop (reported in status).
    pub mode: TimingMode,
    pub rt_active: bool,
}

/// How the runner's clock saw this cycle.
#[derive(Clone, Copy, Debug, Default)]
pub struct CycleTiming {
    /// Loop time, ns since the first cycle with a plant (scheduled time, not wake time).
    pub t_ns: u64,
    pub wake_latency_ns: u64,
    /// Deadlines skipped before this cycle (0 = on schedule).
    pub missed_deadlines: u64,
}

impl CycleTiming {
    /// Loop time at which this cycle actually woke up (scheduled time plus wake-up latency):
    /// what the state screen measures the plant's motion over. The scheduled time alone
    /// undercounts after a late wake-up, during which a free-running plant goes on moving
    /// (regression `regression_a_late_wake_up_refused_a_moving_plant_as_bad_state`: after an
    /// 80 ms stall of the loop's CPU the soak's moving arm was refused as `bad_state`). In fast
    /// mode the latency is 0, so nothing changes there.
    pub fn woke_at_ns(&self) -> u64 {
        self.t_ns.saturating_add(self.wake_latency_ns)
    }
}

pub struct ControlLoop<const N: usize> {
    model: Arc<dyn RobotModel<N>>,
    controllers: ControllerTable<N>,
    controller_names: [[u8; STATUS_CONTROLLER_NAME]; 32],
    /// Per controller: the `extra` slot named `contact_margin` (its stability margin), if any.
    margin_slots: [Option<usize>; 32],
    /// The active controller's margin at the last cycle (NaN: none).
    contact_margin: f64,
    active: usize,
    hold_controller: usize,
    guard: TorqueGuard<N>,
    motion: Motion<N>,
    commands: Option<LoopEnds<N>>,
    period: f64,
    plant_lost_after: u32,
    record_poses: bool,

    /// Newest good joint state (the last one the loop controlled on).
    last: JointState,
    /// Decides which received states are good (`state_screen`).
    screen: StateScreen<N>,
    /// A drain of this cycle held samples of the followed session and another one.
    mixed_drain: Option<u64>,
    /// In the hold raised by `bad_state` (until Resume).
    bad_state_hold: bool,
    /// In the wrench guard's compliant stop (`wrench_limit`, until a Resume releases it).
    wrench_stop: bool,
    /// The state received this cycle was refused (`FLAG_STATE_REFUSED`).
    refused_this_cycle: bool,
    /// The latest refusal, for the log outside the loop; `bad_note_new`: not yet taken.
    bad_note: BadStateNote,
    bad_note_new: bool,
    /// Trajectories under a controller that does not track them run on the tracking one.
    tracking_switch: TrackingSwitch,
    have_plant: bool,
    consecutive_missing: u32,
    faults: Faults,
    cycle: u64,
    t_ns: u64,
    last_state_cycle: u64,
    plant_lost_cycle: u64,
    reanchors: u64,
    stats: TimingStats,
    last_tau: JVec<N>,
    last_torque_step: f64,
    command: TorqueCommand,
    record: CycleRecord,
    /// The active controller was reset this cycle before its step (`FLAG_CONTROLLER_RESET`).
    reset_this_cycle: bool,
    stopping: bool,
    mode: TimingMode,
    rt_active: bool,
    /// The obstacles of the controllers with an obstacle subtask (the configured ones until
    /// a `SetObstacles`), and how many `SetObstacles` were applied (recorded, evented).
    obstacles: ObstacleSet,
    obstacles_applied: u32,
}

impl<const N: usize> ControlLoop<N> {
    pub fn new(setup: LoopSetup<N>, commands: Option<LoopEnds<N>>) -> Self {
        assert!(
            N <= MAX_DOF,
            "robots with more than MAX_DOF joints cannot be sent on the wire"
        );
        let mut names = [[0u8; STATUS_CONTROLLER_NAME]; 32];
        for (i, name) in setup.controllers.names().enumerate().take(32) {
            names[i] = to_wire_name(name);
        }
        let mut margin_slots = [None; 32];
        for (i, slot) in margin_slots.iter_mut().enumerate() {
            *slot = setup.controllers.get(i).and_then(|c| {
                c.diagnostic_names()
                    .iter()
                    .position(|n| *n == CONTACT_MARGIN_DIAGNOSTIC)
            });
        }
        let mut motion = Motion::holding(setup.model.clone(), JVec::zeros());
        motion.set_task_references(
            setup
                .controllers
                .get(setup.initial_controller)
                .is_some_and(|c| c.takes_task_references()),
        );
        // The configured obstacles (every HyRiSo law of a table is built with the same set).
        let obstacles = (0..setup.controllers.len())
            .find_map(|i| setup.controllers.get(i).and_then(|c| c.obstacles()))
            .unwrap_or_default();
        let screen = StateScreen::new(setup.model.limits(), setup.period);
        let tracking_switch = TrackingSwitch::new(setup.controllers.tracking());
        Self {
            model: setup.model,
            controllers: setup.controllers,
            controller_names: names,
            margin_slots,
            contact_margin: f64::NAN,
            active: setup.initial_controller,
            hold_controller: setup.hold_controller,
            guard: setup.guard,
            motion,
            commands,
            period: setup.period,
            plant_lost_after: setup.plant_lost_after,
            record_poses: setup.record_poses,
            last: JointState::zeroed(N),
            screen,
            mixed_drain: None,
            bad_state_hold: false,
            wrench_stop: false,
            refused_this_cycle: false,
            bad_note: BadStateNote::default(),
            bad_note_new: false,
            tracking_switch,
            have_plant: false,
            consecutive_missing: 0,
            faults: Faults::default(),
            cycle: 0,
            t_ns: 0,
            last_state_cycle: 0,
            plant_lost_cycle: 0,
            reanchors: 0,
            stats: TimingStats::default(),
            last_tau: JVec::zeros(),
            last_torque_step: 0.0,
            command: TorqueCommand::zeroed(N),
            record: CycleRecord::default(),
            reset_this_cycle: false,
            stopping: false,
            mode: setup.mode,
            rt_active: setup.rt_active,
            obstacles,
            obstacles_applied: 0,
        }
    }

    /// Whether a plant has answered at least once (the loop controls a robot).
    /// Control period, s.
    pub fn period(&self) -> f64 {
        self.period
    }
    pub fn have_plant(&self) -> bool {
        self.have_plant
    }
    pub fn faults(&self) -> Faults {
        self.faults
    }
    pub fn cycles(&self) -> u64 {
        self.cycle
    }
    pub fn last_command(&self) -> &TorqueCommand {
        &self.command
    }
    pub fn last_state(&self) -> &JointState {
        &self.last
    }
    pub fn record(&self) -> &CycleRecord {
        &self.record
    }
    pub fn record_mut(&mut self) -> &mut CycleRecord {
        &mut self.record
    }
    /// Largest per-joint torque change of the last cycle, N m.
    pub fn last_torque_step(&self) -> f64 {
        self.last_torque_step
    }
    pub fn stats_mut(&mut self) -> &mut TimingStats {
        &mut self.stats
    }
    /// In a fault hold (status `fault_hold`): the plant is lost, the controller produced a
    /// non-finite torque, a joint state was refused (`bad_state`, until Resume), or the
    /// measured wrench exceeded `[guard] wrench_max` (the compliant stop, until a Resume
    /// releases it). A trajectory cannot run in any of them.
    pub fn in_fault_hold(&self) -> bool {
        self.faults.contains(Fault::PlantLost)
            || self.faults.contains(Fault::NonFiniteTorque)
            || self.bad_state_hold
            || self.wrench_stop
    }
    /// In the wrench guard's compliant stop.
    pub fn in_wrench_stop(&self) -> bool {
        self.wrench_stop
    }
    /// The latest refused joint state, once per refusal (the runner hands it to the log).
    pub fn take_bad_state_note(&mut self) -> Option<BadStateNote> {
        std::mem::take(&mut self.bad_note_new).then_some(self.bad_note)
    }
    /// The drain of this cycle held samples of two plant sessions, `a` and `b` (call before
    /// [`ControlLoop::cycle`]). When one of them is the followed session, a second plant is
    /// proven and this cycle's state is refused.
    pub fn note_mixed_drain(&mut self, a: u64, b: u64) {
        if !self.have_plant || self.faults.contains(Fault::PlantLost) {
            return;
        }
        let followed = self.last.session;
        if a == followed {
            self.mixed_drain = Some(b);
        } else if b == followed {
            self.mixed_drain = Some(a);
        }
    }
    pub fn set_fault(&mut self, f: Fault, on: bool) {
        if on {
            self.faults.insert(f)
        } else {
            self.faults.remove(f)
        }
    }

    fn give_back(&mut self, t: Option<Box<armd_core::trajectory::Trajectory<N>>>) {
        let Some(t) = t else { return };
        match self.commands.as_mut() {
            Some(ends) => ends.give_back(Returned::Trajectory(t)),
            // No server to free it (tests without rings): leaking beats freeing in the loop.
            None => std::mem::forget(t),
        }
    }

    fn q(&self) -> JVec<N> {
        JVec::<N>::from_fn(|i, _| self.last.q[i])
    }
    fn qd(&self) -> JVec<N> {
        JVec::<N>::from_fn(|i, _| self.last.qd[i])
    }

    /// Re-anchor: hold at the measured position with the active controller reset there.
    fn reanchor(&mut self) {
        let (q, qd) = (self.q(), self.qd());
        let old = self
            .motion
            .hold_at(q, TrajectoryState::Aborted, AbortReason::PlantLost);
        self.give_back(old);
        if let Some(c) = self.controllers.get_mut(self.active) {
            c.reset(self.model.as_ref(), &q, &qd);
            self.reset_this_cycle = true;
        }
    }

    fn switch_controller(&mut self, index: usize, t: f64) {
        if index >= self.controllers.len() || !self.have_plant {
            return;
        }
        let (q, qd) = (self.q(), self.qd());
        self.active = index;
        if let Some(c) = self.controllers.get_mut(index) {
            c.reset(self.model.as_ref(), &q, &qd);
            self.reset_this_cycle = true;
        }
        let task = self
            .controllers
            .get(index)
            .is_some_and(|c| c.takes_task_references());
        self.motion.set_task_references(task);
        // Bumpless: the reference restarts at the measured state (and blends back into a
        // running trajectory); idle, the new controller holds where the robot is.
        self.motion.reanchor(t, &q, &qd);
    }

    fn apply_commands(&mut self, t: f64) {
        // Commands wait in their ring until a plant answers (nothing to anchor them to).
        if !self.have_plant {
            return;
        }
        while let Some(cmd) = self.commands.as_mut().and_then(|e| e.next_command()) {
            match cmd {
                LoopCommand::Execute(traj) => {
                    // A fault raised between the server's acceptance and this cycle: the
                    // trajectory is refused here, and reported (status: this id aborted with
                    // the fault as reason) rather than dropped, so that a client following
                    // it learns at once that it cannot succeed.
                    let refused = if self.faults.contains(Fault::PlantLost) {
                        Some(AbortReason::PlantLost)
                    } else if self.in_fault_hold() || self.faults.contains(Fault::BadState) {
                        Some(AbortReason::Fault)
                    } else {
                        None
                    };
                    let old = self.motion.execute(traj, t);
                    self.give_back(old);
                    if let Some(reason) = refused {
                        // Holds where the reference stood before (no jump), aborted at once.
                        let traj = self.motion.hold_here(TrajectoryState::Aborted, reason);
                        self.give_back(traj);
                    }
                }
                LoopCommand::Hold => self.motion.hold(t),
                LoopCommand::Cancel => self.motion.cancel(t),
                LoopCommand::Resume => self.resume(t),
                LoopCommand::SwitchController(i) => {
                    // The user's choice stands for a trajectory the loop switched for.
                    self.tracking_switch.manual_switch();
                    self.switch_controller(i, t)
                }
                LoopCommand::ConfigureExecutor(config) => self.motion.configure(config),
                LoopCommand::SetObstacles(set) => self.set_obstacles(&set),
            }
        }
    }

    /// New obstacles for every controller with an obstacle subtask, before this cycle's step
    /// (the active one need not be the only one: a switch between the HyRiSo laws keeps
    /// them). `Copy` sets: no allocation.
    fn set_obstacles(&mut self, set: &ObstacleSet) {
        for i in 0..self.controllers.len() {
            if let Some(c) = self.controllers.get_mut(i) {
                if c.obstacles().is_some() {
                    c.set_obstacles(set);
                }
            }
        }
        self.obstacles = *set;
        self.obstacles_applied = self.obstacles_applied.wrapping_add(1);
    }

    /// Resume: continue after a hold, or leave a fault hold (`nonfinite_torque`, `bad_state`,
    /// the wrench guard's compliant stop) holding at the measured position with the active
    /// controller reset there. The compliant stop is left only when the newest measured
    /// wrench is back under the release level (`wrench_guard::RELEASE_FRACTION` of the
    /// limits); otherwise the Resume changes nothing and the stop (and any other fault hold)
    /// stays: the server answers the client that it was refused.
    fn resume(&mut self, t: f64) {
        if self.wrench_stop {
            let w = Vector6::from_column_slice(&self.last.wrench);
            if !self.guard.wrench_guard().is_none_or(|g| g.released(&w)) {
                return;
            }
            self.wrench_stop = false;
            self.faults.remove(Fault::WrenchLimit);
        } else if !self.faults.contains(Fault::NonFiniteTorque)
            && !self.faults.contains(Fault::BadState)
        {
            self.motion.resume(t);
            return;
        }
        self.faults.remove(Fault::NonFiniteTorque);
        self.faults.remove(Fault::BadState);
        self.bad_state_hold = false;
        let q = self.q();
        let old = self
            .motion
            .hold_at(q, TrajectoryState::Cancelled, AbortReason::None);
        self.give_back(old);
        let qd = self.qd();
        if let Some(c) = self.controllers.get_mut(self.active) {
            c.reset(self.model.as_ref(), &q, &qd);
            self.reset_this_cycle = true;
        }
    }

    /// The measured wrench exceeded `[guard] wrench_max`: raise `wrench_limit`, abort the
    /// trajectory (reason `fault`) and hand the arm to the compliant stop from this cycle on.
    fn enter_wrench_stop(&mut self, q: &JVec<N>) {
        self.wrench_stop = true;
        self.faults.insert(Fault::WrenchLimit);
        let old = self
            .motion
            .hold_at(*q, TrajectoryState::Aborted, AbortReason::Fault);
        self.give_back(old);
    }

    /// A received state was refused: raise `bad_state`, note why (for the log outside the
    /// loop) and, controlling a plant, hold at the last good state: the trajectory is aborted
    /// (reason `fault`) and the active controller holds the last good position until Resume.
    /// The cycle itself runs as a stale one (the previous torque, computed on the last good
    /// state, is sent again).
    fn refuse_state(&mut self, s: &JointState, reason: BadStateReason) {
        self.faults.insert(Fault::BadState);
        self.refused_this_cycle = true;
        self.bad_note = BadStateNote {
            count: self.bad_note.count + 1,
            cycle: self.cycle,
            seq: s.seq,
            reason,
            holding: self.have_plant,
        };
        self.bad_note_new = true;
        if self.have_plant && !self.bad_state_hold {
            self.bad_state_hold = true;
            let q = self.q();
            let old = self
                .motion
                .hold_at(q, TrajectoryState::Aborted, AbortReason::Fault);
            self.give_back(old);
        }
    }

    /// Ask for a hold (shutdown): the next cycle holds at the current desired position.
    pub fn begin_stop(&mut self) {
        self.stopping = true;
        let old = self
            .motion
            .hold_here(TrajectoryState::Aborted, AbortReason::Shutdown);
        self.give_back(old);
    }

    /// Run one cycle. `fresh` is the newest joint state received since the previous cycle
    /// (None: nothing new). Returns the command to publish, or None while no plant has ever
    /// answered (there is nothing safe to command).
    pub fn cycle(
        &mut self,
        fresh: Option<&JointState>,
        timing: CycleTiming,
    ) -> Option<&TorqueCommand> {
        // 1. Bookkeeping of the plant sample: only a good state is controlled on
        //    (state_screen); a refused one raises bad_state and the cycle runs as stale.
        let mut got_state = false;
        self.reset_this_cycle = false;
        self.refused_this_cycle = false;
        if let Some(s) = fresh {
            let adopting = !self.have_plant || self.faults.contains(Fault::PlantLost);
            let verdict = match self.mixed_drain.take() {
                Some(other) if !adopting => Verdict::Bad(BadStateReason::TwoSources {
                    followed: self.last.session,
                    other,
                }),
                _ => self
                    .screen
                    .judge(s, &self.last, adopting, timing.woke_at_ns()),
            };
            match verdict {
                Verdict::Bad(reason) => self.refuse_state(s, reason),
                Verdict::Duplicate => self.stats.duplicate_samples += 1,
                // Not used; counts as missing. The followed plant publishing again proves a
                // second plant; the followed plant staying silent makes it lost, and this
                // session is then adopted (a restarted plant).
                Verdict::Foreign => {}
                Verdict::Good | Verdict::Adopt => {
                    let first = !self.have_plant;
                    let returning = self.faults.contains(Fault::PlantLost);
                    self.last = *s;
                    self.have_plant = true;
                    self.consecutive_missing = 0;
                    self.last_state_cycle = self.cycle;
                    self.screen.accepted(timing.woke_at_ns());
                    got_state = true;
                    if first || returning {
                        if returning {
                            self.faults.remove(Fault::PlantLost);
                            self.reanchors += 1;
                        }
                        // Nothing has been applied to this plant yet: do not rate-limit the
                        // first torque against the previous plant's.
                        self.guard.unprime();
                        self.reanchor();
                    }
                }
            }
        }
        if !self.have_plant {
            return None;
        }
        let t = timing.t_ns as f64 * 1e-9;
        self.t_ns = timing.t_ns;
        self.stats.deadline_misses += timing.missed_deadlines;
        if !got_state {
            self.stats.missing_samples += 1;
            self.consecutive_missing = self.consecutive_missing.saturating_add(1);
            if self.consecutive_missing >= self.plant_lost_after
                && !self.faults.contains(Fault::PlantLost)
            {
                self.faults.insert(Fault::PlantLost);
                self.plant_lost_cycle = self.cycle;
                let old = self
                    .motion
                    .hold_here(TrajectoryState::Aborted, AbortReason::PlantLost);
                self.give_back(old);
            }
        }

        // 2. Commands from the control server; a trajectory that starts or ends under a
        //    controller that does not track trajectories switches to / from the tracking one.
        self.apply_commands(t);
        if got_state {
            let active_tracks = self
                .controllers
                .get(self.active)
                .is_some_and(|c| c.tracks_trajectories());
            let executing = self.motion.active_id();
            if let Some(to) = self
                .tracking_switch
                .decide(executing, self.active, active_tracks)
            {
                self.switch_controller(to, t);
            }
        }

        // 3. Control, or repeat the previous torque on stale data: a controller stepped twice
        //    on the same sample would integrate or difference garbage.
        let (q, qd) = (self.q(), self.qd());
        let mut flags = 0u32;
        let mut record_flags = 0u32;
        if got_state && !self.wrench_stop {
            let wrench = Vector6::from_column_slice(&self.last.wrench);
            if self
                .guard
                .wrench_guard()
                .is_some_and(|g| g.exceeded(&wrench))
            {
                self.enter_wrench_stop(&q);
            }
        }
        let wrench_guard = self.guard.wrench_guard().copied();
        let (tau_controller, tau, reference, goal, diagnostics) =
            if let (true, true, Some(g)) = (got_state, self.wrench_stop, wrench_guard) {
                // The compliant stop: gravity compensation and damping, no stiffness; the active
                // controller is not stepped (it is reset where the stop is released).
                let (reference, goal) = self.motion.sample(t, &q);
                let retired = self.motion.take_retired();
                self.give_back(retired);
                let tau_stop = g.stop_torque(self.model.as_ref(), &q, &qd);
                let (tau, report) = self.guard.apply(&tau_stop);
                record_flags |= CycleRecord::FLAG_WRENCH_STOP;
                if report.clamped {
                    self.stats.clamped_cycles += 1;
                    record_flags |= CycleRecord::FLAG_TORQUE_CLAMPED;
                }
                if report.rate_limited {
                    self.stats.rate_limited_cycles += 1;
                    record_flags |= CycleRecord::FLAG_TORQUE_RATE_LIMITED;
                }
                (
                    tau_stop,
                    tau,
                    reference,
                    goal,
                    ControlDiagnostics::default(),
                )
            } else if got_state {
                let (reference, goal) = self.motion.sample(t, &q);
                let retired = self.motion.take_retired();
                self.give_back(retired);
                let input = ControlInput {
                    t,
                    dt: self.period,
                    q,
                    qd,
                    tau_measured: JVec::<N>::from_fn(|i, _| self.last.tau[i]),
                    wrench: Vector6::from_column_slice(&self.last.wrench),
                    reference,
                    goal,
                };
                let model = self.model.as_ref();
                let out = match self.controllers.get_mut(self.active) {
                    Some(c) => c.step(model, &input),
                    None => armd_core::control::ControlOutput {
                        tau: JVec::repeat(f64::NAN),
                        diagnostics: ControlDiagnostics::default(),
                    },
                };
                let (mut tau, mut report) = self.guard.apply(&out.tau);
                let mut diagnostics = out.diagnostics;
                if report.non_finite {
                    // Fault hold: the hold controller at the measured position, this very cycle.
                    self.faults.insert(Fault::NonFiniteTorque);
                    let old = self
                        .motion
                        .hold_at(q, TrajectoryState::Aborted, AbortReason::Fault);
                    self.give_back(old);
                    self.active = self.hold_controller;
                    self.tracking_switch.forced_hold();
                    let model = self.model.as_ref();
                    if let Some(c) = self.controllers.get_mut(self.active) {
                        c.reset(model, &q, &qd);
                        let (r, g) = self.motion.sample(t, &q);
                        let out = c.step(
                            model,
                            &ControlInput {
                                reference: r,
                                goal: g,
                                ..input
                            },
                        );
                        diagnostics = out.diagnostics;
                        (tau, report) = self.guard.apply(&out.tau);
                    }
                    record_flags |= CycleRecord::FLAG_FAULT_HOLD;
                }
                if report.clamped {
                    self.stats.clamped_cycles += 1;
                    record_flags |= CycleRecord::FLAG_TORQUE_CLAMPED;
                }
                if report.rate_limited {
                    self.stats.rate_limited_cycles += 1;
                    record_flags |= CycleRecord::FLAG_TORQUE_RATE_LIMITED;
                }
                (out.tau, tau, reference, goal, diagnostics)
            } else {
                flags |= TorqueCommand::FLAG_STALE;
                record_flags |= CycleRecord::FLAG_STALE_STATE;
                let tau = *self.guard.previous();
                let (reference, goal) = self.motion.sample(t, &q);
                (tau, tau, reference, goal, ControlDiagnostics::default())
            };
        if self.reset_this_cycle {
            record_flags |= CycleRecord::FLAG_CONTROLLER_RESET;
        }
        // Stale cycles of the stop too (the previous stop torque is repeated): the flag marks
        // the stop, not the cycles that computed its torque.
        if self.wrench_stop {
            record_flags |= CycleRecord::FLAG_WRENCH_STOP;
        }
        if self.in_fault_hold() {
            flags |= TorqueCommand::FLAG_FAULT_HOLD;
            record_flags |= CycleRecord::FLAG_FAULT_HOLD;
        }
        if self.refused_this_cycle {
            record_flags |= CycleRecord::FLAG_STATE_REFUSED;
        }
        if timing.missed_deadlines > 0 {
            record_flags |= CycleRecord::FLAG_DEADLINE_MISS;
        }

        // 4. The command.
        let step = (tau - self.last_tau).amax();
        self.last_torque_step = if self.cycle == 0 { 0.0 } else { step };
        self.last_tau = tau;
        self.command = TorqueCommand {
            protocol: PROTOCOL_VERSION,
            dof: N as u32,
            seq: self.cycle,
            t_ns: timing.t_ns,
            state_seq: self.last.seq,
            mode: diagnostics.mode as u8,
            _reserved: [0; 3],
            flags,
            tau: to_wire_array(tau.as_slice()),
        };

        // 5. The record.
        self.fill_record(
            &q,
            &reference,
            &goal,
            &tau_controller,
            &tau,
            diagnostics,
            timing,
            record_flags,
        );
        self.cycle += 1;
        Some(&self.command)
    }

    fn fill_record(
        &mut self,
        q: &JVec<N>,
        reference: &Reference<N>,
        goal: &Reference<N>,
        tau_controller: &JVec<N>,
        tau: &JVec<N>,
        diagnostics: ControlDiagnostics,
        timing: CycleTiming,
        flags: u32,
    ) {
        let r = &mut self.record;
        r.cycle = self.cycle;
        r.t_ns = timing.t_ns;
        r.dof = N as u8;
        r.set_measured(&self.last);
        r.set_reference(reference);
        r.set_goal(goal);
        r.tau_controller = to_wire_array(tau_controller.as_slice());
        r.tau_command = to_wire_array(tau.as_slice());
        if self.record_poses {
            let desired = match reference {
                Reference::Joint(j) => Some(self.model.fk(&j.q)),
                Reference::Task(_) => None,
            };
            r.set_ee_poses(&self.model.fk(q), desired.as_ref());
        }
        self.contact_margin = self
            .margin_slots
            .get(self.active)
            .copied()
            .flatten()
            .map_or(f64::NAN, |k| diagnostics.extra[k]);
        r.diagnostics = diagnostics;
        r.controller = self.active as u8;
        r.trajectory_id = self.motion.trajectory_id();
        r.trajectory_progress = self.motion.progress().fraction;
        r.trajectory_state = Some(self.motion.progress().state);
        r.abort_reason = self.motion.progress().abort_reason;
        r.wake_latency_ns = timing.wake_latency_ns.min(u32::MAX as u64) as u32;
        r.compute_ns = 0;
        r.deadline_misses = timing.missed_deadlines.min(u32::MAX as u64) as u32;
        r.flags = flags;
        r.obstacles_applied = self.obstacles_applied;
        r.obstacles = self.obstacles;
    }

    /// Write the loop's part of the status (timing percentiles are the status thread's).
    pub fn fill_status(&self, s: &mut Status) {
        s.protocol = PROTOCOL_VERSION;
        s.dof = N as u32;
        s.state = if self.stopping {
            DaemonState::Stopping
        } else if !self.have_plant {
            DaemonState::WaitingForPlant
        } else if self.in_fault_hold() {
            DaemonState::FaultHold
        } else {
            DaemonState::Running
        } as u8;
        s.mode = self.mode as u8;
        s.controller_index = self.active as u8;
        s.rt_active = self.rt_active as u8;
        s.faults = self.faults.0;
        s.controller = self
            .controller_names
            .get(self.active)
            .copied()
            .unwrap_or([0; STATUS_CONTROLLER_NAME]);
        s.contact_margin = self.contact_margin;
        s.warnings = if self.contact_margin < 1.0 {
            StatusWarnings::CONTACT_MARGIN
        } else {
            0
        };
        s.obstacles = self.obstacles.len() as u32;
        s.robot = to_wire_name_static(self.model.name());
        s.cycles = self.cycle;
        s.t_ns = self.t_ns;
        s.last_state_cycle = self.last_state_cycle;
        s.plant_lost_cycle = self.plant_lost_cycle;
        s.reanchors = self.reanchors;
        s.q = self.last.q;
        s.qd = self.last.qd;
        s.tau = self.command.tau;
        s.trajectory = self.motion.status_progress();
        let p = (
            s.timing.wake_latency_ns,
            s.timing.compute_ns,
            s.timing.cycle_ns,
        );
        s.timing = self.stats;
        (
            s.timing.wake_latency_ns,
            s.timing.compute_ns,
            s.timing.cycle_ns,
        ) = p;
    }
}

/// `to_wire_name` without a heap: names are short ASCII.
fn to_wire_name_static<const L: usize>(name: &str) -> [u8; L] {
    to_wire_name(name)
}
