//! Interpolation invariants: waypoints are passed exactly, position/velocity/acceleration are
//! continuous at every knot, reported velocities and accelerations are the derivatives of the
//! reported positions (checked by central differences), orientations follow the slerp arcs with
//! the reported angular velocity.

use armd_core::control::Reference;
use armd_core::model::JVec;
use armd_core::trajectory::Trajectory;
use nalgebra::{UnitQuaternion, Vector3};

fn joint_traj() -> Trajectory<3> {
    let pts = [
        (0.0, JVec::<3>::new(0.0, 0.5, -0.2)),
        (0.7, JVec::<3>::new(0.4, 0.1, 0.3)),
        (1.1, JVec::<3>::new(0.5, -0.3, 0.2)),
        (2.0, JVec::<3>::new(-0.2, 0.0, 0.9)),
        (3.5, JVec::<3>::new(0.1, 0.2, 0.0)),
    ];
    Trajectory::from_joint_points(1, &pts).unwrap()
}

#[test]
fn joint_spline_passes_waypoints_and_is_c2() {
    let tr = joint_traj();
    let knots = tr.knot_times().to_vec();
    let wp = [
        [0.0, 0.5, -0.2],
        [0.4, 0.1, 0.3],
        [0.5, -0.3, 0.2],
        [-0.2, 0.0, 0.9],
        [0.1, 0.2, 0.0],
    ];
    for (k, &t) in knots.iter().enumerate() {
        let r = tr.sample_joint(t);
        for j in 0..3 {
            assert!((r.q[j] - wp[k][j]).abs() < 1e-12);
        }
    }
    let eps = 1e-7;
    for &t in &knots[1..knots.len() - 1] {
        let (a, b) = (tr.sample_joint(t - eps), tr.sample_joint(t + eps));
        assert!((a.q - b.q).amax() < 1e-6);
        assert!((a.qd - b.qd).amax() < 1e-5, "velocity jump at {t}");
        assert!((a.qdd - b.qdd).amax() < 1e-4, "acceleration jump at {t}");
    }
    // Starts and ends at rest.
    let (s, e) = (tr.sample_joint(0.0), tr.sample_joint(3.5));
    assert_eq!(
        (s.qd, s.qdd, e.qd, e.qdd),
        (JVec::zeros(), JVec::zeros(), JVec::zeros(), JVec::zeros())
    );
}

#[test]
fn joint_derivatives_are_consistent() {
    let tr = joint_traj();
    let h = 1e-5;
    for k in 1..349 {
        let t = k as f64 * 0.01;
        let (m, c, p) = (
            tr.sample_joint(t - h),
            tr.sample_joint(t),
            tr.sample_joint(t + h),
        );
        assert!(((p.q - m.q) / (2.0 * h) - c.qd).amax() < 1e-6, "qd at {t}");
        assert!(
            ((p.qd - m.qd) / (2.0 * h) - c.qdd).amax() < 1e-4,
            "qdd at {t}"
        );
    }
}

#[test]
fn given_knot_velocities_are_respected() {
    let t = vec![0.0, 1.0, 2.0];
    let q = vec![
        JVec::<1>::new(0.0),
        JVec::<1>::new(1.0),
        JVec::<1>::new(0.0),
    ];
    let qd = vec![
        JVec::<1>::new(0.0),
        JVec::<1>::new(0.25),
        JVec::<1>::new(0.0),
    ];
    let tr = Trajectory::from_joint_knots(1, t, q, Some(qd), None).unwrap();
    assert!((tr.sample_joint(1.0).qd[0] - 0.25).abs() < 1e-12);
}

fn task_traj() -> (Trajectory<1>, Vec<UnitQuaternion<f64>>) {
    let quats = vec![
        UnitQuaternion::identity(),
        UnitQuaternion::from_euler_angles(0.3, 0.0, 0.2),
        UnitQuaternion::from_euler_angles(0.3, -0.4, 0.5),
        // Same rotation with the opposite sign: must take the short way.
        UnitQuaternion::new_unchecked(
            -UnitQuaternion::from_euler_angles(0.1, -0.2, 0.9).into_inner(),
        ),
    ];
    let t = vec![0.0, 1.0, 2.5, 3.0];
    let p = vec![
        Vector3::zeros(),
        Vector3::new(0.1, 0.0, 0.0),
        Vector3::new(0.1, 0.2, 0.0),
        Vector3::new(0.0, 0.2, 0.1),
    ];
    let ik = vec![JVec::<1>::zeros(); 4];
    (
        Trajectory::from_task_knots(1, t, p, None, None, &quats, ik).unwrap(),
        quats,
    )
}

#[test]
fn orientation_passes_waypoints_and_omega_is_its_derivative() {
    let (tr, quats) = task_traj();
    for (k, &t) in [0.0, 1.0, 2.5, 3.0].iter().enumerate() {
        let Reference::Task(r) = tr.sample(t) else {
            panic!()
        };
        assert!(r.pose.rotation.angle_to(&quats[k]) < 1e-9, "knot {k}");
    }
    let h = 1e-6;
    let mut largest_step: f64 = 0.0;
    for k in 1..300 {
        let t = k as f64 * 0.01;
        // At a knot the rotation axis may turn (documented); the derivative is one-sided there.
        if [1.0f64, 2.5].iter().any(|knot| (t - knot).abs() < 1e-9) {
            continue;
        }
        let (Reference::Task(m), Reference::Task(c), Reference::Task(p)) =
            (tr.sample(t - h), tr.sample(t), tr.sample(t + h))
        else {
            panic!()
        };
        // Base-frame angular velocity: R(t+h) R(t-h)^T = exp(omega 2h).
        let omega = (p.pose.rotation * m.pose.rotation.inverse()).scaled_axis() / (2.0 * h);
        let w = Vector3::new(c.twist[3], c.twist[4], c.twist[5]);
        assert!((omega - w).norm() < 1e-5, "omega at {t}: {omega} vs {w}");
        let v = (p.pose.translation.vector - m.pose.translation.vector) / (2.0 * h);
        assert!((v - Vector3::new(c.twist[0], c.twist[1], c.twist[2])).norm() < 1e-6);
        largest_step = largest_step.max(m.pose.rotation.angle_to(&p.pose.rotation));
    }
    // Short way round: no step anywhere near a half turn.
    assert!(largest_step < 1e-3);
}
