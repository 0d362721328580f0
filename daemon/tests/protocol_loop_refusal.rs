//! A trajectory the loop refuses after the control server accepted it (a fault raised between
//! acceptance and the cycle that takes it) is reported, not dropped: the status shows that
//! trajectory aborted with the fault as its reason, so a client following it (`send --wait`)
//! stops waiting at once. Issue 9 §5: before, the loop gave the box back silently and
//! `send --wait` waited for its full timeout.
//!
//! Drives `ControlLoop::cycle` directly (no IPC, no clock), with the real command rings.

use std::sync::Arc;

use armd_core::control::registry::build_table;
use armd_core::control::registry::ControllersConfig;
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::trajectory::Trajectory;
use armd_core::wire::{
    AbortReason, DaemonState, Fault, Faults, JointState, Status, TrajectoryState,
};
use armd_daemon::commands::{command_channel, LoopCommand, ServerEnds};
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};

fn q0() -> JVec<6> {
    JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE)
}

fn rig() -> (ControlLoop<6>, ServerEnds<6>) {
    let model: Arc<dyn RobotModel<6>> = Arc::new(puma560());
    let controllers = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
    let joint = controllers.index_of("joint").unwrap();
    let hold = controllers.index_of("hold").unwrap();
    let (server, ends) = command_channel::<6>(16);
    let setup = LoopSetup {
        model: model.clone(),
        controllers,
        initial_controller: joint,
        hold_controller: hold,
        guard: TorqueGuard::new(model.limits().tau_max, JVec::<6>::repeat(20_000.0), 1e-3),
        period: 1e-3,
        plant_lost_after: 3,
        record_poses: false,
        mode: armd_core::wire::TimingMode::Fast,
        rt_active: false,
    };
    (ControlLoop::new(setup, Some(ends)), server)
}

fn state(seq: u64) -> JointState {
    let mut s = JointState::zeroed(6);
    s.seq = seq;
    s.q[..6].copy_from_slice(q0().as_slice());
    s
}

fn timing(cycle: u64) -> CycleTiming {
    CycleTiming {
        t_ns: cycle * 1_000_000,
        ..Default::default()
    }
}

fn status(ctl: &ControlLoop<6>) -> Status {
    let mut s = Status::zeroed();
    ctl.fill_status(&mut s);
    s
}

/// A 1 s move of joint 1 from the pose the loop holds.
fn trajectory(id: u64) -> Box<Trajectory<6>> {
    let mut q1 = q0();
    q1[0] += 0.2;
    Box::new(Trajectory::from_joint_points(id, &[(0.0, q0()), (1.0, q1)]).unwrap())
}

#[test]
fn regression_a_trajectory_taken_while_plant_lost_is_reported_aborted() {
    let (mut ctl, mut server) = rig();
    ctl.cycle(Some(&state(1)), timing(0));
    let mut k = 1;
    while !ctl.faults().contains(Fault::PlantLost) {
        ctl.cycle(None, timing(k));
        k += 1;
        assert!(k < 10, "plant_lost never raised");
    }
    // Accepted by the server just before the loss was seen, taken by the loop after it.
    assert!(server.send(LoopCommand::Execute(trajectory(7))).is_ok());
    ctl.cycle(None, timing(k));
    let s = status(&ctl);
    assert_eq!(s.state, DaemonState::FaultHold as u8);
    assert_eq!(s.trajectory.id, 7);
    assert_eq!(s.trajectory.state, TrajectoryState::Aborted as u8);
    assert_eq!(s.trajectory.abort_reason, AbortReason::PlantLost as u8);
    // It stays so on the following cycles, and its box came back to be freed by the server.
    ctl.cycle(None, timing(k + 1));
    let s = status(&ctl);
    assert_eq!(
        (s.trajectory.id, s.trajectory.state),
        (7, TrajectoryState::Aborted as u8)
    );
    assert_eq!(server.collect_returns(), 1);
    // The hold did not move: the desired position is still the measured pose.
    let cmd = ctl.record();
    for j in 0..6 {
        assert!(
            (cmd.q_des[j] - q0()[j]).abs() < 1e-12,
            "joint {j}: {}",
            cmd.q_des[j]
        );
    }
}

#[test]
fn regression_a_trajectory_taken_in_a_fault_hold_is_reported_aborted() {
    let (mut ctl, mut server) = rig();
    ctl.cycle(Some(&state(1)), timing(0));
    // A non-finite joint state raises bad_state, a fault that only `resume` clears.
    let mut bad = state(2);
    bad.q[1] = f64::NAN;
    ctl.cycle(Some(&bad), timing(1));
    assert!(Faults(status(&ctl).faults).contains(Fault::BadState));
    assert!(server.send(LoopCommand::Execute(trajectory(9))).is_ok());
    ctl.cycle(Some(&state(3)), timing(2));
    let s = status(&ctl);
    assert_eq!(s.trajectory.id, 9);
    assert_eq!(s.trajectory.state, TrajectoryState::Aborted as u8);
    assert_eq!(s.trajectory.abort_reason, AbortReason::Fault as u8);
    // After `resume` the loop takes trajectories again.
    assert!(server.send(LoopCommand::Resume).is_ok());
    ctl.cycle(Some(&state(4)), timing(3));
    assert!(server.send(LoopCommand::Execute(trajectory(10))).is_ok());
    ctl.cycle(Some(&state(5)), timing(4));
    let s = status(&ctl);
    assert_eq!(
        (s.trajectory.id, s.trajectory.state),
        (10, TrajectoryState::Executing as u8)
    );
}
