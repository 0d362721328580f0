//! One step of the `sharifi2015` controller on the PUMA 560: at rest on a joint reference
//! under a patient wrench (the impedance law alone), and on a task reference in Ω0 (the rest
//! trajectory's CLIK step included), with the hybrid controller's Ω0 step measured in the
//! same run as the baseline. Target: median < 5 µs.

use armd_core::control::tan2004::{HybridController, Tan2004Params};
use armd_core::control::{
    ControlInput, Controller, JointReference, Reference, Sharifi2015, Sharifi2015Params,
    TaskReference,
};
use armd_core::model::{puma560, JVec, RobotModel, PUMA560_DEFAULT_POSE};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use std::hint::black_box;

fn input(q: JVec<6>, reference: Reference<6>) -> ControlInput<6> {
    ControlInput {
        t: 1.0,
        dt: 1e-3,
        q,
        qd: JVec::from([0.01, -0.02, 0.01, 0.005, -0.005, 0.005]),
        tau_measured: JVec::zeros(),
        wrench: Vector6::new(0.0, 0.0, -20.0, 0.0, 0.0, 0.0),
        reference,
        goal: reference,
    }
}

fn bench_sharifi2015(c: &mut Criterion) {
    let m = puma560();
    let tan = Tan2004Params::default();
    let qn = JVec::from_column_slice(&PUMA560_DEFAULT_POSE);
    let q = qn + JVec::from([0.0, -0.05, -0.05, 0.0, 0.0, 0.0]);
    let mut group = c.benchmark_group("sharifi2015_step_puma560");
    let mut ctl = Sharifi2015::<6>::for_model(&Sharifi2015Params::default(), &tan, &m).unwrap();
    ctl.reset(&m, &q, &JVec::zeros());
    let rest = input(q, Reference::Joint(JointReference::at_rest(qn)));
    group.bench_function("rest_joint_reference", |b| {
        b.iter(|| black_box(ctl.step(&m, black_box(&rest))))
    });
    let q0 = JVec::from([0.0, 0.4, -2.4, 0.0, -0.7, 0.0]);
    let task = input(q0, Reference::Task(TaskReference::at_rest(m.fk(&q0))));
    let mut ctl = Sharifi2015::<6>::for_model(&Sharifi2015Params::default(), &tan, &m).unwrap();
    ctl.reset(&m, &q0, &JVec::zeros());
    group.bench_function("omega0_task_reference", |b| {
        b.iter(|| black_box(ctl.step(&m, black_box(&task))))
    });
    let mut hybrid = HybridController::<6>::new(&tan);
    hybrid.reset(&m, &q0, &JVec::zeros());
    group.bench_function("baseline_hybrid_omega0", |b| {
        b.iter(|| black_box(hybrid.step(&m, black_box(&task))))
    });
    group.finish();
}

criterion_group!(benches, bench_sharifi2015);
criterion_main!(benches);
