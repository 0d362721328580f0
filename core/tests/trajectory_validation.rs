//! Every rejection class of the trajectory validator, with its exact message, on the PUMA 560
//! (limits from the robot file: joint 2 in [-0.785, 3.927] rad, |qd| <= 3 rad/s and
//! |qdd| <= 10 rad/s^2 on joints 1-3).

use armd_core::control::Reference;
use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::trajectory::{
    JointWaypoint, Quantity, RejectCode, StartPolicy, TaskWaypoint, Trajectory, TrajectoryError,
    ValidationConfig, Validator, Waypoints,
};

/// A non-singular pose inside every limit.
const Q_NOW: [f64; 6] = [0.0, 0.7, -2.0, 0.0, 0.6, 0.0];

fn robot() -> SerialChain<6> {
    puma560()
}

fn reject_config() -> ValidationConfig {
    ValidationConfig {
        start_policy: StartPolicy::Reject,
        ..ValidationConfig::default()
    }
}

fn q_now() -> JVec<6> {
    JVec::from_column_slice(&Q_NOW)
}

fn point(t: f64, dq: [f64; 6]) -> JointWaypoint {
    let q: Vec<f64> = (0..6).map(|j| Q_NOW[j] + dq[j]).collect();
    JointWaypoint::new(t, &q)
}

fn validate(
    points: Vec<JointWaypoint>,
    config: ValidationConfig,
) -> Result<Trajectory<6>, TrajectoryError> {
    let model = robot();
    let v = Validator::new(&model, *model.limits(), config);
    v.validate(1, &Waypoints::Joint(points), &q_now())
}

fn message(points: Vec<JointWaypoint>) -> (String, RejectCode, Option<usize>, Option<usize>) {
    let e = validate(points, reject_config()).expect_err("should be rejected");
    (e.to_string(), e.code(), e.point(), e.joint())
}

#[test]
fn position_limit_at_a_waypoint_has_the_issue_message() {
    let mut pts: Vec<JointWaypoint> = (0..5).map(|i| point(i as f64, [0.0; 6])).collect();
    pts[3].q[1] = 4.6;
    let (msg, code, p, j) = message(pts);
    assert_eq!(
        msg,
        "point 3, joint 2: position 4.600 rad beyond limit [-0.785, 3.927]"
    );
    assert_eq!((code, p, j), (RejectCode::PositionLimit, Some(3), Some(2)));
}

#[test]
fn velocity_limit_between_waypoints() {
    // Rest-to-rest quintic of 1 rad in 0.5 s peaks at 1.875 * 1 / 0.5 = 3.75 rad/s at t = 0.25 s.
    let (msg, code, p, j) = message(vec![
        point(0.0, [0.0; 6]),
        point(0.5, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ]);
    assert_eq!(msg, "point 0, joint 1: velocity 3.750 rad/s beyond limit [-3.000, 3.000] at t = 0.250 s, between points 0 and 1");
    assert_eq!((code, p, j), (RejectCode::VelocityLimit, Some(0), Some(1)));
}

#[test]
fn acceleration_limit_between_waypoints() {
    // 0.2 rad in 0.2 s: peak |qdd| = 5.7735 * 0.2 / 0.04 = 28.868 rad/s^2, the negative peak at
    // t = 0.1 + 0.2 / (2 sqrt 3) = 0.158 s (velocity peak 1.875 rad/s is within limits).
    let (msg, code, _, j) = message(vec![
        point(0.0, [0.0; 6]),
        point(0.2, [0.0, 0.0, 0.2, 0.0, 0.0, 0.0]),
    ]);
    assert_eq!(
        msg,
        "point 0, joint 3: acceleration -28.868 rad/s^2 beyond limit [-10.000, 10.000] at t = 0.158 s, between points 0 and 1"
    );
    assert_eq!((code, j), (RejectCode::AccelerationLimit, Some(3)));
}

#[test]
fn position_overshoot_between_waypoints_is_caught_although_every_waypoint_is_inside() {
    // Joint 2 passes 3.92 rad (inside [-0.785, 3.927]) still moving up at 0.5 rad/s: the
    // interpolated path overshoots the limit after point 1.
    let model = robot();
    let mut pts = vec![
        point(0.0, [0.0; 6]),
        point(2.0, [0.0; 6]),
        point(4.0, [0.0; 6]),
    ];
    pts[1].q[1] = 3.92;
    for (i, p) in pts.iter_mut().enumerate() {
        let mut qd = [0.0; 8];
        if i == 1 {
            qd[1] = 0.5;
        }
        p.qd = Some(qd);
    }
    let e = validate(pts.clone(), reject_config()).unwrap_err();
    let TrajectoryError::Limit {
        point,
        joint,
        quantity,
        value,
        between,
        ..
    } = e.clone()
    else {
        panic!("{e}")
    };
    assert_eq!((point, joint, quantity), (1, 2, Quantity::Position));
    let between = between.expect("between points");
    // Reference: the largest value of the same spline, sampled densely.
    let t: Vec<f64> = pts.iter().map(|p| p.t).collect();
    let q: Vec<JVec<6>> = pts.iter().map(|p| JVec::from_fn(|j, _| p.q[j])).collect();
    let qd: Vec<JVec<6>> = pts
        .iter()
        .map(|p| JVec::from_fn(|j, _| p.qd.unwrap()[j]))
        .collect();
    let raw = Trajectory::<6>::from_joint_knots(0, t, q, Some(qd), None).unwrap();
    let (mut best, mut best_t) = (f64::MIN, 0.0);
    for k in 0..=40_000 {
        let t = k as f64 * 1e-4;
        let qk = raw.sample_joint(t).q[1];
        if qk > best {
            best = qk;
            best_t = t;
        }
    }
    assert!(best > model.limits().q_max[1]);
    assert!(
        (value - best).abs() < 1e-6,
        "extremum {value} vs sampled {best}"
    );
    assert!((between.t - best_t).abs() < 2e-3);
    assert_eq!(
        e.to_string(),
        format!("point 1, joint 2: position {value:.3} rad beyond limit [-0.785, 3.927] at t = {:.3} s, between points 1 and 2", between.t)
    );
}

#[test]
fn structural_rejections_name_point_and_joint() {
    let ok = || point(0.0, [0.0; 6]);

    assert_eq!(message(vec![]).0, "trajectory has no points");

    let mut bad = vec![ok(), point(1.0, [0.0; 6]), point(2.0, [0.0; 6])];
    bad[2].q[3] = f64::NAN;
    let (msg, code, p, j) = message(bad);
    assert_eq!(
        msg,
        "point 2, joint 4: position is NaN, not a finite number"
    );
    assert_eq!((code, p, j), (RejectCode::NotFinite, Some(2), Some(4)));

    let mut bad = vec![ok(), point(1.0, [0.0; 6])];
    bad[1].t = f64::INFINITY;
    assert_eq!(message(bad).0, "point 1: time is inf, not a finite number");

    let (msg, code, ..) = message(vec![point(-0.1, [0.0; 6]), point(1.0, [0.0; 6])]);
    assert_eq!(
        msg,
        "point 0: time -0.100 s is before the trajectory start (0)"
    );
    assert_eq!(code, RejectCode::NegativeTime);

    let (msg, code, p, _) = message(vec![ok(), point(1.0, [0.0; 6]), point(1.0, [0.0; 6])]);
    assert_eq!(
        msg,
        "point 2: time 1.000 s is not after the previous point's 1.000 s"
    );
    assert_eq!((code, p), (RejectCode::TimeNotIncreasing, Some(2)));

    let (msg, code, ..) = message(vec![ok(), JointWaypoint::new(1.0, &[0.0; 5])]);
    assert_eq!(msg, "point 1: 5 joint values, the robot has 6 joints");
    assert_eq!(code, RejectCode::JointCount);

    let mut bad = vec![ok(), point(1.0, [0.0; 6])];
    bad[0].qd = Some([0.0; 8]);
    assert_eq!(
        message(bad).0,
        "point 1: velocities given for point 0 but not for this point (give them for every point or none)"
    );

    let mut bad = vec![ok(), point(1.0, [0.0; 6])];
    let mut qd = [0.0; 8];
    qd[2] = 0.2;
    bad[0].qd = Some(qd);
    bad[1].qd = Some([0.0; 8]);
    let (msg, code, ..) = message(bad);
    assert_eq!(
        msg,
        "point 0, joint 3: velocity must be 0 at the first point, got 0.200"
    );
    assert_eq!(code, RejectCode::NotAtRest);
}

#[test]
fn size_limit() {
    let config = ValidationConfig {
        max_points: 10,
        ..reject_config()
    };
    let pts: Vec<JointWaypoint> = (0..11).map(|i| point(i as f64, [0.0; 6])).collect();
    let e = validate(pts, config).unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 10: trajectory has 11 points, the limit is 10"
    );
    assert_eq!(e.code(), RejectCode::TooManyPoints);
}

#[test]
fn start_mismatch_is_rejected_or_approached_as_configured() {
    let pts = vec![
        point(0.0, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0]),
        point(2.0, [0.6, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ];
    let (msg, code, p, j) = message(pts.clone());
    assert_eq!(msg, "point 0, joint 1: start position 0.500 rad is 0.500 rad from the current position 0.000 rad (tolerance 0.010)");
    assert_eq!((code, p, j), (RejectCode::StartMismatch, Some(0), Some(1)));

    // Approach policy: a rest-to-rest segment from the current position is prepended.
    let traj = validate(pts, ValidationConfig::default()).expect("approach accepted");
    assert_eq!(traj.prepended(), 1);
    let start = traj.sample_joint(0.0);
    assert_eq!(start.q, q_now());
    assert_eq!(start.qd, JVec::<6>::zeros());
    // Point 0 is reached at rest at the end of the approach, then the client's motion runs.
    let t0 = traj.knot_times()[1];
    assert!(t0 >= ValidationConfig::default().approach_min_duration);
    assert!((traj.sample_joint(t0).q[0] - 0.5).abs() < 1e-12);
    assert!((traj.duration() - (t0 + 2.0)).abs() < 1e-12);
}

#[test]
fn start_within_tolerance_needs_no_approach() {
    let pts = vec![
        point(0.0, [0.005, 0.0, 0.0, 0.0, 0.0, 0.0]),
        point(2.0, [0.3, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ];
    let traj = validate(pts, reject_config()).unwrap();
    assert_eq!(traj.prepended(), 0);
    assert_eq!(traj.duration(), 2.0);
}

fn task_point(model: &SerialChain<6>, t: f64, q: [f64; 6]) -> TaskWaypoint {
    let pose = model.fk(&JVec::from_column_slice(&q));
    let p = pose.translation.vector;
    let r = pose.rotation;
    TaskWaypoint::new(t, [p[0], p[1], p[2]], [r.w, r.i, r.j, r.k])
}

#[test]
fn task_space_reachable_points_are_accepted_and_sampled_exactly() {
    let model = robot();
    let v = Validator::new(&model, *model.limits(), reject_config());
    let targets = [
        Q_NOW,
        [0.2, 0.8, -2.1, 0.1, 0.7, 0.1],
        [0.4, 0.9, -2.2, 0.2, 0.8, 0.2],
    ];
    let pts: Vec<TaskWaypoint> = targets
        .iter()
        .enumerate()
        .map(|(i, q)| task_point(&model, i as f64, *q))
        .collect();
    let traj = v
        .validate(9, &Waypoints::Task(pts.clone()), &q_now())
        .unwrap();
    for (i, p) in pts.iter().enumerate() {
        let Reference::Task(r) = traj.sample(i as f64) else {
            panic!()
        };
        assert!((r.pose.translation.vector - nalgebra::Vector3::from(p.position)).norm() < 1e-12);
        // The joint companion reaches the same pose (IK converged, continuous branch).
        let q = traj.sample_joint(i as f64).q;
        let fk = model.fk(&q);
        assert!((fk.translation.vector - r.pose.translation.vector).norm() < 1e-5);
        assert!((q - JVec::<6>::from_column_slice(&targets[i])).amax() < 1e-3);
    }
}

#[test]
fn task_space_rejections() {
    let model = robot();
    let v = Validator::new(&model, *model.limits(), reject_config());
    let mut pts = vec![
        task_point(&model, 0.0, Q_NOW),
        task_point(&model, 1.0, Q_NOW),
    ];
    pts[1].orientation = [0.5, 0.0, 0.0, 0.0];
    let e = v.validate(1, &Waypoints::Task(pts), &q_now()).unwrap_err();
    assert_eq!(e.to_string(), "point 1: orientation quaternion has norm 0.500000, expected a unit quaternion (tolerance 1e-3)");
    assert_eq!(e.code(), RejectCode::NotUnitQuaternion);

    let mut pts = vec![
        task_point(&model, 0.0, Q_NOW),
        task_point(&model, 1.0, Q_NOW),
    ];
    pts[1].position = [3.0, 0.0, 0.5]; // 3 m away: the PUMA reaches about 0.9 m
    let e = v.validate(1, &Waypoints::Task(pts), &q_now()).unwrap_err();
    assert_eq!(e.code(), RejectCode::Unreachable);
    assert!(
        e.to_string().starts_with("point 1: pose unreachable: inverse kinematics did not converge inside the joint limits (position error "),
        "{e}"
    );

    let mut pts = vec![
        task_point(&model, 0.0, Q_NOW),
        task_point(&model, 1.0, Q_NOW),
    ];
    pts[0].position[0] -= 0.05;
    let e = v.validate(1, &Waypoints::Task(pts), &q_now()).unwrap_err();
    assert_eq!(e.to_string(), "point 0: start pose is 0.050 m / 0.000 rad from the current pose (tolerance 0.002 m / 0.010 rad)");

    let mut pts = vec![
        task_point(&model, 0.0, Q_NOW),
        task_point(&model, 1.0, Q_NOW),
    ];
    pts[1].orientation[2] = f64::NAN;
    let e = v.validate(1, &Waypoints::Task(pts), &q_now()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 1: coordinate qy is NaN, not a finite number"
    );
}

#[test]
fn hundred_thousand_points_validate() {
    // 100 000 points, 100 s: a slow sine on every joint.
    let pts: Vec<JointWaypoint> = (0..100_000)
        .map(|i| {
            let t = i as f64 * 1e-3;
            let s = 0.2 * (1.0 - (2.0 * std::f64::consts::PI * t / 100.0).cos());
            point(t, [s, s, s, s, s, s])
        })
        .collect();
    let traj = validate(pts, reject_config()).unwrap();
    assert_eq!(traj.knot_count(), 100_000);
    assert!((traj.sample_joint(50.0).q[0] - (Q_NOW[0] + 0.4)).abs() < 1e-9);
}
