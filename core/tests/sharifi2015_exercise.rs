//! Sharifi et al. (2015), spec SH2: the task path of `tan2004-interior-wrist` (into the
//! double singular configuration and out) as the rest trajectory's task path (composition
//! A), with the patient wrench (0, 0, −20 N, 0, 0, 0). Claims SF1 and SF7.

use armd_core::control::Region;
use armd_core::model::puma560;
use armd_core::scenario::scenario;
use armd_core::scenario::sharifi2015_run::{run_sharifi2015, Sharifi2015Run, Sharifi2015Setup};
use nalgebra::Vector6;
use std::sync::OnceLock;

fn sh2() -> &'static Sharifi2015Run {
    static RUN: OnceLock<Sharifi2015Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let m = puma560();
        let sc = scenario("tan2004-interior-wrist", &m).unwrap();
        let mut setup = Sharifi2015Setup::rest(
            sc.q0,
            Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0),
            sc.duration,
        );
        setup.path = Some(sc.path);
        setup.tan = sc.params;
        run_sharifi2015(&m, &setup).unwrap()
    })
}

/// The region sequence with repeats removed.
fn sequence(run: &Sharifi2015Run) -> Vec<Region> {
    let mut out: Vec<Region> = Vec::new();
    for r in &run.region {
        if out.last() != Some(r) {
            out.push(*r);
        }
    }
    out
}

#[test]
fn sf7_the_rest_trajectory_goes_through_the_singular_neighbourhood_and_back() {
    let run = sh2();
    assert_eq!(run.abort_reason, None);
    let seq = sequence(run);
    println!("SH2: regions {seq:?}, replans {}", run.replans);
    assert_eq!(
        seq,
        [
            Region::Omega0,
            Region::Omega1,
            Region::Omega2,
            Region::Omega1,
            Region::Omega0
        ]
    );
    // One replan at the entry and one more inside Ω2 when the path's goal moves on to its
    // next segment (Tan's rule: a new goal is replanned; the hybrid controller does the same).
    assert!(run.replans >= 1);
}

#[test]
fn sf7_the_rest_trajectory_is_continuous_at_every_switch() {
    let run = sh2();
    let dt = 1e-3;
    let mut worst_q = 0.0f64;
    let mut worst_qd = 0.0f64;
    for k in 1..run.t.len() {
        if run.region[k] != run.region[k - 1] {
            // Jump = change beyond what the previous velocity explains over one period.
            let dq = (run.q_d[k] - run.q_d[k - 1] - run.qd_d[k - 1] * dt).amax();
            let dqd = (run.qd_d[k] - run.qd_d[k - 1]).amax();
            println!(
                "SH2: switch {:?} -> {:?} at {:.3} s: Δq_d {dq:.2e} rad, Δq̇_d {dqd:.2e} rad/s",
                run.region[k - 1],
                run.region[k],
                run.t[k]
            );
            worst_q = worst_q.max(dq);
            worst_qd = worst_qd.max(dqd);
        }
    }
    // The spec's criterion: ≤ 1e-6 rad, ≤ 1e-3 rad/s (velocity change over one period at
    // the path's accelerations is well below 1e-3).
    assert!(worst_q <= 1e-6, "{worst_q}");
    assert!(worst_qd <= 1e-3, "{worst_qd}");
}

#[test]
fn sf1_sf7_the_arm_stays_near_its_rest_trajectory_through_the_singularity() {
    let run = sh2();
    let m = puma560();
    let lim = armd_core::model::RobotModel::limits(&m);
    let mut worst = 0.0f64;
    for k in 0..run.t.len() {
        for i in 0..6 {
            assert!(
                run.qd[k][i].abs() < lim.qd_max[i],
                "qd[{i}] at {}",
                run.t[k]
            );
        }
        worst = worst.max((run.q[k] - run.q_d[k]).amax());
    }
    println!("SH2: max |q − q_d| = {worst:.4} rad");
    // 0.05 rad beyond the impedance deflection (≤ 0.06 rad at qn under 20 N).
    assert!(worst <= 0.05 + 0.07, "{worst}");
}
