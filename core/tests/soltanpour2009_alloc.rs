//! The four backstepping laws' steps never allocate: each law runs half a second of the
//! circle (task references, or the joint companion for the joint law) with a counting global
//! allocator around the steps.

use armd_core::control::soltanpour2009::{BacksteppingParams, Law, RobustBackstepping};
use armd_core::control::{ControlInput, Controller, JointReference, Reference, TaskReference};
use armd_core::model::{elbow2, Elbow2Disturbance, JVec, RobotModel};
use armd_core::sim::{integrate_period, PlantState};
use nalgebra::{Isometry3, Translation3, Vector6};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn backstepping_steps_allocate_nothing_for_every_law_and_both_readings() {
    let m = elbow2();
    let env = Elbow2Disturbance::TABLE1;
    for robust in ["unit_vector", "linear"] {
        let params = BacksteppingParams {
            robust: robust.into(),
            ..BacksteppingParams::default()
        };
        for law in Law::ALL {
            let mut c = RobustBackstepping::new(law, &params, &m).unwrap();
            let q0 = JVec::<2>::new(0.0, std::f64::consts::FRAC_PI_2);
            let mut s = PlantState::at_rest(q0);
            c.reset(&m, &s.q, &s.qd);
            for k in 0..500 {
                let t = k as f64 * 1e-3;
                let w = 2.0 * std::f64::consts::PI / 5.0;
                let (sn, cs) = (w * t).sin_cos();
                let reference = if law.is_task() {
                    Reference::Task(TaskReference {
                        pose: Isometry3::from_parts(
                            Translation3::new(0.95 + 0.5 * cs, 0.95 + 0.5 * sn, 0.0),
                            Default::default(),
                        ),
                        twist: Vector6::new(-0.5 * w * sn, 0.5 * w * cs, 0.0, 0.0, 0.0, 0.0),
                        accel: Vector6::new(
                            -0.5 * w * w * cs,
                            -0.5 * w * w * sn,
                            0.0,
                            0.0,
                            0.0,
                            0.0,
                        ),
                    })
                } else {
                    Reference::Joint(JointReference {
                        q: q0 + JVec::repeat(0.1 * sn),
                        qd: JVec::repeat(0.1 * w * cs),
                        qdd: JVec::repeat(-0.1 * w * w * sn),
                    })
                };
                let input = ControlInput {
                    t,
                    dt: 1e-3,
                    q: s.q,
                    qd: s.qd,
                    tau_measured: JVec::zeros(),
                    wrench: s.wrench,
                    reference,
                    goal: reference,
                };
                counting_alloc::start();
                let out = c.step(&m, &input);
                counting_alloc::stop();
                assert!(out.tau.iter().all(|v| v.is_finite()), "{}", law.name());
                let tau = out.tau.zip_map(&m.limits().tau_max, |t, l| t.clamp(-l, l));
                integrate_period(&m, &env, &mut s, &tau, 1e-3, 2);
            }
        }
    }
    assert_eq!(counting_alloc::allocations(), 0);
}
