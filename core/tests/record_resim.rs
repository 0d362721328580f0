//! The record <-> controller-input conversions and the re-simulation engine, without a loop:
//! records written with `CycleRecord::set_*` from the inputs a controller was stepped with
//! give back those inputs bit for bit, and `Resim` agrees with every cycle, skips stale ones,
//! names the first altered one, and refuses a table that differs from the recorded one.

use armd_core::control::registry::build_table;
use armd_core::control::{ControlInput, JointReference, Reference, TaskReference};
use armd_core::model::{default_pose, elbow2, JVec};
use armd_core::record::resim::{RecordedSetup, Replayed, Resim, ResimError, Unsupported};
use armd_core::record::CycleRecord;
use armd_core::wire::{to_wire_array, JointState};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector6};

fn setup() -> RecordedSetup {
    RecordedSetup::from_toml("robot = \"elbow2\"\n[controllers]\ntracking = \"joint\"\n").unwrap()
}

fn names() -> Vec<String> {
    ["hold", "joint", "hybrid", "task", "dls"]
        .map(String::from)
        .to_vec()
}

/// `cycles` records of `controller` stepped on a moving state with a joint reference, as the
/// loop records them.
fn records(controller: usize, cycles: u64) -> Vec<CycleRecord> {
    let model = elbow2();
    let mut table = build_table::<2>(&setup().controllers, "elbow2").unwrap();
    let q0 = default_pose(&model);
    let c = table.get_mut(controller).unwrap();
    c.reset(&model, &q0, &JVec::zeros());
    (0..cycles)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let q = q0 + JVec::<2>::new(0.1 * t.sin(), -0.05 * t);
            let qd = JVec::<2>::new(0.1 * t.cos(), -0.05);
            let reference = Reference::Joint(JointReference {
                q: q0 + JVec::<2>::new(0.2 * t, 0.0),
                qd: JVec::<2>::new(0.2, 0.0),
                qdd: JVec::zeros(),
            });
            let input = ControlInput {
                t: (k * 1_000_000) as f64 * 1e-9,
                dt: 1e-3,
                q,
                qd,
                tau_measured: JVec::zeros(),
                wrench: Vector6::new(1.0, -2.0, 0.0, 0.0, 0.0, 0.5),
                reference,
                goal: reference,
            };
            let out = c.step(&model, &input);
            let mut s = JointState::zeroed(2);
            s.q = to_wire_array(q.as_slice());
            s.qd = to_wire_array(qd.as_slice());
            s.wrench = [1.0, -2.0, 0.0, 0.0, 0.0, 0.5];
            let mut r = CycleRecord {
                cycle: k,
                t_ns: k * 1_000_000,
                dof: 2,
                controller: controller as u8,
                tau_controller: to_wire_array(out.tau.as_slice()),
                flags: if k == 0 {
                    CycleRecord::FLAG_CONTROLLER_RESET
                } else {
                    0
                },
                ..Default::default()
            };
            r.set_measured(&s);
            r.set_reference(&input.reference);
            r.set_goal(&input.goal);
            r
        })
        .collect()
}

#[test]
fn a_recorded_cycle_gives_back_the_controller_input_bit_for_bit() {
    let pose = Isometry3::from_parts(
        Translation3::new(0.4, -0.1, 0.3),
        UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
    );
    let task = Reference::<2>::Task(TaskReference {
        pose,
        twist: Vector6::new(0.1, 0.0, -0.2, 0.0, 0.3, 0.0),
        accel: Vector6::repeat(0.01),
    });
    let joint = Reference::<2>::Joint(JointReference {
        q: JVec::<2>::new(0.3, -1.1),
        qd: JVec::<2>::new(0.01, 0.02),
        qdd: JVec::<2>::new(-0.5, 0.25),
    });
    let mut r = CycleRecord {
        dof: 2,
        t_ns: 1_234_000_000,
        ..Default::default()
    };
    r.set_reference(&task);
    r.set_goal(&joint);
    assert_eq!(r.reference::<2>(), Ok(task));
    assert_eq!(r.goal::<2>(), Some(joint));
    r.set_reference(&joint);
    r.set_goal(&task);
    let input = r.control_input::<2>(1e-3).unwrap();
    assert_eq!(input.reference, joint);
    assert_eq!(input.goal, task);
    assert_eq!(input.t, 1.234);
    // A recording without the goal: the reference stands in for it.
    r.goal_kind = armd_core::record::GoalKind::NotRecorded;
    assert!(!r.goal_recorded());
    assert_eq!(r.control_input::<2>(1e-3).unwrap().goal, joint);
}

#[test]
fn resim_agrees_skips_stale_cycles_and_names_the_first_altered_one() {
    let mut recs = records(1, 200);
    recs[50].flags |= CycleRecord::FLAG_STALE_STATE;
    let model = elbow2();
    let mut resim = Resim::<2>::new(&setup(), &names()).unwrap();
    let outcomes: Vec<Replayed> = recs
        .iter()
        .map(|r| resim.cycle(&model, r).unwrap())
        .collect();
    assert_eq!(outcomes[50], Replayed::Stale);
    assert!(outcomes
        .iter()
        .enumerate()
        .all(|(k, o)| k == 50 || *o == Replayed::Agreed));

    let mut recs = records(1, 200);
    recs[120].q[1] *= 1.0 + 1e-12;
    let mut resim = Resim::<2>::new(&setup(), &names()).unwrap();
    let first = recs
        .iter()
        .position(|r| resim.cycle(&model, r).unwrap() != Replayed::Agreed);
    assert_eq!(first, Some(120));
}

#[test]
fn resim_refuses_what_it_cannot_rebuild() {
    // A recorded table the built one does not begin with: its indices would name other
    // controllers.
    let other = ["joint", "hold"].map(String::from).to_vec();
    assert_eq!(
        Resim::<2>::new(&setup(), &other).err(),
        Some(ResimError::TableDiffers {
            recorded: "joint, hold".into(),
            built: "hold, joint, hybrid, task, dls, backstepping-joint, backstepping-task, \
                    backstepping-task-jhat, backstepping-sensorless"
                .into(),
        })
    );
    // One the built table extends at its end (controllers added since) is accepted.
    let prefix = ["hold", "joint"].map(String::from).to_vec();
    assert!(Resim::<2>::new(&setup(), &prefix).is_ok());
    let model = elbow2();
    let mut resim = Resim::<2>::new(&setup(), &names()).unwrap();
    let mut r = records(0, 1)[0];
    r.controller = 9;
    assert_eq!(
        resim.cycle(&model, &r),
        Err(Unsupported::UnknownController(9))
    );
    let mut r = records(0, 1)[0];
    r.dof = 6;
    assert_eq!(
        resim.cycle(&model, &r).unwrap_err().to_string(),
        "6 joints recorded, robot has 2"
    );
    assert!(RecordedSetup::from_toml("[loop]\nperiod = \"fast\"\n").is_err());
}
