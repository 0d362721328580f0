//! Issue 9 §1: paths that are not finite, or that the loop cannot render, are rejected.
//!
//! The two inputs of the issue (a second point 1e-300 s after the first, 0.3 rad away on three
//! joints; a last point at 1e155 s) were accepted: the quintic segment divides by h^3..h^5
//! (underflow to 0 for tiny h, overflow to inf for huge h), and the limit checks of the form
//! `v < min || v > max` let the resulting NaN through. Now the segment durations are bounded
//! (`[trajectory] min_segment_duration`, `max_segment_duration`, `max_duration`), and, behind
//! those bounds, every coefficient and a bound of every segment's position, velocity and
//! acceleration is checked finite (the last two tests disable the duration bounds to show it).

use armd_core::control::Reference;
use armd_core::model::{puma560, JVec, JointLimits, RobotModel, SerialChain};
use armd_core::trajectory::{
    JointWaypoint, RejectCode, TaskWaypoint, Trajectory, TrajectoryError, ValidationConfig,
    Validator, Waypoints,
};

const Q_NOW: [f64; 6] = [0.0, 0.7, -2.0, 0.0, 0.6, 0.0];

fn q_now() -> JVec<6> {
    JVec::from_column_slice(&Q_NOW)
}

fn point(t: f64, dq: [f64; 6]) -> JointWaypoint {
    let q: Vec<f64> = (0..6).map(|j| Q_NOW[j] + dq[j]).collect();
    JointWaypoint::new(t, &q)
}

fn validate_with(
    limits: JointLimits<6>,
    config: ValidationConfig,
    points: Vec<JointWaypoint>,
) -> Result<Trajectory<6>, TrajectoryError> {
    let model = puma560();
    Validator::new(&model, limits, config).validate(1, &Waypoints::Joint(points), &q_now())
}

fn validate(points: Vec<JointWaypoint>) -> Result<Trajectory<6>, TrajectoryError> {
    validate_with(*puma560().limits(), ValidationConfig::default(), points)
}

/// The validator's guard rails removed: no duration bounds at all.
fn unbounded_durations() -> ValidationConfig {
    ValidationConfig {
        min_segment_duration: 0.0,
        max_segment_duration: f64::INFINITY,
        max_duration: f64::INFINITY,
        ..ValidationConfig::default()
    }
}

const STEP: [f64; 6] = [0.3, 0.3, 0.3, 0.0, 0.0, 0.0];

#[test]
fn regression_second_point_1e_300_s_after_the_first_0_3_rad_on_three_joints_is_rejected() {
    let e = validate(vec![point(0.0, [0.0; 6]), point(1e-300, STEP)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 1: the segment from point 0 lasts 1.000e-300 s, shorter than the minimum segment duration 0.001 s ([trajectory] min_segment_duration)"
    );
    assert_eq!(
        (e.code(), e.code().name(), e.point(), e.joint()),
        (
            RejectCode::SegmentTooShort,
            "segment_too_short",
            Some(1),
            None
        )
    );
    // One cycle is the shortest segment accepted (a rest-to-rest 0.3 rad step in 1 ms would
    // break the velocity limit, so a small step is used here).
    let small = [1e-6, 0.0, 0.0, 0.0, 0.0, 0.0];
    validate(vec![point(0.0, [0.0; 6]), point(1e-3, small)]).expect("one period is allowed");
    let e = validate(vec![point(0.0, [0.0; 6]), point(0.999e-3, small)]).unwrap_err();
    assert_eq!(e.code(), RejectCode::SegmentTooShort);
}

#[test]
fn regression_second_point_1e_300_s_is_not_finite_even_without_the_duration_bound() {
    let e = validate_with(
        *puma560().limits(),
        unbounded_durations(),
        vec![point(0.0, [0.0; 6]), point(1e-300, STEP)],
    )
    .unwrap_err();
    assert_eq!(e.code(), RejectCode::InterpolationNotFinite, "{e}");
    assert_eq!((e.point(), e.joint()), (Some(0), Some(1)));
    assert_eq!(
        e.to_string(),
        "point 0, joint 1: interpolated position is inf between points 0 and 1, not a finite number"
    );
}

#[test]
fn regression_last_point_at_1e155_s_is_rejected() {
    let e = validate(vec![
        point(0.0, [0.0; 6]),
        point(1.0, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
        point(1e155, [0.2, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ])
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 2: time 1.000e155 s is beyond the maximum trajectory duration 86400 s ([trajectory] max_duration)"
    );
    assert_eq!(
        (e.code(), e.code().name(), e.point()),
        (RejectCode::DurationTooLong, "duration_too_long", Some(2))
    );
    // Times above 1e155 s: h^2 overflows and the coefficients are NaN; without the bounds the
    // finiteness check still catches it.
    for t in [1e155, 1e200, f64::MAX] {
        let e = validate_with(
            *puma560().limits(),
            unbounded_durations(),
            vec![
                point(0.0, [0.0; 6]),
                point(t, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
            ],
        )
        .unwrap_err();
        assert_eq!(e.code(), RejectCode::InterpolationNotFinite, "t = {t}: {e}");
    }
}

#[test]
fn a_segment_longer_than_the_maximum_is_rejected() {
    let config = ValidationConfig {
        max_segment_duration: 10.0,
        max_duration: 100.0,
        ..ValidationConfig::default()
    };
    let e = validate_with(
        *puma560().limits(),
        config,
        vec![
            point(0.0, [0.0; 6]),
            point(5.0, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
            point(15.5, [0.2, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ],
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 2: the segment from point 1 lasts 10.500 s, longer than the maximum segment duration 10 s ([trajectory] max_segment_duration)"
    );
    assert_eq!(e.code(), RejectCode::SegmentTooLong);
}

#[test]
fn the_approach_segment_is_bounded_too() {
    // A far start with slow limits needs a long approach: 1 rad at 0.5 * 0.01 rad/s.
    let mut limits = *puma560().limits();
    limits.qd_max = JVec::repeat(0.01);
    let config = ValidationConfig {
        max_segment_duration: 60.0,
        ..ValidationConfig::default()
    };
    let e = validate_with(
        limits,
        config,
        vec![
            point(0.0, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            point(30.0, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ],
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 0: the approach segment before it lasts 375.000 s, longer than the maximum segment duration 60 s ([trajectory] max_segment_duration)"
    );
}

#[test]
fn huge_given_velocities_on_a_robot_without_limits_are_not_finite_not_accepted() {
    // No velocity limits to catch 1e308 rad/s at a waypoint: the interpolation overflows.
    let mut limits = *puma560().limits();
    limits.qd_max = JVec::repeat(f64::INFINITY);
    limits.qdd_max = JVec::repeat(f64::INFINITY);
    let mut pts = vec![
        point(0.0, [0.0; 6]),
        point(1.0, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
        point(2.0, [0.2, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ];
    for (i, p) in pts.iter_mut().enumerate() {
        let mut qd = [0.0; 8];
        if i == 1 {
            qd[2] = 1e308;
        }
        p.qd = Some(qd);
    }
    let e = validate_with(limits, ValidationConfig::default(), pts).unwrap_err();
    assert_eq!(e.code(), RejectCode::InterpolationNotFinite, "{e}");
    assert_eq!((e.point(), e.joint()), (Some(0), Some(3)));
}

#[test]
fn huge_task_velocities_are_not_finite_not_accepted() {
    let model: SerialChain<6> = puma560();
    let pose = model.fk(&q_now());
    let (p, r) = (pose.translation.vector, pose.rotation);
    let mut pts: Vec<TaskWaypoint> = (0..3)
        .map(|i| TaskWaypoint::new(i as f64, [p[0], p[1], p[2]], [r.w, r.i, r.j, r.k]))
        .collect();
    for (i, w) in pts.iter_mut().enumerate() {
        w.velocity = Some(if i == 1 { [0.0, 1e306, 0.0] } else { [0.0; 3] });
    }
    let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
    let e = v.validate(1, &Waypoints::Task(pts), &q_now()).unwrap_err();
    assert_eq!(e.code(), RejectCode::InterpolationNotFinite, "{e}");
    assert_eq!((e.point(), e.joint()), (Some(0), Some(2)));
}

#[test]
fn limit_messages_print_huge_values_compactly() {
    // 1e308 used to print as 309 digits.
    let mut pts = vec![point(0.0, [0.0; 6]), point(1.0, [0.0; 6])];
    pts[1].q[1] = 1e308;
    let e = validate(pts).unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 1, joint 2: position 1.000e308 rad beyond limit [-0.785, 3.927]"
    );
}

#[test]
fn sampling_at_a_nan_time_stands_at_the_start_instead_of_panicking() {
    let traj = validate(vec![
        point(0.0, [0.0; 6]),
        point(1.0, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ])
    .unwrap();
    let r = traj.sample_joint(f64::NAN);
    assert_eq!((r.q, r.qd), (q_now(), JVec::zeros()));
    let model = puma560();
    let pose = model.fk(&q_now());
    let (p, o) = (pose.translation.vector, pose.rotation);
    let pts: Vec<TaskWaypoint> = (0..3)
        .map(|i| {
            TaskWaypoint::new(
                i as f64,
                [p[0] + 0.01 * i as f64, p[1], p[2]],
                [o.w, o.i, o.j, o.k],
            )
        })
        .collect();
    let task = Validator::new(&model, *model.limits(), ValidationConfig::default())
        .validate(2, &Waypoints::Task(pts), &q_now())
        .unwrap();
    let Reference::Task(t) = task.sample(f64::NAN) else {
        panic!("task reference expected")
    };
    assert!((t.pose.translation.vector - p).norm() < 1e-9);
}

#[test]
fn the_plain_constructor_refuses_an_overflowing_segment_too() {
    let q1 = q_now() + JVec::<6>::from_column_slice(&STEP);
    let e = Trajectory::<6>::from_joint_points(1, &[(0.0, q_now()), (1e-300, q1)]).unwrap_err();
    assert_eq!(e, armd_core::trajectory::BuildError::NotFinite(1));
    Trajectory::<6>::from_joint_points(1, &[(0.0, q_now()), (1.0, q1)]).unwrap();
}
