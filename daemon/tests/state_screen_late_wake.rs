//! A loop that wakes up late must judge the plant's motion over the time that really passed.
//!
//! Found by the 60-minute soak (docs/runtime.md, "Soak"): after the VM stalled the loop's CPU
//! for about 80 ms during a sleep, the state screen compared the moving plant's newest sample
//! with the last good one over the *scheduled* loop time (one period plus one period, 2 ms)
//! and refused it as `bad_state` ("joint 2 moved 0.0255 in 2.0 ms, more than the robot can
//! (0.0250)"), aborting the trajectory: 0.0255 rad was about 80 ms of that move. The screen
//! now measures from the cycle's actual wake-up (scheduled time plus wake-up latency).
//!
//! Drives `ControlLoop::cycle` directly (no IPC, no clock).

use std::sync::Arc;

use armd_core::control::registry::{build_table, ControllersConfig};
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::wire::{Fault, JointState};
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};

const MS: u64 = 1_000_000;

fn q0() -> JVec<6> {
    JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE)
}

fn rig() -> ControlLoop<6> {
    let model: Arc<dyn RobotModel<6>> = Arc::new(puma560());
    let controllers = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
    let hold = controllers.index_of("hold").unwrap();
    let setup = LoopSetup {
        model: model.clone(),
        controllers,
        initial_controller: hold,
        hold_controller: hold,
        guard: TorqueGuard::new(model.limits().tau_max, JVec::<6>::repeat(20_000.0), 1e-3),
        period: 1e-3,
        plant_lost_after: 20,
        record_poses: false,
        mode: armd_core::wire::TimingMode::Realtime,
        rt_active: false,
    };
    ControlLoop::new(setup, None)
}

/// The plant's sample `seq` at plant time `t_ns`, joint 1 moving at `speed` rad/s from q0.
fn moving(seq: u64, t_ns: u64, speed: f64) -> JointState {
    let mut s = JointState::zeroed(6);
    s.seq = seq;
    s.t_ns = t_ns;
    s.q[..6].copy_from_slice(q0().as_slice());
    s.q[0] += speed * t_ns as f64 * 1e-9;
    s.qd[0] = speed;
    s
}

fn on_time(t_ns: u64) -> CycleTiming {
    CycleTiming {
        t_ns,
        ..Default::default()
    }
}

/// The fault the screen raises, after the third cycle woke `late_ns` after its deadline and
/// found the plant's newest sample, `late_ns` further on.
fn third_cycle_woke_late_by(late_ns: u64) -> bool {
    let speed = 0.31; // rad/s, the soak's looping move at its fastest
    let mut ctl = rig();
    ctl.cycle(Some(&moving(1, 0, speed)), on_time(0));
    ctl.cycle(Some(&moving(2, MS, speed)), on_time(MS));
    // Scheduled at 2 ms, woken `late_ns` later: the free-running plant went on meanwhile.
    let timing = CycleTiming {
        t_ns: 2 * MS,
        wake_latency_ns: late_ns,
        missed_deadlines: 0,
    };
    ctl.cycle(
        Some(&moving(3 + late_ns / MS, 2 * MS + late_ns, speed)),
        timing,
    );
    ctl.faults().contains(Fault::BadState)
}

#[test]
fn regression_a_late_wake_up_refused_a_moving_plant_as_bad_state() {
    // 100 ms late: joint 1 moved 0.0313 rad since the last good sample (0.31 rad/s for
    // 101 ms), more than the 0.025 rad the PUMA's 3 rad/s allow over the scheduled 2 ms.
    assert!(!third_cycle_woke_late_by(100 * MS));
    // Waking on time, the same sample spacing is fine too.
    assert!(!third_cycle_woke_late_by(0));
}

#[test]
fn a_jump_is_still_refused_when_the_loop_wakes_on_time() {
    // The screen still works: 0.05 rad in one period, claimed at 0.31 rad/s, is refused.
    let mut ctl = rig();
    ctl.cycle(Some(&moving(1, 0, 0.31)), on_time(0));
    let mut jump = moving(2, MS, 0.31);
    jump.q[0] += 0.05;
    ctl.cycle(Some(&jump), on_time(MS));
    assert!(ctl.faults().contains(Fault::BadState));
}
