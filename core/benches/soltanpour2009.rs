//! One step of each backstepping law on the elbow (the circle's start), with the project's
//! joint computed-torque step measured in the same run as the baseline.

use armd_core::control::soltanpour2009::{BacksteppingParams, Law, RobustBackstepping};
use armd_core::control::{
    ControlInput, Controller, JointComputedTorque, JointGains, JointReference, Reference,
    TaskReference,
};
use armd_core::model::{elbow2, JVec};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Isometry3, Translation3, Vector6};
use std::hint::black_box;

fn input(reference: Reference<2>) -> ControlInput<2> {
    ControlInput {
        t: 1.0,
        dt: 1e-3,
        q: JVec::<2>::new(0.05, 1.5),
        qd: JVec::<2>::new(0.3, -0.2),
        tau_measured: JVec::zeros(),
        wrench: Vector6::zeros(),
        reference,
        goal: reference,
    }
}

fn bench_backstepping(c: &mut Criterion) {
    let m = elbow2();
    let mut group = c.benchmark_group("soltanpour2009_step_elbow2");
    let task = Reference::Task(TaskReference {
        pose: Isometry3::from_parts(Translation3::new(1.45, 0.95, 0.0), Default::default()),
        twist: Vector6::new(0.0, 0.63, 0.0, 0.0, 0.0, 0.0),
        accel: Vector6::new(-0.79, 0.0, 0.0, 0.0, 0.0, 0.0),
    });
    let joint = Reference::Joint(JointReference::at_rest(JVec::<2>::new(0.0, 1.6)));
    for law in Law::ALL {
        let mut ctl = RobustBackstepping::new(law, &BacksteppingParams::default(), &m).unwrap();
        ctl.reset(&m, &JVec::<2>::new(0.05, 1.5), &JVec::zeros());
        let x = input(if law.is_task() { task } else { joint });
        group.bench_function(law.name(), |b| {
            b.iter(|| black_box(ctl.step(&m, black_box(&x))))
        });
    }
    let mut base = JointComputedTorque::new(JointGains {
        kp: JVec::repeat(22.0),
        kv: JVec::repeat(22.0),
    });
    base.reset(&m, &JVec::<2>::new(0.05, 1.5), &JVec::zeros());
    let x = input(joint);
    group.bench_function("baseline_joint_computed_torque", |b| {
        b.iter(|| black_box(base.step(&m, black_box(&x))))
    });
    group.finish();
}

criterion_group!(benches, bench_backstepping);
criterion_main!(benches);
