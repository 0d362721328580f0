//! The `sharifi2015` step never allocates, through a rest run with noise and through the
//! singular neighbourhood (replanning included): counting global allocator around the steps.

use armd_core::control::{
    ControlInput, Controller, JointReference, Reference, Sharifi2015, Sharifi2015Params,
};
use armd_core::model::{puma560, JVec, RobotModel, PUMA560_DEFAULT_POSE};
use armd_core::scenario::scenario;
use armd_core::sim::{integrate_period, ConstantWrench, PlantState};
use nalgebra::Vector6;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn sharifi2015_step_allocates_nothing_at_rest_and_through_a_singularity() {
    let m = puma560();
    let env = ConstantWrench(Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0));
    let sc = scenario("tan2004-interior-wrist", &m).unwrap();
    let mut c = Sharifi2015::<6>::for_model(&Sharifi2015Params::default(), &sc.params, &m).unwrap();
    // At rest (joint reference), then the task path (task references, Ω2 replan).
    for task in [false, true] {
        let q0 = if task {
            sc.q0
        } else {
            JVec::from_column_slice(&PUMA560_DEFAULT_POSE)
        };
        let mut s = PlantState::at_rest(q0);
        c.reset(&m, &s.q, &s.qd);
        let duration = if task { sc.duration } else { 0.5 };
        for k in 0..(duration / 1e-3) as usize {
            let t = k as f64 * 1e-3;
            let (reference, goal) = if task {
                (
                    Reference::Task(sc.path.task_reference(&m, t)),
                    sc.path.goal(&m, t, false),
                )
            } else {
                let r = Reference::Joint(JointReference::at_rest(q0));
                (r, r)
            };
            let input = ControlInput {
                t,
                dt: 1e-3,
                q: s.q,
                qd: s.qd,
                tau_measured: JVec::zeros(),
                wrench: s.wrench,
                reference,
                goal,
            };
            counting_alloc::start();
            let out = c.step(&m, &input);
            counting_alloc::stop();
            let tau = out.tau.zip_map(&m.limits().tau_max, |t, l| t.clamp(-l, l));
            integrate_period(&m, &env, &mut s, &tau, 1e-3, 2);
        }
    }
    assert!(
        c.replans() >= 1,
        "the task run never switched to joint level"
    );
    assert_eq!(counting_alloc::allocations(), 0);
}
