//! One step of each HyRiSo passivity law on `hyriso` (the HY1a start, on the circle), with
//! the regressor alone and the project's joint computed-torque step on the same robot
//! measured in the same run as the baseline; each law also with the subtasks (HY2's two
//! obstacles near the body, so that their barriers are active, and the joint-limit product)
//! and with the published damping as sampled (`explicit`, no M(q) solve) for comparison.

use armd_core::control::hyriso::regressor::HyrisoRegressor;
use armd_core::control::hyriso::{
    HyrisoPassivity, JointLimitBarrier, JointLimitForm, PassivityLaw, PassivityParams,
    PointObstacle, SampledDamping, SubtaskSet,
};
use armd_core::control::{
    ControlInput, Controller, JointComputedTorque, JointGains, JointReference, Reference,
    TaskReference,
};
use armd_core::model::{hyriso, HyrisoParams, JVec};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Translation3, Vector2, Vector6};
use std::hint::black_box;

const Q0: [f64; 6] = [-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335];

fn input(reference: Reference<6>) -> ControlInput<6> {
    ControlInput {
        t: 1.0,
        dt: 1e-3,
        q: JVec::<6>::from(Q0),
        qd: JVec::<6>::from([0.05, -0.1, 0.08, 0.1, -0.05, 0.04]),
        tau_measured: JVec::zeros(),
        wrench: Vector6::zeros(),
        reference,
        goal: reference,
    }
}

fn bench_hyriso(c: &mut Criterion) {
    let m = hyriso();
    let nominal = HyrisoParams::nominal();
    let mut group = c.benchmark_group("hyriso_step");
    let task = Reference::Task(TaskReference {
        pose: Isometry3::from_parts(Translation3::new(0.55, 0.25, 0.0), Default::default()),
        twist: Vector6::new(0.0, 0.126, 0.0, 0.0, 0.0, 0.0),
        accel: Vector6::new(-0.158, 0.0, 0.0, 0.0, 0.0, 0.0),
    });
    // Obstacles inside R of joint 3 and of segment 4's chord midpoint at Q0 (the barriers
    // and their gradients are computed, not skipped).
    let points = armd_core::control::hyriso::control_points(&m, &JVec::<6>::from(Q0));
    let near = |k: usize| {
        PointObstacle::new(points[k].position + Vector2::new(0.02, 0.03), 0.06, 0.03).unwrap()
    };
    let limits = JointLimitBarrier::new(
        JVec::<6>::from(HyrisoParams::nominal().q_limit).map(|v| -v),
        JVec::<6>::from(HyrisoParams::nominal().q_limit),
        JointLimitForm::Product,
    )
    .unwrap();
    let subtasks = SubtaskSet::none()
        .with_obstacles(&[near(1), near(4)], 0.01)
        .unwrap()
        .with_joint_limits(limits, 10.0)
        .unwrap();
    for law in [PassivityLaw::Adaptive, PassivityLaw::Robust] {
        for (label, damping, set) in [
            ("", SampledDamping::Implicit, SubtaskSet::none()),
            ("/subtasks", SampledDamping::Implicit, subtasks),
            ("/explicit", SampledDamping::Explicit, SubtaskSet::none()),
        ] {
            let mut ctl = HyrisoPassivity::new(law, &PassivityParams::default(), &nominal)
                .with_damping(damping)
                .with_subtasks(set);
            let x = input(task);
            group.bench_function(format!("{}{label}", law.name()), |b| {
                b.iter(|| black_box(ctl.step(&m, black_box(&x))))
            });
        }
    }
    let reg = HyrisoRegressor::new(&nominal);
    let (q, qd) = (JVec::<6>::from(Q0), JVec::<6>::repeat(0.1));
    group.bench_function("regressor_alone", |b| {
        b.iter(|| black_box(reg.physical(black_box(&q), &qd, &qd, &qd)))
    });
    let mut base = JointComputedTorque::new(JointGains {
        kp: JVec::repeat(22.0),
        kv: JVec::repeat(22.0),
    });
    let x = input(Reference::Joint(JointReference::at_rest(JVec::<6>::from(
        Q0,
    ))));
    group.bench_function("baseline_joint_computed_torque", |b| {
        b.iter(|| black_box(base.step(&m, black_box(&x))))
    });
    group.finish();
}

criterion_group!(benches, bench_hyriso);
criterion_main!(benches);
