//! Issue 16 §1: task-space trajectories may declare `reach = "boundary"`. Poses beyond the
//! workspace are then accepted, the validator reports where and how far outside they are,
//! the limits are checked on the reachable projection (the stretched arm the hybrid
//! controller drives to), the executor's tolerances apply to that projection, the status
//! reports the residual to the commanded goal separately, and the arm holds at the
//! projection afterwards. `strict` (the default) is unchanged.

use armd_core::control::Reference;
use armd_core::model::{puma560, RobotModel, SerialChain};
use armd_core::scenario::{quintic, scenario, Segment};
use armd_core::trajectory::{
    parse_trajectory_reach, task_csv, Executor, ExecutorConfig, ReachPolicy, RejectCode,
    TaskWaypoint, TrajectoryState, ValidationConfig, Validator, Waypoints,
};
use armd_core::wire::{decode_reach, encode_header};

/// The Fig. 4 line of `tan2004-boundary` to x = `x_end`, over `t1` s (quintic timing), as
/// task waypoints every 10 ms.
fn line(m: &SerialChain<6>, x_end: f64, t1: f64) -> (Vec<TaskWaypoint>, armd_core::model::JVec<6>) {
    let sc = scenario("tan2004-boundary", m).unwrap();
    let Some(Segment::Line { start, end, .. }) = sc.path.segments().first().copied() else {
        panic!("not a line");
    };
    let mut end = end;
    end.translation.vector.x = x_end;
    let d = end.translation.vector - start.translation.vector;
    let r = start.rotation;
    let n = (t1 / 0.01).round() as usize;
    let pts = (0..=n)
        .map(|i| {
            let t = t1 * i as f64 / n as f64;
            let (s, _, _) = quintic(t, 0.0, t1);
            let p = start.translation.vector + d * s;
            TaskWaypoint::new(t, [p.x, p.y, p.z], [r.w, r.i, r.j, r.k])
        })
        .collect();
    (pts, sc.q0)
}

fn validator(m: &SerialChain<6>) -> Validator<'_, 6> {
    Validator::new(m, *m.limits(), ValidationConfig::default())
}

#[test]
fn strict_rejects_the_papers_line_and_boundary_accepts_it_reporting_the_points_outside() {
    let m = puma560();
    let (pts, q0) = line(&m, 0.9, 4.0);
    let w = Waypoints::Task(pts.clone());
    let v = validator(&m);
    let e = v.validate(1, &w, &q0).unwrap_err();
    assert_eq!(e.code(), RejectCode::Unreachable);
    let traj = v
        .validate_with_reach(1, &w, &q0, ReachPolicy::Boundary)
        .expect("accepted under reach = boundary");
    let b = *traj.boundary_reach().unwrap();
    // Strict fails at exactly the first point boundary reports outside.
    assert!(
        e.to_string().starts_with(&format!(
            "point {}: pose unreachable: inverse kinematics did not converge",
            b.first_unreachable
        )),
        "{e} / {b:?}"
    );
    // Every point from there on is outside (the line leaves the workspace once); the largest
    // distance is at the goal, 0.083 m (|goal - shoulder| - reach, docs/tan2004.md).
    assert_eq!(b.unreachable_points, pts.len() - b.first_unreachable);
    assert_eq!(b.max_distance_point, pts.len() - 1);
    assert_eq!(b.max_distance_m, b.goal_distance_m);
    let goal = nalgebra::Vector3::from(pts.last().unwrap().position);
    let best = armd_core::scenario::tan2004::boundary_geometric_minimum(&m, &goal);
    assert!(
        (b.goal_distance_m - best).abs() < 0.005,
        "{} vs {best}",
        b.goal_distance_m
    );
    // The projection is the stretched arm (gamma_b = 0), within the joint limits.
    let q = traj.goal_joint();
    assert!(m.singular_conditions(&q).values[0].abs() < 0.01);
    let l = m.limits();
    assert!((0..6).all(|j| q[j] >= l.q_min[j] && q[j] <= l.q_max[j]));
    assert_eq!(
        b.to_string(),
        format!(
            "reach = boundary: {} points beyond the workspace from point {}; largest distance outside {:.4} m at point {}; the goal is {:.4} m outside (its reachable projection is the goal the executor's tolerance applies to)",
            b.unreachable_points,
            b.first_unreachable,
            b.max_distance_m,
            b.max_distance_point,
            b.goal_distance_m
        )
    );
    assert!(
        b.to_string().contains("largest distance outside 0.08"),
        "{b}"
    );
    // A reachable line under boundary is an ordinary trajectory.
    let (inside, q0) = line(&m, 0.78, 4.0);
    let t = v
        .validate_with_reach(2, &Waypoints::Task(inside), &q0, ReachPolicy::Boundary)
        .unwrap();
    assert!(t.boundary_reach().is_none());
}

#[test]
fn boundary_checks_the_limits_on_the_projection() {
    // The same line in 0.4 s: the commanded poses are fine as poses, but the stretched arm
    // cannot follow them within the joint velocity limits; the rejection names the limit.
    let m = puma560();
    let (pts, q0) = line(&m, 0.9, 0.4);
    let e = validator(&m)
        .validate_with_reach(1, &Waypoints::Task(pts), &q0, ReachPolicy::Boundary)
        .unwrap_err();
    assert!(
        matches!(
            e.code(),
            RejectCode::VelocityLimit | RejectCode::AccelerationLimit
        ),
        "{e}"
    );
}

#[test]
fn boundary_is_for_task_space_only() {
    let m = puma560();
    let sc = scenario("tan2004-boundary", &m).unwrap();
    let w = Waypoints::Joint(vec![armd_core::trajectory::JointWaypoint::new(
        0.0,
        sc.q0.as_slice(),
    )]);
    let e = validator(&m)
        .validate_with_reach(1, &w, &sc.q0, ReachPolicy::Boundary)
        .unwrap_err();
    assert_eq!(e.code(), RejectCode::Malformed);
    assert_eq!(
        e.to_string(),
        "reach = boundary applies to task-space trajectories only (joint positions are always reachable)"
    );
}

#[test]
fn the_executor_applies_the_goal_tolerance_to_the_projection_and_reports_the_residual() {
    let m = puma560();
    let (pts, q0) = line(&m, 0.9, 4.0);
    let traj = validator(&m)
        .validate_with_reach(7, &Waypoints::Task(pts.clone()), &q0, ReachPolicy::Boundary)
        .unwrap();
    let outside = traj.boundary_reach().unwrap().goal_distance_m;
    let projection_goal = m.fk(&traj.goal_joint());
    let commanded_goal = nalgebra::Vector3::from(pts.last().unwrap().position);
    let mut exec = Executor::new(ExecutorConfig::default(), m.limits().qdd_max, q0);
    exec.set_task_references(true);
    exec.start(&m, Box::new(traj.clone()), 0.0);
    // An arm that follows the projection exactly (what the hybrid controller does at joint
    // level): never out of tolerance, succeeds, though 83 mm from the commanded goal.
    let mut t = 0.0;
    let mut last = None;
    while t < 7.0 {
        let q = traj.sample_joint(t).q;
        let (out, _) = exec.reference(&m, t, &q, &nalgebra::SVector::zeros());
        // The controller gets the commanded (unreachable) line and goal.
        if let Reference::Task(g) = out.goal {
            if out.progress.state == TrajectoryState::Executing {
                assert!((g.pose.translation.vector - commanded_goal).norm() < 1e-9);
            }
        }
        assert!(
            out.progress.tracking_error < 1e-6,
            "t = {t}: {}",
            out.progress.tracking_error
        );
        assert!(out.progress.beyond_reach);
        last = Some(out);
        if out.progress.state != TrajectoryState::Executing {
            break;
        }
        t += 0.001;
    }
    let out = last.unwrap();
    assert_eq!(
        out.progress.state,
        TrajectoryState::Succeeded,
        "{:?}",
        out.progress
    );
    assert!(t < 4.01, "succeeded at {t}");
    assert!((out.progress.goal_residual - outside).abs() < 1e-9);
    // It holds at the projection, never at the pose out of reach.
    let (hold, _) = exec.reference(&m, t + 0.5, &traj.goal_joint(), &nalgebra::SVector::zeros());
    let Reference::Task(h) = hold.reference else {
        panic!("task hold expected");
    };
    assert!((h.pose.translation.vector - projection_goal.translation.vector).norm() < 1e-12);
    assert!((hold.progress.goal_residual - outside).abs() < 1e-9);

    // The same motion under strict semantics (tolerance against the commanded pose) would
    // have aborted: the commanded line is 83 mm away at the end.
    assert!(outside > ExecutorConfig::default().goal_tolerance_m);
}

#[test]
fn files_declare_the_reach_and_bad_declarations_are_refused() {
    let pts = vec![TaskWaypoint::new(
        0.0,
        [0.5, 0.1, 0.4],
        [1.0, 0.0, 0.0, 0.0],
    )];
    let csv = task_csv(&pts);
    let (_, r) = parse_trajectory_reach(csv.as_bytes(), None).unwrap();
    assert_eq!(r, ReachPolicy::Strict);
    let (w, r) =
        parse_trajectory_reach(format!("# reach = boundary\n{csv}").as_bytes(), None).unwrap();
    assert_eq!(r, ReachPolicy::Boundary);
    assert_eq!(w, Waypoints::Task(pts.clone()));
    let e = parse_trajectory_reach(format!("# reach = far\n{csv}").as_bytes(), None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 1: reach `far` is neither `strict` nor `boundary`"
    );
    let e = parse_trajectory_reach(
        format!("# reach = boundary\n{csv}# reach = strict\n").as_bytes(),
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .ends_with("reach declared again (first on line 1)"),
        "{e}"
    );
    let json = r#"{"space": "task", "reach": "boundary", "points": [{"t": 0.0, "position": [0.5, 0.1, 0.4], "orientation": [1, 0, 0, 0]}]}"#;
    let (w, r) = parse_trajectory_reach(json.as_bytes(), None).unwrap();
    assert_eq!(r, ReachPolicy::Boundary);
    assert_eq!(w, Waypoints::Task(pts));
    let e = parse_trajectory_reach(json.replace("boundary", "far").as_bytes(), None).unwrap_err();
    assert_eq!(
        e.to_string(),
        "JSON: reach `far` is neither `strict` nor `boundary`"
    );
    // On the wire: the former reserved header byte, strict by default.
    let w = Waypoints::Task(vec![TaskWaypoint::new(
        0.0,
        [0.5, 0.1, 0.4],
        [1.0, 0.0, 0.0, 0.0],
    )]);
    assert_eq!(
        decode_reach(&encode_header(&w)).unwrap(),
        ReachPolicy::Strict
    );
}
