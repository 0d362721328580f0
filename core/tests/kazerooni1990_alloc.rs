//! The compliance controller's step and the wall plant's integration (with its steps split at
//! contact events) never allocate, through a whole bouncing run (H0 = 0.0015: contact lost
//! and regained about 11 times a second), counted by a global allocator.

use armd_core::control::kazerooni1990::Compliance;
use armd_core::control::{ControlInput, Controller, Reference, TaskReference};
use armd_core::model::{ddarm, JVec, RobotModel};
use armd_core::scenario::guard_torque;
use armd_core::scenario::kazerooni1990_run::WallSetup;
use armd_core::sim::{integrate_period, PlantState, WallContact};
use nalgebra::{Isometry3, Translation3, Vector6};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn compliance_step_and_wall_integration_allocate_nothing_through_a_bouncing_run() {
    let m = ddarm();
    let s = WallSetup::spec(0.0015);
    let mut c = Compliance::<2>::new(&s.params, &m, s.dt).unwrap();
    let env = WallContact(s.wall());
    let mut state = PlantState::at_rest(s.q0(&m));
    c.reset(&m, &state.q, &state.qd);
    let (mut contacts, mut in_contact) = (0, false);
    for k in 0..(s.duration / s.dt) as usize {
        let t = k as f64 * s.dt;
        let (x, v, a) = s.command(t);
        let r = Reference::Task(TaskReference {
            pose: Isometry3::from_parts(Translation3::new(x.x, x.y, 0.0), Default::default()),
            twist: Vector6::new(v.x, v.y, 0.0, 0.0, 0.0, 0.0),
            accel: Vector6::new(a.x, a.y, 0.0, 0.0, 0.0, 0.0),
        });
        let input = ControlInput {
            t,
            dt: s.dt,
            q: state.q,
            qd: state.qd,
            tau_measured: JVec::zeros(),
            wrench: state.wrench,
            reference: r,
            goal: r,
        };
        counting_alloc::start();
        let out = c.step(&m, &input);
        let tau = guard_torque(&out.tau, &m.limits().tau_max);
        integrate_period(&m, &env, &mut state, &tau, s.dt, s.substeps);
        counting_alloc::stop();
        let touching = state.wrench[0] != 0.0;
        contacts += usize::from(touching && !in_contact);
        in_contact = touching;
    }
    assert!(contacts > 20, "the run must bounce: {contacts} contacts");
    assert_eq!(counting_alloc::allocations(), 0);
}
