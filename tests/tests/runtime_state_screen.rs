//! The loop refuses joint states it must not control on (issue 9 §2), in process: the real
//! `ControlLoop` (controllers from the default config, guard, command ring) against the
//! simulated plant (`SimPlant`, full model), stepped as in fast mode, with samples altered or
//! interleaved the way a second plant or a broken one would deliver them.
//!
//! The reference for "hold": the `hold` controller at rest at the last good state commands
//! gravity plus a little damping, so its torque stays within 1 N m of `g(q_last_good)`; the
//! defect commanded the torque limit (97.6 N m on joint 1) to "correct" a 0.5 rad jump.

use std::sync::Arc;

use armd_core::control::registry::build_table;
use armd_core::control::registry::ControllersConfig;
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::record::CycleRecord;
use armd_core::trajectory::AbortReason;
use armd_core::wire::{
    DaemonState, Fault, JointState, Status, TorqueCommand, TrajectoryProgress, TrajectoryState,
};
use armd_daemon::commands::{command_channel, LoopCommand, ServerEnds};
use armd_daemon::config::DaemonConfig;
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::state_screen::BadStateReason;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};
use armd_plant::{PlantConfig, SimPlant};

const PERIOD_NS: u64 = 1_000_000;

struct Rig {
    ctl: ControlLoop<6>,
    server: ServerEnds<6>,
    model: Arc<dyn RobotModel<6>>,
    cycle: u64,
}

impl Rig {
    fn new(initial: &str, controllers: &ControllersConfig) -> Rig {
        let model: Arc<dyn RobotModel<6>> = Arc::new(puma560());
        let table = build_table::<6>(controllers, "puma560").unwrap();
        let initial = table.index_of(initial).unwrap();
        let hold = table.index_of("hold").unwrap();
        let (server, ends) = command_channel::<6>(16);
        let ctl = ControlLoop::new(
            LoopSetup {
                model: model.clone(),
                controllers: table,
                initial_controller: initial,
                hold_controller: hold,
                guard: TorqueGuard::new(model.limits().tau_max, JVec::<6>::repeat(20_000.0), 1e-3),
                period: 1e-3,
                plant_lost_after: 5,
                record_poses: false,
                mode: armd_core::wire::TimingMode::Fast,
                rt_active: false,
            },
            Some(ends),
        );
        Rig {
            ctl,
            server,
            model,
            cycle: 0,
        }
    }

    /// One cycle on `sample` (None: nothing arrived); returns the command.
    fn step(&mut self, sample: Option<&JointState>) -> TorqueCommand {
        self.step_timed(sample, 0)
    }

    fn step_timed(&mut self, sample: Option<&JointState>, missed: u64) -> TorqueCommand {
        self.cycle += missed;
        let timing = CycleTiming {
            t_ns: self.cycle * PERIOD_NS,
            wake_latency_ns: 0,
            missed_deadlines: missed,
        };
        self.cycle += 1;
        let cmd = *self.ctl.cycle(sample, timing).expect("a command");
        self.server.collect_returns();
        cmd
    }

    /// One cycle with `plant`: its sample in, the command applied, one period integrated.
    fn step_plant(&mut self, plant: &mut SimPlant<6>) -> TorqueCommand {
        let s = plant.sample(false);
        let cmd = self.step(Some(&s));
        plant.accept(&cmd).unwrap();
        plant.advance();
        cmd
    }

    fn status(&self) -> Status {
        let mut s = Status::zeroed();
        self.ctl.fill_status(&mut s);
        s
    }

    /// Largest |tau - g(q)| of a command, N m.
    fn off_gravity(&self, cmd: &TorqueCommand, q: &[f64]) -> f64 {
        let g = self.model.gravity(&JVec::<6>::from_column_slice(&q[..6]));
        (0..6)
            .map(|i| (cmd.tau[i] - g[i]).abs())
            .fold(0.0, f64::max)
    }
}

fn pose() -> JVec<6> {
    JVec::<6>::from([0.3, 0.5, -2.6, 0.4, 0.7, -0.5])
}

fn plant_at(q0: JVec<6>, cfg: &PlantConfig) -> SimPlant<6> {
    SimPlant::new(Box::new(puma560()), q0, cfg)
}

fn bad_state(rig: &Rig) -> bool {
    rig.ctl.faults().contains(Fault::BadState)
}

#[test]
fn regression_second_plant_interleaved_states_raise_bad_state_and_hold_not_the_torque_limit() {
    let mut rig = Rig::new("hold", &ControllersConfig::default());
    let mut a = plant_at(pose(), &PlantConfig::default());
    let mut q_b = pose();
    q_b[0] += 0.5;
    let mut b = plant_at(q_b, &PlantConfig::default());
    for _ in 0..300 {
        rig.step_plant(&mut a);
    }
    assert!(rig.ctl.faults().is_empty());
    let q_good = rig.ctl.last_state().q;

    // The second plant starts publishing: its samples and the first plant's alternate, and
    // both receive the loop's commands (as when two plants share the services).
    let mut worst: f64 = 0.0;
    let mut raised_at = None;
    for k in 0..200 {
        let from_b = k % 2 == 0;
        let s = if from_b {
            b.sample(false)
        } else {
            a.sample(false)
        };
        let cmd = rig.step(Some(&s));
        for p in [&mut a, &mut b] {
            p.accept(&cmd).unwrap();
            p.advance();
        }
        if raised_at.is_none() && bad_state(&rig) {
            raised_at = Some(k);
        }
        worst = worst.max(rig.off_gravity(&cmd, &rig.ctl.last_state().q));
    }
    println!(
        "second plant: bad_state after {} interleaved samples; largest |tau - g(q)| {worst:.3} N m",
        raised_at.unwrap() + 1
    );
    // The first foreign sample is set aside; the next one of the followed plant proves two.
    assert_eq!(raised_at, Some(1));
    let s = rig.status();
    assert_eq!(s.state, DaemonState::FaultHold as u8);
    assert_eq!(s.timing.clamped_cycles, 0, "the guard had to clamp");
    assert!(worst < 1.0, "hold torque {worst} N m away from gravity");
    // Never controlled on the second plant's pose.
    assert!((rig.ctl.last_state().q[0] - q_good[0]).abs() < 1e-3);
    let rec = rig.ctl.record();
    assert_ne!(rec.flags & CycleRecord::FLAG_FAULT_HOLD, 0);
}

#[test]
fn regression_backwards_sequence_and_half_radian_jump_raise_bad_state_and_hold() {
    let mut rig = Rig::new("hold", &ControllersConfig::default());
    let mut plant = plant_at(pose(), &PlantConfig::default());
    for _ in 0..300 {
        rig.step_plant(&mut plant);
    }
    let before = rig.ctl.last_command().tau;

    // A sample whose sequence number goes backwards.
    let mut s = plant.sample(false);
    s.seq -= 10;
    let cmd = rig.step(Some(&s));
    assert!(bad_state(&rig));
    let rec = *rig.ctl.record();
    for flag in [
        CycleRecord::FLAG_STATE_REFUSED,
        CycleRecord::FLAG_STALE_STATE,
        CycleRecord::FLAG_FAULT_HOLD,
    ] {
        assert_ne!(rec.flags & flag, 0, "flags {:#x}", rec.flags);
    }
    // Held at the last good state: the torque computed there is sent again.
    assert_eq!(cmd.tau, before);
    assert_ne!(cmd.flags & TorqueCommand::FLAG_FAULT_HOLD, 0);
    plant.accept(&cmd).unwrap();
    plant.advance();
    let note = rig.ctl.take_bad_state_note().unwrap();
    assert!(
        matches!(note.reason, BadStateReason::Backwards { .. }),
        "{note:?}"
    );
    assert_eq!(
        note.reason.to_string(),
        format!(
            "the sample sequence went backwards (seq {} at plant time {} ns after seq {} at {} ns)",
            s.seq,
            s.t_ns,
            rig.ctl.last_state().seq,
            rig.ctl.last_state().t_ns
        )
    );
    for _ in 0..50 {
        rig.step_plant(&mut plant);
    }
    // Resume clears the fault; control goes on.
    assert!(rig.server.send(LoopCommand::Resume).is_ok());
    rig.step_plant(&mut plant);
    assert!(rig.ctl.faults().is_empty());
    assert_eq!(rig.status().state, DaemonState::Running as u8);
    for _ in 0..100 {
        rig.step_plant(&mut plant);
    }

    // A 0.5 rad jump of joint 1 in one period, sequence moving forward.
    let mut s = plant.sample(false);
    s.q[0] += 0.5;
    let q_last = rig.ctl.last_state().q;
    let cmd = rig.step(Some(&s));
    assert!(bad_state(&rig));
    let note = rig.ctl.take_bad_state_note().unwrap();
    let BadStateReason::Jump {
        joint,
        delta,
        bound,
        ..
    } = note.reason
    else {
        panic!("{note:?}")
    };
    assert_eq!(joint, 0);
    assert!((delta - 0.5).abs() < 1e-3, "{delta}");
    println!("0.5 rad jump refused: bound {bound:.4} rad at rest");
    // At rest, 1 ms since the last good sample plus 1 ms of slack: 4 * 3 rad/s * 2 ms + 1 mrad.
    assert!((bound - 0.025).abs() < 1e-3, "{bound}");
    plant.accept(&cmd).unwrap();
    plant.advance();
    let mut worst: f64 = rig.off_gravity(&cmd, &q_last);
    for _ in 0..200 {
        let cmd = rig.step_plant(&mut plant);
        worst = worst.max(rig.off_gravity(&cmd, &rig.ctl.last_state().q));
    }
    println!("after the refused jump: largest |tau - g(q)| {worst:.3} N m");
    assert!(worst < 1.0, "{worst} N m");
    assert_eq!(rig.status().timing.clamped_cycles, 0);
    assert_eq!(rig.status().state, DaemonState::FaultHold as u8);
}

#[test]
fn a_restarted_plant_is_adopted_after_plant_lost_without_bad_state() {
    let mut rig = Rig::new("hold", &ControllersConfig::default());
    let mut a = plant_at(pose(), &PlantConfig::default());
    for _ in 0..300 {
        rig.step_plant(&mut a);
    }
    // The plant dies; nothing arrives; plant_lost.
    for _ in 0..10 {
        rig.step(None);
    }
    assert!(rig.ctl.faults().contains(Fault::PlantLost));
    // A new plant process at the last position: another session, sequence from 0.
    let q = JVec::<6>::from_column_slice(&rig.ctl.last_state().q[..6]);
    let mut b = plant_at(q, &PlantConfig::default());
    assert_ne!(a.session(), b.session());
    for _ in 0..300 {
        rig.step_plant(&mut b);
    }
    let s = rig.status();
    assert!(rig.ctl.faults().is_empty(), "{:?}", rig.ctl.faults());
    assert_eq!(s.reanchors, 1);
    assert_eq!(s.state, DaemonState::Running as u8);
}

#[test]
fn a_fast_move_with_sensor_noise_raises_no_bad_state() {
    // Joint controller, seeded sensor noise as in the process tests (1e-5 rad, 1e-3 rad/s),
    // a move of 1.2 rad on joint 1 (0.6 rad on joints 2 and 3) in 0.8 s and back: peak
    // 2.8 rad/s, near the rated 3 rad/s.
    let mut cfg = PlantConfig::default();
    cfg.faults.noise_q = 1e-5;
    cfg.faults.noise_qd = 1e-3;
    cfg.faults.noise_seed = 42;
    let mut rig = Rig::new("joint", &ControllersConfig::default());
    let q0 = pose();
    let mut plant = plant_at(q0, &cfg);
    let q1 = q0 + JVec::<6>::from([1.2, -0.6, 0.6, 0.0, 0.0, 0.0]);
    let traj =
        armd_core::trajectory::Trajectory::from_joint_points(3, &[(0.0, q0), (0.8, q1), (1.6, q0)])
            .unwrap();
    for k in 0..2500 {
        if k == 100 {
            assert!(rig
                .server
                .send(LoopCommand::Execute(Box::new(traj.clone())))
                .is_ok());
        }
        rig.step_plant(&mut plant);
    }
    let s = rig.status();
    assert!(rig.ctl.faults().is_empty(), "{:?}", rig.ctl.faults());
    assert_eq!(s.trajectory.state, TrajectoryState::Succeeded as u8);
}

#[test]
fn deadline_misses_are_counted_per_missed_deadline_in_status_and_records() {
    // One meaning everywhere: control periods in which no cycle started. A cycle after an
    // overrun of 3 periods and one after an overrun of 1: 4 deadline misses, 2 flagged cycles.
    let mut rig = Rig::new("hold", &ControllersConfig::default());
    let mut plant = plant_at(pose(), &PlantConfig::default());
    let mut records = Vec::new();
    for k in 0..100u64 {
        let missed = match k {
            40 => 3,
            70 => 1,
            _ => 0,
        };
        let s = plant.sample(false);
        let cmd = rig.step_timed(Some(&s), missed);
        plant.accept(&cmd).unwrap();
        plant.advance();
        records.push(*rig.ctl.record());
    }
    let sum: u64 = records.iter().map(|r| u64::from(r.deadline_misses)).sum();
    let flagged = records
        .iter()
        .filter(|r| r.flags & CycleRecord::FLAG_DEADLINE_MISS != 0)
        .count();
    assert_eq!(rig.status().timing.deadline_misses, 4);
    assert_eq!(sum, 4);
    assert_eq!(flagged, 2);
    // The loop time skips the missed periods: the gap before each record is (1 + its misses)
    // periods.
    for w in records.windows(2) {
        let gap = (w[1].t_ns - w[0].t_ns) / PERIOD_NS;
        assert_eq!(gap, 1 + u64::from(w[1].deadline_misses));
    }
}

#[test]
fn regression_hold_default_controller_finishes_a_0_3_rad_move_on_the_tracking_controller() {
    // The default configuration: `hold` active, `[controllers] tracking = "joint"`.
    let cfg = DaemonConfig::default();
    assert_eq!(cfg.controller, "hold");
    let (progress, records) = move_0_3_rad(&cfg.controllers);
    let hold = 0u8;
    let joint = 1u8;
    assert_eq!(progress.state, TrajectoryState::Succeeded as u8);
    // Switched to joint at the start and back to hold at the end, each time with the reset
    // flag (what replay --verify needs).
    let switches: Vec<(u64, u8, bool)> = records
        .windows(2)
        .filter(|w| w[0].controller != w[1].controller)
        .map(|w| {
            (
                w[1].cycle,
                w[1].controller,
                w[1].flags & CycleRecord::FLAG_CONTROLLER_RESET != 0,
            )
        })
        .collect();
    assert_eq!(switches.len(), 2, "{switches:?}");
    assert_eq!((switches[0].1, switches[0].2), (joint, true));
    assert_eq!((switches[1].1, switches[1].2), (hold, true));
    // The trajectory starts in the cycle of the first switch.
    let start = switches[0].0 as usize;
    assert_ne!(
        records[start].trajectory_id,
        records[start - 1].trajectory_id
    );
    let step = |k: usize| {
        (0..6)
            .map(|i| (records[k].tau_command[i] - records[k - 1].tau_command[i]).abs())
            .fold(0.0, f64::max)
    };
    let (step_on, step_off) = (step(start), step(switches[1].0 as usize));
    println!(
        "0.3 rad move under hold: joint from cycle {} to {}, torque step {step_on:.2} N m on, {step_off:.2} N m off",
        switches[0].0, switches[1].0
    );
    // No rate limiting at either switch (the guard allows 20 N m per cycle).
    assert!(records
        .iter()
        .all(|r| r.flags & CycleRecord::FLAG_TORQUE_RATE_LIMITED == 0));
}

#[test]
fn with_the_tracking_switch_off_hold_leaves_the_0_3_rad_move_short_of_its_goal() {
    // The observation, kept as the reference the switch is measured against.
    let controllers = ControllersConfig {
        tracking: String::new(),
        ..Default::default()
    };
    let (progress, records) = move_0_3_rad(&controllers);
    let last = records.last().unwrap();
    println!(
        "hold alone: joint 1 left {:.4} rad from the goal",
        (last.q[0] - (JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE)[0] + 0.3)).abs()
    );
    assert_eq!(progress.state, TrajectoryState::Aborted as u8);
    assert_eq!(
        AbortReason::from_u8(progress.abort_reason),
        AbortReason::GoalTolerance
    );
    assert!(records.iter().all(|r| r.controller == 0));
}

/// A 0.3 rad move of joint 1 from the default PUMA 560 pose in 2 s under the `hold`
/// controller; returns the trajectory's final progress and every cycle record.
fn move_0_3_rad(controllers: &ControllersConfig) -> (TrajectoryProgress, Vec<CycleRecord>) {
    let mut rig = Rig::new("hold", controllers);
    let q0 = JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE);
    let mut plant = plant_at(q0, &PlantConfig::default());
    let mut q1 = q0;
    q1[0] += 0.3;
    let traj =
        armd_core::trajectory::Trajectory::from_joint_points(11, &[(0.0, q0), (2.0, q1)]).unwrap();
    let mut records = Vec::new();
    for k in 0..6000 {
        if k == 200 {
            assert!(rig
                .server
                .send(LoopCommand::Execute(Box::new(traj.clone())))
                .is_ok());
        }
        rig.step_plant(&mut plant);
        records.push(*rig.ctl.record());
    }
    (rig.status().trajectory, records)
}
