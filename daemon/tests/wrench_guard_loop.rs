//! The wrench guard in the loop (issue 12 §2): a measured wrench above `[guard] wrench_max`
//! puts the loop into the compliant stop (gravity compensation and damping, no stiffness),
//! raises `wrench_limit`, aborts the trajectory and marks the cycle records; `resume` releases
//! it only once the wrench is back under the release level, holding at the measured position
//! with the active controller reset there.
//!
//! Drives `ControlLoop::cycle` directly (no IPC, no clock), with the real command rings.

use std::sync::Arc;

use armd_core::control::registry::build_table;
use armd_core::control::registry::ControllersConfig;
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::record::CycleRecord;
use armd_core::trajectory::Trajectory;
use armd_core::wire::{
    AbortReason, DaemonState, Fault, Faults, JointState, Status, TrajectoryState,
};
use armd_daemon::commands::{command_channel, LoopCommand, ServerEnds};
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::wrench_guard::WrenchGuard;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};

const DAMPING: [f64; 6] = [40.0, 60.0, 40.0, 4.0, 4.0, 4.0];

fn q0() -> JVec<6> {
    JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE)
}

fn rig() -> (ControlLoop<6>, ServerEnds<6>) {
    let model: Arc<dyn RobotModel<6>> = Arc::new(puma560());
    let controllers = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
    let joint = controllers.index_of("joint").unwrap();
    let hold = controllers.index_of("hold").unwrap();
    let (server, ends) = command_channel::<6>(16);
    let guard = TorqueGuard::new(model.limits().tau_max, JVec::<6>::repeat(20_000.0), 1e-3)
        .with_wrench_guard(Some(WrenchGuard {
            force_max: 40.0,
            moment_max: 5.0,
            damping: JVec::<6>::from(DAMPING),
        }));
    let setup = LoopSetup {
        model: model.clone(),
        controllers,
        initial_controller: joint,
        hold_controller: hold,
        guard,
        period: 1e-3,
        plant_lost_after: 3,
        record_poses: false,
        mode: armd_core::wire::TimingMode::Fast,
        rt_active: false,
    };
    (ControlLoop::new(setup, Some(ends)), server)
}

/// A state at `q` moving with `qd`, the sensor measuring force `fz` (N, base z).
fn state(seq: u64, q: &JVec<6>, qd: &JVec<6>, fz: f64) -> JointState {
    let mut s = JointState::zeroed(6);
    s.seq = seq;
    s.q[..6].copy_from_slice(q.as_slice());
    s.qd[..6].copy_from_slice(qd.as_slice());
    s.wrench[2] = fz;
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

fn trajectory(id: u64) -> Box<Trajectory<6>> {
    let mut q1 = q0();
    q1[0] += 0.2;
    Box::new(Trajectory::from_joint_points(id, &[(0.0, q0()), (1.0, q1)]).unwrap())
}

fn tau(ctl: &ControlLoop<6>) -> JVec<6> {
    JVec::<6>::from_column_slice(&ctl.last_command().tau[..6])
}

#[test]
fn over_the_limit_the_loop_stops_compliantly_and_resume_releases_it_under_the_limit() {
    let model = puma560();
    let (mut ctl, mut server) = rig();
    let q = q0();
    let zero = JVec::<6>::zeros();
    let mut k = 0u64;
    let mut step = |ctl: &mut ControlLoop<6>, q: &JVec<6>, qd: &JVec<6>, fz: f64| {
        ctl.cycle(Some(&state(k + 1, q, qd, fz)), timing(k));
        k += 1;
    };
    step(&mut ctl, &q, &zero, 0.0);
    assert!(server.send(LoopCommand::Execute(trajectory(3))).is_ok());
    step(&mut ctl, &q, &zero, -20.0);
    assert_eq!(
        status(&ctl).trajectory.state,
        TrajectoryState::Executing as u8
    );
    // 40 N exactly is within the limit.
    step(&mut ctl, &q, &zero, -40.0);
    assert!(!ctl.in_wrench_stop());
    assert_eq!(ctl.record().flags & CycleRecord::FLAG_WRENCH_STOP, 0);

    // Over it: the compliant stop from this very cycle.
    let qd = JVec::<6>::from([0.0, -0.1, 0.05, 0.0, 0.2, 0.0]);
    let q1 = q + JVec::<6>::from([0.0, -1e-4, 5e-5, 0.0, 2e-4, 0.0]);
    step(&mut ctl, &q1, &qd, -41.0);
    let s = status(&ctl);
    assert!(Faults(s.faults).contains(Fault::WrenchLimit));
    assert_eq!(Faults(s.faults).names().last(), Some("wrench_limit"));
    assert_eq!(s.state, DaemonState::FaultHold as u8);
    assert_eq!(s.trajectory.id, 3);
    assert_eq!(s.trajectory.state, TrajectoryState::Aborted as u8);
    assert_eq!(s.trajectory.abort_reason, AbortReason::Fault as u8);
    let r = ctl.record();
    assert_ne!(r.flags & CycleRecord::FLAG_WRENCH_STOP, 0);
    assert_ne!(r.flags & CycleRecord::FLAG_FAULT_HOLD, 0);
    // The torque is gravity compensation and damping, no stiffness (not a hold at a position).
    let expected = model.gravity(&q1) - JVec::<6>::from(DAMPING).component_mul(&qd);
    assert!((tau(&ctl) - expected).amax() < 1e-9, "{}", tau(&ctl));
    assert!((JVec::<6>::from_column_slice(&r.tau_controller[..6]) - expected).amax() < 1e-9);
    // Displaced further at rest, it does not pull back: exactly gravity there.
    let q2 = q1 + JVec::<6>::from([0.0, -1e-4, 5e-5, 0.0, 2e-4, 0.0]);
    step(&mut ctl, &q2, &zero, -45.0);
    assert!((tau(&ctl) - model.gravity(&q2)).amax() < 1e-9);

    // A trajectory is refused in the stop.
    assert!(server.send(LoopCommand::Execute(trajectory(4))).is_ok());
    step(&mut ctl, &q2, &zero, -45.0);
    let s = status(&ctl);
    assert_eq!(
        (s.trajectory.id, s.trajectory.state),
        (4, TrajectoryState::Aborted as u8)
    );

    // Resume with the wrench under the limit but above the release level (80 %): refused.
    assert!(server.send(LoopCommand::Resume).is_ok());
    step(&mut ctl, &q2, &zero, -35.0);
    assert!(ctl.in_wrench_stop());
    assert!(Faults(status(&ctl).faults).contains(Fault::WrenchLimit));
    assert!((tau(&ctl) - model.gravity(&q2)).amax() < 1e-9);
    // Under the release level the stop stays until a resume: no automatic release.
    for _ in 0..3 {
        step(&mut ctl, &q2, &zero, -5.0);
        assert!(ctl.in_wrench_stop());
    }
    // Resume now releases it: held at the measured position by the active controller,
    // reset there; the fault is cleared.
    assert!(server.send(LoopCommand::Resume).is_ok());
    step(&mut ctl, &q2, &zero, -5.0);
    let s = status(&ctl);
    assert!(!ctl.in_wrench_stop());
    assert!(!Faults(s.faults).contains(Fault::WrenchLimit));
    assert_eq!(s.state, DaemonState::Running as u8);
    let r = ctl.record();
    assert_eq!(r.flags & CycleRecord::FLAG_WRENCH_STOP, 0);
    assert_ne!(r.flags & CycleRecord::FLAG_CONTROLLER_RESET, 0);
    for j in 0..6 {
        assert!((r.q_des[j] - q2[j]).abs() < 1e-12, "joint {j}");
    }
    // And it trips again on the next excess.
    step(&mut ctl, &q2, &zero, -60.0);
    assert!(ctl.in_wrench_stop());
    assert!(server.collect_returns() >= 2);
}

#[test]
fn a_non_finite_wrench_is_refused_as_bad_state_before_the_guard_sees_it() {
    // The state screen refuses a sample with a non-finite wrench (`JointState::validate`):
    // the loop holds on the last good state (fault hold) and the wrench guard is not asked.
    // (The guard itself trips on NaN: `wrench_guard::tests`.)
    let (mut ctl, _server) = rig();
    let q = q0();
    let zero = JVec::<6>::zeros();
    ctl.cycle(Some(&state(1, &q, &zero, 0.0)), timing(0));
    let mut s = state(2, &q, &zero, 0.0);
    s.wrench[4] = f64::NAN;
    ctl.cycle(Some(&s), timing(1));
    let st = status(&ctl);
    assert_eq!(st.state, DaemonState::FaultHold as u8);
    assert!(Faults(st.faults).contains(Fault::BadState));
    assert!(!Faults(st.faults).contains(Fault::WrenchLimit));
}

#[test]
fn regression_stale_cycles_inside_the_stop_are_flagged_as_stop_cycles() {
    // The flag was set only on cycles that computed the stop torque: every stale cycle in the
    // stop looked like a release in the record, and the recorder evented a release and a new
    // stop for each (seen live: dozens of `wrench_limit` events in one stop).
    let (mut ctl, _server) = rig();
    let q = q0();
    let zero = JVec::<6>::zeros();
    ctl.cycle(Some(&state(1, &q, &zero, 0.0)), timing(0));
    ctl.cycle(Some(&state(2, &q, &zero, -50.0)), timing(1));
    assert!(ctl.in_wrench_stop());
    let stop_tau = tau(&ctl);
    ctl.cycle(None, timing(2));
    let r = ctl.record();
    assert_ne!(r.flags & CycleRecord::FLAG_STALE_STATE, 0);
    assert_ne!(r.flags & CycleRecord::FLAG_WRENCH_STOP, 0);
    // The stale cycle repeats the stop torque.
    assert_eq!(tau(&ctl), stop_tau);
}
