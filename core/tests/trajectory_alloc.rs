//! The executor allocates nothing per cycle: a counting global allocator around thousands of
//! cycles that exercise sampling (joint and task), preemption, hold, resume, cancel, re-anchor
//! and the tolerance checks. Trajectories are built (allocated) before counting starts, as the
//! control server does.

use armd_core::model::{puma560, JVec, RobotModel};
use armd_core::trajectory::{
    Executor, ExecutorConfig, TaskWaypoint, Trajectory, ValidationConfig, Validator, Waypoints,
};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn executor_cycles_do_not_allocate() {
    let model = puma560();
    let q0 = JVec::<6>::from_column_slice(&[0.0, 0.7, -2.0, 0.0, 0.6, 0.0]);
    let mut q1 = q0;
    q1[0] += 0.5;
    let a = Box::new(Trajectory::from_joint_points(1, &[(0.0, q0), (2.0, q1), (4.0, q0)]).unwrap());
    let b = Box::new(Trajectory::from_joint_points(2, &[(0.0, q0), (3.0, q1)]).unwrap());
    let pts: Vec<TaskWaypoint> = (0..=40)
        .map(|i| {
            let mut q = q0;
            q[0] += 0.01 * i as f64;
            let p = model.fk(&q);
            let r = p.rotation;
            TaskWaypoint::new(
                0.1 * i as f64,
                [p.translation.x, p.translation.y, p.translation.z],
                [r.w, r.i, r.j, r.k],
            )
        })
        .collect();
    let c = Box::new(
        Validator::new(&model, *model.limits(), ValidationConfig::default())
            .validate(3, &Waypoints::Task(pts), &q0)
            .unwrap(),
    );
    // A reference 1 rad away from the robot: trips the path tolerance (abort and hold).
    let mut far = q0;
    far[1] += 1.0;
    let d = Box::new(Trajectory::hold(4, far));
    let mut exec = Executor::new(ExecutorConfig::default(), model.limits().qdd_max, q0);
    exec.set_task_references(true);
    // Returned boxes are kept (not freed) while counting, as the loop hands them back.
    let mut returned = Vec::with_capacity(8);
    let (mut a, mut b, mut c, mut d) = (Some(a), Some(b), Some(c), Some(d));
    let mut q = q0;
    counting_alloc::reset();
    counting_alloc::start();
    for k in 0..12_000 {
        let t = k as f64 * 1e-3;
        match k {
            10 => returned.push(exec.start(&model, a.take().unwrap(), t)),
            1500 => exec.hold(t),
            2500 => exec.resume(t),
            3000 => returned.push(exec.start(&model, b.take().unwrap(), t)),
            3500 => exec.reanchor(&model, t, &q, &JVec::zeros()),
            4500 => exec.cancel(t),
            7000 => returned.push(exec.start(&model, c.take().unwrap(), t)),
            11_000 => returned.push(exec.start(&model, d.take().unwrap(), t)),
            _ => {}
        }
        let (out, finished) = exec.reference(&model, t, &q, &JVec::zeros());
        returned.push(finished);
        // Follow the joint reference exactly (a perfect plant), so no tolerance trips, until
        // the plant stalls at 11 000 and the far trajectory trips the path tolerance.
        let stalled = k >= 11_000;
        match out.reference {
            _ if stalled => {}
            armd_core::control::Reference::Joint(r) => q = r.q,
            armd_core::control::Reference::Task(_) => q = exec.desired_q(),
        }
        if returned.len() == returned.capacity() {
            returned.retain(|r| r.is_some());
        }
    }
    counting_alloc::stop();
    let n = counting_alloc::allocations() + counting_alloc::deallocations();
    assert_eq!(n, 0, "{n} allocations in 12 000 executor cycles");
    assert!(
        returned.iter().flatten().count() >= 2,
        "trajectories were handed back"
    );
    assert_eq!(
        exec.progress().abort_reason,
        armd_core::trajectory::AbortReason::PathTolerance
    );
}
