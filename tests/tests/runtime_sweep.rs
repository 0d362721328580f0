//! Joint-space tracking through the real loop code (`ControlLoop`, command ring, guard)
//! against the simulated plant (`SimPlant`, full model with armature and friction), in
//! process and without IPC: a sweep of every PUMA 560 joint with the `joint` computed-torque
//! controller (Tan, Xi & Wang 2004 gains). Reports the RMS tracking error.

use std::sync::Arc;

use armd_core::control::registry::build_table;
use armd_core::control::registry::ControllersConfig;
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::trajectory::Trajectory;
use armd_daemon::commands::{command_channel, LoopCommand};
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};
use armd_plant::{PlantConfig, SimPlant};

#[test]
fn joint_sweep_is_tracked_by_the_joint_controller() {
    let model = puma560();
    let q0 = JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE);
    let mut plant = SimPlant::new(Box::new(model.clone()), q0, &PlantConfig::default());
    let model: Arc<dyn RobotModel<6>> = Arc::new(model);
    let controllers = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
    let joint = controllers.index_of("joint").unwrap();
    let hold = controllers.index_of("hold").unwrap();
    let (mut server, ends) = command_channel::<6>(8);
    let mut ctl = ControlLoop::new(
        LoopSetup {
            model: model.clone(),
            controllers,
            initial_controller: joint,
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
    // +-0.4 rad on every joint and back, 1.5 s per leg, rest to rest.
    let d = JVec::<6>::repeat(0.4);
    let points = [(0.0, q0), (1.5, q0 + d), (3.0, q0 - d), (4.5, q0)];
    let traj = Trajectory::from_joint_points(7, &points).unwrap();

    let mut sq = 0.0;
    let mut n = 0usize;
    let mut worst: f64 = 0.0;
    let mut executing_seen = false;
    for k in 0..5500u64 {
        if k == 100 {
            assert!(server
                .send(LoopCommand::Execute(Box::new(traj.clone())))
                .is_ok());
        }
        let state = plant.sample(false);
        let timing = CycleTiming {
            t_ns: k * 1_000_000,
            wake_latency_ns: 0,
            missed_deadlines: 0,
        };
        let cmd = *ctl
            .cycle(Some(&state), timing)
            .expect("a command every cycle");
        let rec = *ctl.record();
        if rec.trajectory_id == 7 && rec.trajectory_progress > 0.0 && rec.trajectory_progress < 1.0
        {
            executing_seen = true;
            for i in 0..6 {
                let e = rec.q_des[i] - rec.q[i];
                sq += e * e;
                worst = worst.max(e.abs());
            }
            n += 6;
        }
        plant.accept(&cmd).unwrap();
        plant.advance();
        server.collect_returns();
    }
    assert!(executing_seen);
    let rms = (sq / n as f64).sqrt();
    println!(
        "joint sweep (+-0.4 rad, 4.5 s): RMS tracking error {rms:.3e} rad, worst {worst:.3e} rad"
    );
    let mut s = armd_core::wire::Status::zeroed();
    ctl.fill_status(&mut s);
    assert_eq!(
        s.trajectory.state,
        armd_core::wire::TrajectoryState::Succeeded as u8
    );
    let end = JVec::<6>::from_column_slice(&plant.state().q.as_slice()[..6]);
    let end_error = (end - q0).amax();
    println!("final error at the goal: {end_error:.3e} rad");
    // Bounds: the controller's model is the plant's, except that friction is compensated at
    // the desired velocity (JointComputedTorque's documented choice), so the residual is the
    // friction mismatch filtered by Kp = 2400 / 1100 s^-2.
    assert!(rms < 1e-4, "RMS tracking error {rms:.3e} rad");
    assert!(end_error < 1e-3, "goal error {end_error:.3e} rad");
    assert_eq!(
        s.timing.clamped_cycles, 0,
        "torques clamped during the sweep"
    );
    // A fast sweep is no reason to refuse a state (the jump bound of state_screen).
    assert!(ctl.faults().is_empty(), "{:?}", ctl.faults());
}
