//! Zero allocations per cycle in steady state, proven with a counting global allocator.
//!
//! The real loop (`runner::run_loop`, iceoryx2 ports, controller, guard, status seqlock,
//! histograms, recorder ring) runs in this process against an in-process plant thread (the
//! real `armd_plant::run::run` over iceoryx2). The allocator counts only on the loop thread,
//! and only after the observer marks the steady state (cycle 500 onwards). The test installs
//! the daemon's own allocator (`loop_pool`), so it counts what would reach the system
//! allocator in armd: iceoryx2 0.10 allocates one small `Rc` per published sample, which the
//! loop pool serves without a system call; those are reported separately.
//!
//! The same on elbow2 under T_d with every backstepping law (Soltanpour & Shafiei 2009) and a
//! planar task trajectory, and on ddarm with `compliance` (Kazerooni 1990) pressing on the
//! plant's stiff wall (the force path of the law and its online bound in every cycle), and
//! on hyriso with both HyRiSo laws (issue 13), their obstacle and joint-limit subtasks active
//! and run-time obstacles set and cleared through the command ring (`SetObstacles`).
//!
//! A second part drives `ControlLoop::cycle` directly (no IPC) through the paths that only
//! bad input reaches: refused states of every kind (`bad_state`), the fault hold, Resume, the
//! automatic switch to the tracking controller and back, and the wrench guard's compliant stop
//! (entered, a refused Resume, released); only the `cycle` calls count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use armd_core::control::registry::build_table;
use armd_core::control::registry::ControllersConfig;
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::record::CycleRecord;
use armd_daemon::commands::{command_channel, LoopCommand};
use armd_daemon::config::LoopMode;
use armd_daemon::control_loop::guard::TorqueGuard;
use armd_daemon::control_loop::loop_pool;
use armd_daemon::control_loop::runner::{run_loop, CycleObserver, RunnerSetup};
use armd_daemon::control_loop::wrench_guard::WrenchGuard;
use armd_daemon::control_loop::LoopSetup;
use armd_daemon::shared::Shared;
use armd_plant::{PlantConfig, SimPlant};

struct Counting;

static STEADY_ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
    static REENTRANT: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if COUNT_HERE.with(|c| c.get()) {
        let n = STEADY_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // Show where the first few come from (the backtrace itself allocates: guarded).
        if n < 3
            && std::env::var_os("ARMD_ALLOC_BACKTRACE").is_some()
            && !REENTRANT.with(|r| r.replace(true))
        {
            eprintln!(
                "allocation {n} on the loop thread:\n{}",
                std::backtrace::Backtrace::force_capture()
            );
            REENTRANT.with(|r| r.set(false));
        }
    }
}

/// The daemon's allocator (loop pool, then system), counting what reaches the system.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if let Some(p) = loop_pool::try_alloc(layout) {
            return p;
        }
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if loop_pool::try_dealloc(ptr) {
            return;
        }
        note();
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { loop_pool::LoopPool.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Marks the loop thread's steady state and counts the cycles observed in it.
struct Steady {
    from: u64,
    cycles: Arc<AtomicU64>,
}

impl CycleObserver for Steady {
    fn after_cycle(&mut self, cycle: u64) {
        if cycle >= self.from {
            COUNT_HERE.with(|c| c.set(true));
            self.cycles.fetch_add(1, Ordering::Relaxed);
        }
    }
    fn loop_ended(&mut self) {
        COUNT_HERE.with(|c| c.set(false));
    }
}

/// (system allocations, steady-state cycles, pool allocations) on the loop thread: the PUMA
/// 560 starting on hold, a joint trajectory under hold (switched to joint and back), then
/// switches to joint and back.
fn run(mode: LoopMode, tag: &str, duration: f64) -> (u64, u64, u64) {
    let q0 = JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE);
    run_robot(
        LoopRun {
            mode,
            tag,
            duration,
            robot: "puma560",
            initial: "hold",
            tracking: Some("joint"),
            switches: &["joint", "hold"],
            joint_disturbance: None,
            wall: None,
            controllers: "",
            obstacles: None,
        },
        puma560(),
        q0,
        |_, q0| {
            let mut q1 = q0;
            q1[0] += 0.1;
            armd_core::trajectory::Trajectory::from_joint_points(
                1,
                &[(0.0, q0), (0.15, q1), (0.3, q0)],
            )
            .unwrap()
        },
    )
}

/// The same on elbow2 under T_d (issue 14 §4): starting on backstepping-task, a planar task
/// trajectory on it, then switches through every backstepping law (each one's first cycles,
/// its reset and its steady state counted) and back to backstepping-task.
fn run_elbow2_backstepping(mode: LoopMode, tag: &str, duration: f64) -> (u64, u64, u64) {
    let model = armd_core::model::elbow2();
    // The circle's start, end effector at (1, 1) m (the default pose is the stretched arm,
    // where the task laws' Jacobian is singular).
    let q0 = JVec::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
    run_robot(
        LoopRun {
            mode,
            tag,
            duration,
            robot: "elbow2",
            initial: "backstepping-task",
            tracking: None,
            switches: &[
                "backstepping-joint",
                "backstepping-task-jhat",
                "backstepping-sensorless",
                "backstepping-task",
            ],
            joint_disturbance: Some(vec![50.0, 10.0]),
            wall: None,
            controllers: "",
            obstacles: None,
        },
        model,
        q0,
        |model, q0| {
            let x = model.fk(&q0).translation.vector;
            let pts = vec![
                armd_core::trajectory::PlanarWaypoint::new(0.0, [x.x, x.y]),
                armd_core::trajectory::PlanarWaypoint::new(0.15, [x.x + 0.02, x.y - 0.02]),
                armd_core::trajectory::PlanarWaypoint::new(0.3, [x.x, x.y]),
            ];
            armd_core::trajectory::Validator::new(
                model,
                *model.limits(),
                armd_core::trajectory::ValidationConfig::default(),
            )
            .validate(1, &armd_core::trajectory::Waypoints::Planar(pts), &q0)
            .unwrap()
        },
    )
}

/// The same on ddarm (issue 15): `compliance` from the start, a planar trajectory from the
/// spec's approach pose (3 cm in front of the wall) to 0.5 mm beyond the wall, so that the
/// steady state is in contact (the measured force in the law, the wall in the plant), then
/// switches to `hold` and back.
fn run_ddarm_compliance(mode: LoopMode, tag: &str, duration: f64) -> (u64, u64, u64) {
    let model = armd_core::model::ddarm();
    let setup = armd_core::scenario::kazerooni1990_run::WallSetup::spec(0.0003);
    let q0 = setup.q0(&model);
    let wall_x = setup.wall_x;
    run_robot(
        LoopRun {
            mode,
            tag,
            duration,
            robot: "ddarm",
            initial: "compliance",
            tracking: None,
            switches: &["hold", "compliance"],
            joint_disturbance: None,
            wall: Some(armd_plant::config::WallConfig {
                point: [wall_x, 0.0, 0.0],
                normal: [-1.0, 0.0, 0.0],
                stiffness: setup.wall_stiffness,
                damping: setup.wall_damping,
            }),
            controllers: "",
            obstacles: None,
        },
        model,
        q0,
        move |model, q0| {
            let x = model.fk(&q0).translation.vector;
            let pts = vec![
                armd_core::trajectory::PlanarWaypoint::new(0.0, [x.x, x.y]),
                armd_core::trajectory::PlanarWaypoint::new(0.4, [wall_x + 5e-4, x.y]),
            ];
            armd_core::trajectory::Validator::new(
                model,
                *model.limits(),
                armd_core::trajectory::ValidationConfig::default(),
            )
            .validate(1, &armd_core::trajectory::Waypoints::Planar(pts), &q0)
            .unwrap()
        },
    )
}

/// What [`run_robot`] runs.
struct LoopRun<'a> {
    mode: LoopMode,
    tag: &'a str,
    duration: f64,
    robot: &'a str,
    /// The controller the loop starts on (and returns to after a trajectory, with `tracking`).
    initial: &'a str,
    /// The controller a trajectory switches to automatically (None: it runs on `initial`).
    tracking: Option<&'a str>,
    /// Controller switches sent through the command ring after the trajectory.
    switches: &'a [&'a str],
    /// Amplitudes of the plant's joint disturbance, N m.
    joint_disturbance: Option<Vec<f64>>,
    /// The plant's wall.
    wall: Option<armd_plant::config::WallConfig>,
    /// `[controllers]` as TOML ("" = the defaults).
    controllers: &'a str,
    /// Obstacles sent (`SetObstacles`) after each switch to a controller with an obstacle
    /// subtask, alternating with a clear.
    obstacles: Option<armd_core::wire::ObstacleSet>,
}

/// The same on hyriso (issue 13): from the spec's bent q0 on hold, a joint trajectory on
/// `joint`, then both HyRiSo laws with an obstacle near the body and the joint-limit subtask
/// (so ψ_s, its three kinematic passes and the status run in every counted cycle), and back.
fn run_hyriso(mode: LoopMode, tag: &str, duration: f64) -> (u64, u64, u64) {
    let q0 = JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
    run_robot(
        LoopRun {
            mode,
            tag,
            duration,
            robot: "hyriso",
            initial: "hold",
            tracking: Some("joint"),
            switches: &["hyriso-adaptive", "hyriso-robust", "hold"],
            joint_disturbance: None,
            wall: None,
            controllers:
                "[hyriso.subtasks]\nobstacles = [[0.5, 0.2, 0.3, 0.01]]\njoint_limits = true\n",
            // After each switch: two other obstacles (a SetObstacles through the ring, issue
            // 13), so that applying a set is counted too.
            obstacles: Some(
                armd_core::wire::ObstacleSet::new(&[
                    armd_core::wire::Obstacle::new(0.45, 0.25, 0.3, 0.01),
                    armd_core::wire::Obstacle::new(-0.1, 0.45, 0.1, 0.02),
                ])
                .unwrap(),
            ),
        },
        armd_core::model::hyriso(),
        q0,
        |_, q0| {
            let mut q1 = q0;
            q1[1] += 0.05;
            armd_core::trajectory::Trajectory::from_joint_points(
                1,
                &[(0.0, q0), (0.15, q1), (0.3, q0)],
            )
            .unwrap()
        },
    )
}

fn run_robot<const N: usize, M: RobotModel<N> + Clone + 'static>(
    r: LoopRun,
    model: M,
    q0: JVec<N>,
    trajectory: impl FnOnce(&M, JVec<N>) -> armd_core::trajectory::Trajectory<N>,
) -> (u64, u64, u64) {
    let pool_before = loop_pool::pool_allocations();
    let instance = format!("alloc-{}-{}", r.tag, std::process::id());
    let mut plant_cfg = PlantConfig {
        instance: instance.clone(),
        robot: r.robot.into(),
        ..PlantConfig::default()
    };
    plant_cfg.brake_after = 5.0;
    plant_cfg.faults.exit_after = Some(r.duration + 1.0);
    plant_cfg.environment.joint_disturbance =
        r.joint_disturbance
            .map(|amplitude| armd_plant::config::JointDisturbanceConfig {
                amplitude,
                omega: 1.0,
            });
    plant_cfg.environment.wall = r.wall;
    if r.robot == "hyriso" {
        // The default brake (200 N m s/rad held over a period) diverges the light distal
        // modes of hyriso once the loop has stopped (the `hold` gains' rule: kd T
        // λ_max(M⁻¹) < 2); hyriso's hold damping instead.
        plant_cfg.brake_damping = vec![0.014];
    }
    let plant_model: Box<dyn RobotModel<N>> = Box::new(model.clone());
    let plant = std::thread::spawn(move || {
        armd_plant::run::run(SimPlant::new(plant_model, q0, &plant_cfg), &plant_cfg)
    });
    std::thread::sleep(Duration::from_millis(100));

    let config: ControllersConfig = toml::from_str(r.controllers).unwrap();
    let controllers = build_table::<N>(&config, r.robot).unwrap();
    let initial = controllers.index_of(r.initial).unwrap();
    let hold = controllers.index_of("hold").unwrap();
    let tracking = r.tracking.map(|t| controllers.index_of(t).unwrap());
    let switches: Vec<usize> = r
        .switches
        .iter()
        .map(|c| controllers.index_of(c).unwrap())
        .collect();
    let shared_model: Arc<dyn RobotModel<N>> = Arc::new(model.clone());
    let shared = Arc::new(Shared::new());
    let (mut server, loop_ends) = command_channel::<N>(16);
    // A recorder ring that nobody drains: it fills, and the loop must keep dropping (and
    // counting) without allocating.
    let (producer, _consumer) = rtrb::RingBuffer::<CycleRecord>::new(256);
    let cycles = Arc::new(AtomicU64::new(0));
    let setup = RunnerSetup {
        loop_setup: LoopSetup {
            model: shared_model.clone(),
            controllers,
            initial_controller: initial,
            hold_controller: hold,
            guard: TorqueGuard::new(
                shared_model.limits().tau_max,
                armd_core::model::JVec::<N>::repeat(20_000.0),
                1e-3,
            ),
            period: 1e-3,
            plant_lost_after: 5,
            record_poses: true,
            mode: armd_core::wire::TimingMode::Realtime,
            rt_active: false,
        },
        commands: Some(loop_ends),
        recorder: Some(producer),
        shared: shared.clone(),
        instance,
        mode: r.mode,
        cpu: -1,
        priority: 10,
        mlockall: false,
        cpu_dma_latency_us: None,
        strict_rt: false,
        fast_sample_timeout: Duration::from_secs(2),
        // The ring is never drained: overflow must drop (and count) at once, not wait.
        fast_recorder_wait: Duration::ZERO,
        duration: Some(r.duration),
        observer: Some(Box::new(Steady {
            from: 500,
            cycles: cycles.clone(),
        })),
    };
    let daemon = std::thread::spawn(move || run_loop(setup));
    // Waits for the loop; a loop that ended first (its duration passed) fails the test.
    let wait = |what: &str, done: &dyn Fn() -> bool| {
        while !done() {
            assert!(!daemon.is_finished(), "the loop ended before {what}");
            std::thread::sleep(Duration::from_millis(1));
        }
    };
    // While the loop runs: a trajectory (with `tracking`: switched to it and back) and then
    // controller switches through the command ring, so that command handling, trajectory
    // sampling and switching are part of the counted cycles.
    wait("cycle 700", &|| shared.status.read().cycles >= 700);
    let q = shared.status.read().q;
    let q_now = armd_core::model::JVec::<N>::from_column_slice(&q[..N]);
    let traj = trajectory(&model, q_now);
    assert!(server.send(LoopCommand::Execute(Box::new(traj))).is_ok());
    let index = || shared.status.read().controller_index as usize;
    if let Some(tracking) = tracking {
        wait("the switch to the tracking controller", &|| {
            index() == tracking
        });
        wait("the switch back", &|| index() == initial);
    } else {
        let succeeded = armd_core::wire::TrajectoryState::Succeeded as u8;
        wait("the trajectory's end", &|| {
            shared.status.read().trajectory.state == succeeded
        });
    }
    for (k, &c) in switches.iter().enumerate() {
        assert!(server.send(LoopCommand::SwitchController(c)).is_ok());
        wait("a controller switch", &|| index() == c);
        if let Some(set) = r.obstacles.filter(|_| c != hold) {
            // A set, then (after the next switch) the empty set: both are applied.
            let set = if k % 2 == 0 {
                set
            } else {
                armd_core::wire::ObstacleSet::empty()
            };
            assert!(server.send(LoopCommand::SetObstacles(set)).is_ok());
            let n = set.len() as u32;
            wait("the obstacles in the status", &|| {
                shared.status.read().obstacles == n
            });
        }
        // Some cycles on each law.
        let at = shared.status.read().cycles;
        wait("50 cycles after a switch", &|| {
            shared.status.read().cycles >= at + 50
        });
    }
    let summary = daemon.join().unwrap().unwrap();
    server.collect_returns();
    plant.join().unwrap().unwrap();
    assert!(summary.cycles > 1000, "{summary:?}");
    assert!(
        shared.recorder_drops.load(Ordering::Relaxed) > 0,
        "the undrained recorder ring never overflowed"
    );
    (
        STEADY_ALLOCATIONS.swap(0, Ordering::Relaxed),
        cycles.load(Ordering::Relaxed),
        loop_pool::pool_allocations() - pool_before,
    )
}

/// (system allocations, counted cycles) of `ControlLoop::cycle` fed bad states in process.
fn run_bad_states() -> (u64, u64) {
    use armd_core::wire::Fault;
    use armd_daemon::control_loop::{ControlLoop, CycleTiming};
    let model = puma560();
    let q0 = JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE);
    let mut plant = SimPlant::new(Box::new(model.clone()), q0, &PlantConfig::default());
    let model: Arc<dyn RobotModel<6>> = Arc::new(model);
    let controllers = build_table::<6>(&ControllersConfig::default(), "puma560").unwrap();
    let hold = controllers.index_of("hold").unwrap();
    let (mut server, ends) = command_channel::<6>(16);
    let mut ctl = ControlLoop::new(
        LoopSetup {
            model: model.clone(),
            controllers,
            initial_controller: hold,
            hold_controller: hold,
            guard: TorqueGuard::new(
                model.limits().tau_max,
                armd_core::model::JVec::<6>::repeat(20_000.0),
                1e-3,
            )
            .with_wrench_guard(Some(WrenchGuard {
                force_max: 40.0,
                moment_max: 5.0,
                damping: JVec::<6>::from([40.0, 60.0, 40.0, 4.0, 4.0, 4.0]),
            })),
            period: 1e-3,
            plant_lost_after: 5,
            record_poses: true,
            mode: armd_core::wire::TimingMode::Fast,
            rt_active: false,
        },
        Some(ends),
    );
    let mut q1 = q0;
    q1[0] += 0.1;
    let traj =
        armd_core::trajectory::Trajectory::from_joint_points(2, &[(0.0, q0), (0.3, q1)]).unwrap();
    let mut traj = Some(Box::new(traj));
    let mut counted = 0u64;
    let mut other = SimPlant::new(Box::new(puma560()), q1, &PlantConfig::default());
    for k in 0..3000u64 {
        // What this cycle receives.
        let mut s = plant.sample(false);
        match k {
            600 => s.seq -= 3,               // backwards
            900 => s.q[1] += 0.5,            // impossible jump
            1200 => s = other.sample(false), // another plant's session
            1500 => s.dof = 2,               // wrong joint count
            // The wrench guard: over the limit (compliant stop), then back under it.
            2400..2600 => s.wrench[2] = -60.0,
            _ => {}
        }
        if k == 1300 {
            ctl.note_mixed_drain(other.session(), s.session);
        }
        // Commands go in outside the counted window (their boxes were made before it).
        // 2500: refused (the wrench is still over the limit); 2700: releases the stop.
        if matches!(k, 700 | 1000 | 1400 | 1600 | 2500 | 2700) {
            assert!(server.send(LoopCommand::Resume).is_ok());
        }
        if k == 1800 {
            assert!(server
                .send(LoopCommand::Execute(traj.take().unwrap()))
                .is_ok());
        }
        let timing = CycleTiming {
            t_ns: k * 1_000_000,
            wake_latency_ns: 0,
            missed_deadlines: u64::from(k % 97 == 0),
        };
        let steady = k >= 500;
        COUNT_HERE.with(|c| c.set(steady));
        let cmd = *ctl.cycle(Some(&s), timing).unwrap();
        let _ = ctl.take_bad_state_note();
        COUNT_HERE.with(|c| c.set(false));
        counted += u64::from(steady);
        if matches!(k, 600 | 900 | 1201 | 1300 | 1500) {
            assert!(ctl.faults().contains(Fault::BadState), "cycle {k}");
        }
        if matches!(k, 2400 | 2500 | 2699) {
            assert!(ctl.in_wrench_stop(), "cycle {k}");
        }
        if k == 2700 {
            assert!(!ctl.faults().contains(Fault::WrenchLimit), "cycle {k}");
        }
        plant.accept(&cmd).unwrap();
        plant.advance();
        server.collect_returns();
    }
    let mut status = armd_core::wire::Status::zeroed();
    ctl.fill_status(&mut status);
    assert_eq!(
        status.trajectory.state,
        armd_core::wire::TrajectoryState::Succeeded as u8,
        "the trajectory under hold did not succeed on the tracking controller"
    );
    (STEADY_ALLOCATIONS.swap(0, Ordering::Relaxed), counted)
}

#[test]
fn zero_allocations_per_cycle_in_steady_state() {
    // One test function: the counter is global, so the two modes run one after the other.
    let (allocs, cycles, pool) = run(LoopMode::Fast, "fast", 2.0);
    println!("fast mode: {allocs} system allocations in {cycles} steady-state cycles; {pool} loop-pool allocations in the whole run");
    assert!(cycles > 1000);
    assert_eq!(
        allocs, 0,
        "the loop allocated {allocs} times in {cycles} steady-state cycles (fast mode)"
    );

    let (allocs, cycles) = run_bad_states();
    println!("bad states, fault holds, Resume, tracking switch, wrench stop: {allocs} system allocations in {cycles} counted cycles");
    assert_eq!(
        allocs, 0,
        "the loop allocated {allocs} times in {cycles} cycles with bad states"
    );

    let (allocs, cycles, pool) = run_elbow2_backstepping(LoopMode::Fast, "elbow2", 3.0);
    println!("elbow2, every backstepping law, planar trajectory, T_d: {allocs} system allocations in {cycles} steady-state cycles; {pool} loop-pool allocations in the whole run");
    assert!(cycles > 1000);
    assert_eq!(
        allocs, 0,
        "the loop allocated {allocs} times in {cycles} steady-state cycles (elbow2, backstepping)"
    );

    let (allocs, cycles, pool) = run_ddarm_compliance(LoopMode::Fast, "ddarm", 3.0);
    println!("ddarm, compliance pressing on the wall, hold and back: {allocs} system allocations in {cycles} steady-state cycles; {pool} loop-pool allocations in the whole run");
    assert!(cycles > 1000);
    assert_eq!(
        allocs, 0,
        "the loop allocated {allocs} times in {cycles} steady-state cycles (ddarm, compliance)"
    );

    let (allocs, cycles, pool) = run_hyriso(LoopMode::Fast, "hyriso", 2.5);
    println!("hyriso, both HyRiSo laws with their subtasks, hold and back: {allocs} system allocations in {cycles} steady-state cycles; {pool} loop-pool allocations in the whole run");
    assert!(cycles > 1000);
    assert_eq!(
        allocs, 0,
        "the loop allocated {allocs} times in {cycles} steady-state cycles (hyriso)"
    );

    let (allocs, cycles, pool) = run(LoopMode::Realtime, "rt", 1.5);
    println!("realtime mode: {allocs} system allocations in {cycles} steady-state cycles; {pool} loop-pool allocations in the whole run");
    assert!(cycles > 500);
    assert_eq!(
        allocs, 0,
        "the loop allocated {allocs} times in {cycles} steady-state cycles (realtime mode)"
    );
}
