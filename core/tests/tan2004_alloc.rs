//! The hybrid controller's step never allocates, including the cycles that switch regions
//! and replan (counting global allocator around the steps of a whole scenario).

use armd_core::control::tan2004::HybridController;
use armd_core::control::{ControlInput, Controller, Reference};
use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::scenario::scenario;
use armd_core::sim::{integrate_period, FreeSpace, PlantState};
use nalgebra::Vector6;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn hybrid_step_allocates_nothing_through_a_whole_scenario() {
    let m = puma560();
    for name in ["tan2004-boundary", "tan2004-interior-wrist"] {
        let sc = scenario(name, &m).unwrap();
        let mut c = HybridController::<6>::new(&sc.params);
        let mut state = PlantState::at_rest(sc.q0);
        c.reset(&m, &state.q, &state.qd);
        let cycles = (sc.duration / sc.params.period) as usize;
        for k in 0..cycles {
            let t = k as f64 * sc.params.period;
            let input = ControlInput {
                t,
                dt: sc.params.period,
                q: state.q,
                qd: state.qd,
                tau_measured: JVec::zeros(),
                wrench: Vector6::zeros(),
                reference: Reference::Task(sc.path.task_reference(&m, t)),
                goal: sc.path.goal(&m, t, false),
            };
            counting_alloc::start();
            let out = c.step(&m, &input);
            counting_alloc::stop();
            let tau = out.tau.zip_map(&m.limits().tau_max, |t, l| t.clamp(-l, l));
            integrate_period(&m, &FreeSpace, &mut state, &tau, sc.params.period, 2);
        }
        assert!(c.replans() >= 1, "{name}: the run never switched");
    }
    assert_eq!(counting_alloc::allocations(), 0);
}
