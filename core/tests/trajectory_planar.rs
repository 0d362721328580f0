//! Planar task-space trajectories (`t,x,y`, issue 14 §4): accepted on elbow2 and followed
//! exactly by the task reference, refused outside the workspace annulus |l1 - l2| <= r <=
//! l1 + l2 with the first point outside named (index, time, position, radius, bound), and
//! refused with a clear message on a robot whose task space is not the x-y plane (and a 3-D
//! task trajectory on elbow2).

use armd_core::control::Reference;
use armd_core::model::{elbow2, puma560, JVec, RobotModel};
use armd_core::trajectory::{
    PlanarWaypoint, RejectCode, StartPolicy, TaskWaypoint, ValidationConfig, Validator, Waypoints,
};

/// elbow2's circle start pose: end effector at (1, 1) m.
fn q_now() -> JVec<2> {
    JVec::<2>::new(0.0, std::f64::consts::FRAC_PI_2)
}

fn reject() -> ValidationConfig {
    ValidationConfig {
        start_policy: StartPolicy::Reject,
        ..ValidationConfig::default()
    }
}

fn line(to: [f64; 2]) -> Vec<PlanarWaypoint> {
    vec![
        PlanarWaypoint::new(0.0, [1.0, 1.0]),
        PlanarWaypoint::new(1.0, [(1.0 + to[0]) / 2.0, (1.0 + to[1]) / 2.0]),
        PlanarWaypoint::new(2.0, to),
    ]
}

#[test]
fn a_reachable_planar_line_is_accepted_and_sampled_exactly() {
    let model = elbow2();
    let v = Validator::new(&model, *model.limits(), reject());
    let pts = line([1.3, 0.7]);
    let traj = v
        .validate(3, &Waypoints::Planar(pts.clone()), &q_now())
        .unwrap();
    for (i, p) in pts.iter().enumerate() {
        let Reference::Task(r) = traj.sample(i as f64) else {
            panic!("not a task reference")
        };
        let x = r.pose.translation.vector;
        assert!((x[0] - p.position[0]).abs() < 1e-12 && (x[1] - p.position[1]).abs() < 1e-12);
        assert_eq!(x[2], 0.0);
        // The joint companion (IK) reaches the same point.
        let fk = model.fk(&traj.sample_joint(i as f64).q).translation.vector;
        assert!((fk - x).norm() < 1e-5, "{fk} vs {x}");
    }
}

#[test]
fn the_first_point_outside_the_workspace_is_named_with_the_bound() {
    let model = elbow2();
    let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
    let mut pts = line([1.5, 1.4]);
    pts.push(PlanarWaypoint::new(3.0, [2.5, 0.0]));
    let e = v
        .validate(1, &Waypoints::Planar(pts), &q_now())
        .unwrap_err();
    assert_eq!(e.code(), RejectCode::Unreachable);
    assert_eq!(e.point(), Some(2));
    assert_eq!(
        e.to_string(),
        "point 2: pose unreachable: (x, y) = (1.500, 1.400) m at t = 2.000 s is 2.052 m from \
         joint 1's axis at (0.000, 0.000) m, farther than the outer radius 2.000 m of elbow2's \
         workspace (0.000 m <= r <= 2.000 m)"
    );
}

#[test]
fn the_inner_bound_is_named_for_an_arm_with_unequal_links() {
    // ddarm's links differ: a point at its base is inside the hole.
    let model = armd_core::model::ddarm();
    let w = armd_core::trajectory::PlanarWorkspace::of(&model).unwrap();
    assert!(w.inner_radius > 0.0, "{w:?}");
    let q = armd_core::model::default_pose(&model);
    let x = model.fk(&q).translation.vector;
    let pts = vec![
        PlanarWaypoint::new(0.0, [x[0], x[1]]),
        PlanarWaypoint::new(1.0, [w.center[0], w.center[1]]),
    ];
    let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
    let e = v.validate(1, &Waypoints::Planar(pts), &q).unwrap_err();
    assert_eq!(e.point(), Some(1));
    let text = e.to_string();
    assert!(
        text.contains("nearer than the inner radius") && text.contains("of ddarm's workspace"),
        "{text}"
    );
}

#[test]
fn planar_and_spatial_trajectories_are_refused_on_the_wrong_robot() {
    let puma = puma560();
    let v = Validator::new(&puma, *puma.limits(), ValidationConfig::default());
    let q = armd_core::model::default_pose(&puma);
    let e = v
        .validate(1, &Waypoints::Planar(line([0.5, 0.5])), &q)
        .unwrap_err();
    assert_eq!(e.code(), RejectCode::UnsupportedSpace);
    assert_eq!(
        e.to_string(),
        "a planar (x, y) trajectory was sent to puma560, whose task space is the 6-D pose: send \
         a task trajectory (t,x,y,z,qw,qx,qy,qz) or a joint one"
    );

    let model = elbow2();
    let v = Validator::new(&model, *model.limits(), ValidationConfig::default());
    let pts = vec![
        TaskWaypoint::new(0.0, [1.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]),
        TaskWaypoint::new(1.0, [1.2, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]),
    ];
    let e = v.validate(1, &Waypoints::Task(pts), &q_now()).unwrap_err();
    assert_eq!(e.code(), RejectCode::UnsupportedSpace);
    assert_eq!(
        e.to_string(),
        "a 3-D task trajectory (x, y, z, orientation) was sent to elbow2, whose task space is \
         the x-y plane: send a planar trajectory (CSV t,x,y or JSON \"space\": \"planar\") or a \
         joint one"
    );
}

#[test]
fn planar_points_go_through_the_task_checks() {
    let model = elbow2();
    let v = Validator::new(&model, *model.limits(), reject());
    let mut pts = line([1.3, 0.7]);
    pts[1].position[1] = f64::NAN;
    let e = v
        .validate(1, &Waypoints::Planar(pts), &q_now())
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 1: coordinate y is NaN, not a finite number"
    );
    let mut pts = line([1.3, 0.7]);
    pts[0].position[0] = 1.05;
    let e = v
        .validate(1, &Waypoints::Planar(pts), &q_now())
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "point 0: start pose is 0.050 m / 0.000 rad from the current pose (tolerance 0.002 m / 0.010 rad)"
    );
}

#[test]
fn planar_waypoints_survive_the_wire() {
    let mut pts = line([1.3, 0.7]);
    for p in &mut pts {
        p.velocity = Some([0.0, 0.0]);
    }
    pts[1].velocity = Some([0.3, -0.3]);
    let w = Waypoints::Planar(pts);
    let (h, points) = armd_core::wire::encode_trajectory(&w);
    assert_eq!((h.space, h.dof, h.has_first, h.has_second), (2, 2, 1, 0));
    assert_eq!(armd_core::wire::decode_trajectory(&h, &points).unwrap(), w);
}
