//! One step of the compliance controller on ddarm in contact (the online σmin of J Kp⁻¹ Jᵀ at
//! the measured q is part of every step), with the project's joint computed-torque step on the
//! same robot measured in the same run as the baseline.

use armd_core::control::{
    ComplianceParams, ControlInput, Controller, JointComputedTorque, JointGains, JointReference,
    Reference, TaskReference,
};
use armd_core::model::{ddarm, JVec};
use armd_core::scenario::kazerooni1990_run::WallSetup;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Translation3, Vector6};
use std::hint::black_box;

fn bench_compliance(c: &mut Criterion) {
    let m = ddarm();
    let setup = WallSetup::spec(0.0003);
    let q = setup.q0(&m);
    let (r, v, a) = setup.command(2.0);
    let reference = Reference::Task(TaskReference {
        pose: Isometry3::from_parts(Translation3::new(r.x, r.y, 0.0), Default::default()),
        twist: Vector6::new(v.x, v.y, 0.0, 0.0, 0.0, 0.0),
        accel: Vector6::new(a.x, a.y, 0.0, 0.0, 0.0, 0.0),
    });
    let input = |reference| ControlInput {
        t: 2.0,
        dt: 1e-3,
        q,
        qd: JVec::<2>::new(0.05, -0.08),
        tau_measured: JVec::zeros(),
        // In contact: 8.5 N along the wall normal (the wall pushes along −x).
        wrench: Vector6::new(-8.5, 0.0, 0.0, 0.0, 0.0, 0.0),
        reference,
        goal: reference,
    };
    let mut group = c.benchmark_group("compliance_step_ddarm");
    let mut ctl = armd_core::control::Compliance::<2>::new(
        &ComplianceParams {
            h0: 0.0003,
            ..ComplianceParams::default()
        },
        &m,
        1e-3,
    )
    .unwrap();
    ctl.reset(&m, &q, &JVec::zeros());
    let x = input(reference);
    group.bench_function("compliance", |b| {
        b.iter(|| black_box(ctl.step(&m, black_box(&x))))
    });
    let mut base = JointComputedTorque::new(JointGains {
        kp: JVec::repeat(300.0),
        kv: JVec::repeat(30.0),
    });
    let x = input(Reference::Joint(JointReference::at_rest(q)));
    group.bench_function("baseline_joint_computed_torque", |b| {
        b.iter(|| black_box(base.step(&m, black_box(&x))))
    });
    group.finish();
}

criterion_group!(benches, bench_compliance);
criterion_main!(benches);
