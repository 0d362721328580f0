//! Replanning at the hybrid controller's switches (Tan, Xi & Wang 2004, Section 3): the joint
//! path planned at a switch into joint level starts at the measured state (joint velocity
//! held before the switch) and respects the joint velocity and acceleration limits; back at
//! task level the reference continues from h(q_d) without a jump.

use armd_core::control::tan2004::{HybridController, JointReplan};
use armd_core::model::{puma560, RobotModel};
use armd_core::scenario::{run_with, scenario, RunConfig, ScenarioController};

#[test]
fn replanned_joint_paths_start_at_the_measured_state_and_respect_the_limits() {
    let m = puma560();
    for name in ["tan2004-boundary", "tan2004-interior-wrist"] {
        let sc = scenario(name, &m).unwrap();
        let p = sc.params;
        let mut hybrid = HybridController::<6>::new(&p);
        let mut seen = 0;
        let mut paths: Vec<(JointReplan<6>, [f64; 6], [f64; 6])> = Vec::new();
        let mut return_errors = Vec::new();
        let mut last_ms2 = 0.0;
        run_with(
            &sc,
            &mut hybrid,
            ScenarioController::Hybrid,
            &m,
            &m,
            &RunConfig::default(),
            |c, s| {
                if c.replans() != seen {
                    seen = c.replans();
                    paths.push((*c.joint_path(), s.q, s.qd));
                }
                if last_ms2 == 1.0 && s.diagnostics.ms2 == 0.0 {
                    // First task-level cycle: error against the reference actually tracked.
                    return_errors.push(s.diagnostics.task_error);
                }
                last_ms2 = s.diagnostics.ms2;
            },
        );
        assert!(!paths.is_empty(), "{name}: no switch into joint level");
        let limits = m.limits();
        for (path, q0, qd0) in &paths {
            let start = path.sample(path.t0);
            for i in 0..6 {
                assert!(
                    (start.q[i] - q0[i]).abs() < 1e-12,
                    "{name}: path starts away from q"
                );
                assert!(
                    (start.qd[i] - qd0[i]).abs() < 1e-12,
                    "{name}: path does not start at the held qd"
                );
            }
            let v_max = limits.qd_max * p.replan_velocity_fraction;
            let a_max = limits.qdd_max * p.replan_acceleration_fraction;
            let steps = ((path.end_time() - path.t0) / 1e-3).ceil() as usize + 10;
            let mut prev = start;
            for k in 1..steps {
                let r = path.sample(path.t0 + k as f64 * 1e-3);
                for i in 0..6 {
                    let v_allowed = v_max[i].max(qd0[i].abs()) + 1e-9;
                    assert!(
                        r.qd[i].abs() <= v_allowed,
                        "{name}: joint {} at {} rad/s",
                        i + 1,
                        r.qd[i]
                    );
                    assert!(
                        r.qdd[i].abs() <= a_max[i] + 1e-9,
                        "{name}: joint {} at {} rad/s^2",
                        i + 1,
                        r.qdd[i]
                    );
                    // Sampled velocity is the derivative of the sampled position (exact for
                    // the trapezoid except across a change of acceleration).
                    let fd = (r.q[i] - prev.q[i]) / 1e-3;
                    assert!(
                        (fd - 0.5 * (r.qd[i] + prev.qd[i])).abs() <= 0.5 * a_max[i] * 1e-3 + 1e-9
                    );
                }
                prev = r;
            }
            let end = path.sample(path.end_time() + 1e-3);
            assert!(end.qd.norm() == 0.0 && (end.q - path.target).norm() < 1e-12);
        }
        // Back at task level the reference continues from h(q_d): the error against it is
        // the small joint-level tracking error, not a jump to the trajectory's reference.
        for e in &return_errors {
            assert!(
                *e < 5e-3,
                "{name}: task error {e} m at the return to task level"
            );
        }
    }
}
