//! One step of the Tan, Xi & Wang (2004) hybrid controller on the PUMA 560 (everything of
//! the continuous layer, the switching functions and, at switches, the replanning), in each
//! regime: Ω0 (task level), Ω1 (damped least squares), Ω2 (joint level), and a step that
//! switches into joint level (IK + time parameterisation). Target: median < 5 µs.

use armd_core::control::tan2004::{HybridController, Tan2004Params};
use armd_core::control::{ControlInput, Controller, Reference, TaskReference};
use armd_core::model::{puma560, JVec, RobotModel};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use std::hint::black_box;

fn input(m: &dyn RobotModel<6>, q: JVec<6>, goal: JVec<6>) -> ControlInput<6> {
    let reference = TaskReference::at_rest(m.fk(&q));
    ControlInput {
        t: 1.0,
        dt: 1e-3,
        q,
        qd: JVec::from([0.1, -0.1, 0.1, 0.05, -0.05, 0.05]),
        tau_measured: JVec::zeros(),
        wrench: Vector6::zeros(),
        reference: Reference::Task(reference),
        goal: Reference::Task(TaskReference::at_rest(m.fk(&goal))),
    }
}

fn bench_hybrid(c: &mut Criterion) {
    let m = puma560();
    let p = Tan2004Params::default();
    let goal = JVec::from([0.2, 0.5, -2.0, 0.1, -0.8, 0.2]);
    let cases = [
        ("omega0_task", JVec::from([0.0, 0.4, -2.4, 0.0, -0.7, 0.0])),
        ("omega1_dls", JVec::from([0.0, 0.3, -1.9, 0.0, -0.7, 0.0])),
        ("omega2_joint", JVec::from([0.0, 0.3, -1.6, 0.0, -0.7, 0.0])),
    ];
    let mut group = c.benchmark_group("hybrid_step_puma560");
    for (name, q) in cases {
        let mut ctl = HybridController::<6>::new(&p);
        ctl.reset(&m, &q, &JVec::zeros());
        let inp = input(&m, q, goal);
        ctl.step(&m, &inp);
        group.bench_function(name, |b| {
            b.iter(|| black_box(ctl.step(&m, black_box(&inp))))
        });
    }
    // A switching step: Ω1 -> Ω2 every iteration (reset puts the memory back in Ω1).
    let q_before = JVec::from([0.0, 0.3, -1.9, 0.0, -0.7, 0.0]);
    let q_in = JVec::from([0.0, 0.3, -1.6, 0.0, -0.7, 0.0]);
    let mut ctl = HybridController::<6>::new(&p);
    let inp = input(&m, q_in, goal);
    group.bench_function("switch_into_joint_level_with_replan", |b| {
        b.iter(|| {
            ctl.reset(&m, &q_before, &JVec::zeros());
            black_box(ctl.step(&m, black_box(&inp)))
        })
    });
    group.finish();
}

criterion_group!(benches, bench_hybrid);
criterion_main!(benches);
