//! Issue 13 §1: a `SetObstacles` taken by the loop between two cycles. Drives
//! `ControlLoop::cycle` directly (no IPC, no clock) on `hyriso` with `hyriso-adaptive`, with
//! the real command ring: the set reaches the law before the step of the cycle that takes it
//! (its distance diagnostic is finite in that very cycle), the status counts it, the record
//! carries it and yields one `obstacles_set` event, and the re-simulation of the records
//! (`armctl replay --verify`'s) is bit-exact with the event applied at its cycle and differs
//! without it (so the event is what makes the replay right).

use std::sync::Arc;

use armd_core::control::registry::{build_table, ControllersConfig};
use armd_core::model::{hyriso, JVec, RobotModel};
use armd_core::record::resim::{RecordedLoop, RecordedSetup, Replayed, Resim};
use armd_core::record::{derived_events, obstacles_of_event, CycleRecord};
use armd_core::wire::{JointState, Obstacle, ObstacleSet, Status};
use armd_daemon::commands::{command_channel, LoopCommand};
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::{ControlLoop, CycleTiming, LoopSetup};

const Q0: [f64; 6] = [-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335];
/// `min_obstacle_distance_m`'s slot in the HyRiSo laws' diagnostics.
const DISTANCE_SLOT: usize = 8;

fn state(seq: u64) -> JointState {
    let mut s = JointState::zeroed(6);
    s.seq = seq;
    s.q[..6].copy_from_slice(&Q0);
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

/// Cycles `from..to` on a plant standing at q0, each record kept.
fn run(ctl: &mut ControlLoop<6>, records: &mut Vec<CycleRecord>, from: u64, to: u64) {
    for k in from..to {
        ctl.cycle(Some(&state(k + 1)), timing(k));
        records.push(*ctl.record());
    }
}

/// Re-runs `records` from the start on a table built from the defaults, applying `obstacles`
/// (cycle, set) before that cycle as `--verify` does; the first cycle that differs.
fn resim(records: &[CycleRecord], obstacles: Option<(u64, ObstacleSet)>) -> Option<u64> {
    let setup = RecordedSetup {
        robot: "hyriso".into(),
        cycle: RecordedLoop { period: 1e-3 },
        controllers: ControllersConfig::default(),
    };
    let names: Vec<String> = build_table::<6>(&setup.controllers, "hyriso")
        .unwrap()
        .names()
        .map(String::from)
        .collect();
    let mut r = Resim::<6>::new(&setup, &names).unwrap();
    let model = hyriso();
    for rec in records {
        if let Some((cycle, set)) = &obstacles {
            if *cycle == rec.cycle {
                r.set_obstacles(set);
            }
        }
        match r.cycle(&model, rec).unwrap() {
            Replayed::Agreed | Replayed::Stale => {}
            Replayed::Differs { .. } => return Some(rec.cycle),
        }
    }
    None
}

#[test]
fn a_set_of_obstacles_reaches_the_law_before_the_step_and_replays_from_its_event() {
    let model: Arc<dyn RobotModel<6>> = Arc::new(hyriso());
    let controllers = build_table::<6>(&ControllersConfig::default(), "hyriso").unwrap();
    let law = controllers.index_of("hyriso-adaptive").unwrap();
    let hold = controllers.index_of("hold").unwrap();
    let (server, ends) = command_channel::<6>(16);
    let mut ctl = ControlLoop::new(
        LoopSetup {
            model: model.clone(),
            controllers,
            initial_controller: law,
            hold_controller: hold,
            guard: TorqueGuard::new(model.limits().tau_max, JVec::<6>::repeat(1e6), 1e-3),
            period: 1e-3,
            plant_lost_after: 3,
            record_poses: true,
            mode: armd_core::wire::TimingMode::Fast,
            rt_active: false,
        },
        Some(ends),
    );
    let mut records = Vec::new();
    run(&mut ctl, &mut records, 0, 200);
    assert_eq!(status(&ctl).obstacles, 0);
    assert_eq!(ctl.record().obstacles_applied, 0);
    assert!(ctl.record().diagnostics.extra[DISTANCE_SLOT].is_nan());

    // The first obstacle near the body at q0 (so that the null-space term acts).
    let set = ObstacleSet::new(&[
        Obstacle::new(0.5, 0.2, 0.3, 0.01),
        Obstacle::new(-0.1, 0.45, 0.1, 0.02),
    ])
    .unwrap();
    assert!(server.commands.send(LoopCommand::SetObstacles(set)).is_ok());
    run(&mut ctl, &mut records, 200, 201);
    let taken = *ctl.record();
    assert_eq!(taken.cycle, 200);
    assert_eq!((taken.obstacles_applied, taken.obstacles), (1, set));
    assert_eq!(status(&ctl).obstacles, 2);
    let distance = taken.diagnostics.extra[DISTANCE_SLOT];
    assert!(distance.is_finite() && distance < 0.3, "{distance}");

    // One event, at that cycle, with the set.
    let names: Vec<String> = ["x"; 8].iter().map(|s| s.to_string()).collect();
    let events = derived_events(&records[199], &taken, &names);
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0].cycle, 200);
    let evented = obstacles_of_event(&events[0].detail).unwrap();
    assert_eq!(evented, set);
    run(&mut ctl, &mut records, 201, 400);

    // Replayed with the event at its cycle: bit-exact; without it: the cycle that took the
    // set differs (the obstacles changed the law's torque).
    assert_eq!(resim(&records, Some((200, evented))), None);
    assert_eq!(resim(&records, None), Some(200));
    // A cycle late is not enough either.
    assert_eq!(resim(&records, Some((201, evented))), Some(200));

    // Cleared: the count and the diagnostic go back.
    assert!(server
        .commands
        .send(LoopCommand::SetObstacles(ObstacleSet::empty()))
        .is_ok());
    run(&mut ctl, &mut records, 400, 401);
    assert_eq!(status(&ctl).obstacles, 0);
    assert_eq!(ctl.record().obstacles_applied, 2);
    assert!(ctl.record().diagnostics.extra[DISTANCE_SLOT].is_nan());
}
