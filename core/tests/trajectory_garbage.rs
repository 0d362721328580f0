//! Property test: random garbage fed to the parser and the validator never panics, and every
//! trajectory the validator accepts is valid (finite, inside position/velocity/acceleration
//! limits everywhere along the interpolated path, starting at the current position or within
//! tolerance of it, ending at rest). Nothing invalid can reach the loop.
//!
//! Times include the extremes of issue 9 §1 (a point 1e-300 s after the previous one, points
//! at 1e155 s and beyond, sub-period and hour-long segments); accepted trajectories are also
//! sampled at extreme times.

use armd_core::control::Reference;
use armd_core::model::{puma560, JVec, RobotModel, SerialChain};
use armd_core::trajectory::{
    parse_trajectory, JointWaypoint, StartPolicy, TaskWaypoint, Trajectory, ValidationConfig,
    Validator, Waypoints,
};
use armd_core::wire::{decode_trajectory, ControlPoint, ControlRequestHeader};
use proptest::prelude::*;

const Q_NOW: [f64; 6] = [0.0, 0.7, -2.0, 0.0, 0.6, 0.0];

/// Mostly plausible numbers, with NaN, infinities, huge and tiny values mixed in.
fn number(centre: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        80 => (centre - 0.15)..(centre + 0.15),
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => prop_oneof![Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e308), Just(-1e-320), Just(0.0)],
    ]
}

fn maybe_values(n: usize) -> impl Strategy<Value = Option<[f64; 8]>> {
    prop_oneof![
        12 => Just(None),
        2 => Just(Some([0.0; 8])),
        1 => prop::collection::vec(number(0.0), n).prop_map(|v| {
            let mut a = [0.0; 8];
            a[..v.len()].copy_from_slice(&v);
            Some(a)
        }),
    ]
}

/// Time step, joint count, positions, velocities, accelerations of one raw point.
type RawPoint = (f64, usize, Vec<f64>, Option<[f64; 8]>, Option<[f64; 8]>);

/// Time steps: mostly ordinary, sometimes extreme (see the module docs). Steps of 10 s or
/// more are taken as absolute times.
fn time_step() -> impl Strategy<Value = f64> {
    prop_oneof![
        30 => 0.3f64..1.5,
        1 => any::<f64>(),
        1 => Just(0.0),
        1 => Just(1e-300),
        1 => 1e-9f64..2e-3,
        1 => prop_oneof![Just(1e155), Just(1e200), Just(f64::MAX), 1e3f64..1e7],
    ]
}

fn joint_point() -> impl Strategy<Value = RawPoint> {
    (time_step(), prop_oneof![30 => Just(6usize), 1 => 0usize..9]).prop_flat_map(|(dt, dof)| {
        let q = (0..dof.min(8))
            .map(|j| number(Q_NOW.get(j).copied().unwrap_or(0.0)))
            .collect::<Vec<_>>();
        (
            Just(dt),
            Just(dof),
            q,
            maybe_values(dof.min(8)),
            maybe_values(dof.min(8)),
        )
    })
}

fn joint_waypoints() -> impl Strategy<Value = Vec<JointWaypoint>> {
    prop::collection::vec(joint_point(), 0..10).prop_map(|raw| {
        let mut t = 0.0;
        raw.into_iter()
            .map(|(dt, dof, q, qd, qdd)| {
                // Times mostly increasing (cumulative), sometimes garbage.
                t = if dt.is_finite() && dt.abs() < 10.0 {
                    t + dt
                } else {
                    dt
                };
                let mut p = JointWaypoint::new(t, &q);
                p.dof = dof;
                p.qd = qd;
                p.qdd = qdd;
                p
            })
            .collect()
    })
}

fn task_waypoints(model: SerialChain<6>) -> impl Strategy<Value = Vec<TaskWaypoint>> {
    let home = model.fk(&JVec::from_column_slice(&Q_NOW));
    let p0 = home.translation.vector;
    let r0 = home.rotation;
    prop::collection::vec(
        (
            0.3f64..1.5,
            number(p0[0]),
            number(p0[1]),
            number(p0[2]),
            prop_oneof![12 => Just([r0.w, r0.i, r0.j, r0.k]), 1 => [number(0.5), number(0.5), number(0.5), number(0.5)]],
        ),
        0..6,
    )
    .prop_map(|raw| {
        let mut t = 0.0;
        raw.into_iter()
            .map(|(dt, x, y, z, o)| {
                t += dt;
                TaskWaypoint::new(t, [x, y, z], o)
            })
            .collect()
    })
}

/// Everything the loop may rely on, checked on an accepted trajectory.
fn assert_valid(model: &SerialChain<6>, traj: &Trajectory<6>, config: &ValidationConfig) {
    let l = model.limits();
    let q_now = JVec::<6>::from_column_slice(&Q_NOW);
    let times = traj.knot_times();
    assert!(times.iter().all(|t| t.is_finite() && *t >= 0.0));
    assert!(times.windows(2).all(|w| w[1] > w[0]));
    let slack = 1e-6;
    let check = |t: f64| {
        let r = traj.sample_joint(t);
        for j in 0..6 {
            assert!(
                r.q[j].is_finite() && r.qd[j].is_finite() && r.qdd[j].is_finite(),
                "non-finite at t={t:e}"
            );
            assert!(
                r.q[j] >= l.q_min[j] - slack && r.q[j] <= l.q_max[j] + slack,
                "joint {} position {} at t={t:e}",
                j + 1,
                r.q[j]
            );
            assert!(
                r.qd[j].abs() <= l.qd_max[j] * (1.0 + slack),
                "joint {} velocity {} at t={t:e}",
                j + 1,
                r.qd[j]
            );
            assert!(
                r.qdd[j].abs() <= l.qdd_max[j] * (1.0 + slack),
                "joint {} acceleration {} at t={t:e}",
                j + 1,
                r.qdd[j]
            );
        }
        if let Reference::Task(task) = traj.sample(t) {
            assert!(task.pose.translation.vector.iter().all(|v| v.is_finite()));
            assert!(task
                .twist
                .iter()
                .chain(task.accel.iter())
                .all(|v| v.is_finite()));
        }
    };
    for w in times.windows(2) {
        for k in 0..=20 {
            check(w[0] + (w[1] - w[0]) * k as f64 / 20.0);
        }
    }
    check(0.0);
    check(traj.duration() + 1.0);
    for t in [1e-300, 1e-9, 1e155, f64::MAX, f64::INFINITY, f64::NAN] {
        check(t);
    }
    let start = traj.sample_joint(0.0);
    assert!((start.q - q_now).amax() <= config.start_tolerance.max(1e-3) || traj.prepended() == 1);
    let end = traj.sample_joint(traj.duration());
    assert_eq!(end.qd, JVec::<6>::zeros());
}

/// Two or three points near the current position, at times drawn from extreme sets.
fn extreme_time_points() -> impl Strategy<Value = Vec<JointWaypoint>> {
    let time = prop_oneof![
        Just(0.0),
        Just(1e-300),
        Just(5e-324),
        Just(1e-12),
        Just(9.99e-4),
        Just(1e-3),
        Just(0.5),
        Just(3600.0),
        Just(86_400.0),
        Just(1e155),
        Just(1e300),
        Just(f64::MAX),
    ];
    prop::collection::vec(
        (
            time,
            prop::collection::vec(prop_oneof![3 => Just(0.0), 1 => -0.3f64..0.3], 6),
        ),
        2..4,
    )
    .prop_map(|raw| {
        let mut t = 0.0;
        raw.into_iter()
            .map(|(dt, dq)| {
                // Cumulative where that still increases the time, absolute otherwise.
                t = if t + dt > t { t + dt } else { dt };
                let q: Vec<f64> = (0..6).map(|j| Q_NOW[j] + dq[j]).collect();
                JointWaypoint::new(t, &q)
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn regression_extreme_times_accepted_is_finite_and_within_limits(pts in extreme_time_points(), approach in any::<bool>()) {
        let model = puma560();
        let config = ValidationConfig {
            start_policy: if approach { StartPolicy::Approach } else { StartPolicy::Reject },
            start_tolerance: 0.35,
            ..ValidationConfig::default()
        };
        let v = Validator::new(&model, *model.limits(), config);
        if let Ok(traj) = v.validate(1, &Waypoints::Joint(pts.clone()), &JVec::from_column_slice(&Q_NOW)) {
            assert_valid(&model, &traj, &config);
            let h = traj.knot_times().windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
            prop_assert!(h >= config.min_segment_duration * (1.0 - 1e-6), "segment of {h} s accepted: {pts:?}");
            prop_assert!(traj.duration() <= config.max_duration);
        }
    }

    #[test]
    fn joint_garbage_never_panics_and_accepted_is_valid(pts in joint_waypoints(), approach in any::<bool>()) {
        let model = puma560();
        let config = ValidationConfig {
            start_policy: if approach { StartPolicy::Approach } else { StartPolicy::Reject },
            start_tolerance: 0.35,
            ..ValidationConfig::default()
        };
        let v = Validator::new(&model, *model.limits(), config);
        if let Ok(traj) = v.validate(1, &Waypoints::Joint(pts), &JVec::from_column_slice(&Q_NOW)) {
            assert_valid(&model, &traj, &config);
        }
    }

    #[test]
    fn task_garbage_never_panics_and_accepted_is_valid(pts in task_waypoints(puma560()), approach in any::<bool>()) {
        let model = puma560();
        let config = ValidationConfig {
            start_policy: if approach { StartPolicy::Approach } else { StartPolicy::Reject },
            start_tolerance_m: 0.3,
            start_tolerance_rad: 3.2,
            start_tolerance: 10.0,
            ..ValidationConfig::default()
        };
        let v = Validator::new(&model, *model.limits(), config);
        if let Ok(traj) = v.validate(1, &Waypoints::Task(pts), &JVec::from_column_slice(&Q_NOW)) {
            assert_valid(&model, &traj, &config);
        }
    }

    #[test]
    fn byte_garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let model = puma560();
        let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
        if let Ok(w) = parse_trajectory(&bytes, None) {
            let _ = v.validate(1, &w, &JVec::from_column_slice(&Q_NOW));
        }
    }

    #[test]
    fn csv_shaped_garbage_never_panics(rows in prop::collection::vec(prop::collection::vec("[-0-9.eEnaNif,x ]{0,8}", 0..9), 0..8),
                                       header in prop_oneof![Just("t,q1,q2,q3,q4,q5,q6"), Just("t,x,y,z,qw,qx,qy,qz"), Just("t,q1,qd1"), Just("q1,t"),
                                                         Just("t,q1,q2,q3,q4,q5,q6,q1"), Just("t,q1,q2,q3,q4,q5,q6,extra"), Just("T,Q1,Q2,Q3,Q4,Q5,Q6,QD1,QD2,QD3,QD4,QD5,QD6")]) {
        let model = puma560();
        let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
        let mut text = format!("{header}\n");
        for r in rows {
            text.push_str(&r.join(","));
            text.push('\n');
        }
        if let Ok(w) = parse_trajectory(text.as_bytes(), None) {
            if let Ok(traj) = v.validate(1, &w, &JVec::from_column_slice(&Q_NOW)) {
                assert_valid(&model, &traj, v.config());
            }
        }
    }

    #[test]
    fn wire_garbage_never_panics(dof in any::<u32>(), space in any::<u8>(), first in any::<u8>(), second in any::<u8>(),
                                 values in prop::collection::vec(any::<f64>(), 0..(25 * 6))) {
        let model = puma560();
        let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
        let h = ControlRequestHeader { dof: dof % 12, space: space % 3, has_first: first % 2, has_second: second % 2, ..Default::default() };
        let points: Vec<ControlPoint> = values
            .chunks(25)
            .map(|c| {
                let mut p = ControlPoint { t: c[0], ..Default::default() };
                for (k, x) in c[1..].iter().enumerate() {
                    match k / 8 {
                        0 => p.values[k % 8] = *x,
                        1 => p.first[k % 8] = *x,
                        _ => p.second[k % 8] = *x,
                    }
                }
                p
            })
            .collect();
        if let Ok(w) = decode_trajectory(&h, &points) {
            if let Ok(traj) = v.validate(1, &w, &JVec::from_column_slice(&Q_NOW)) {
                assert_valid(&model, &traj, v.config());
            }
        }
    }
}
