//! Criterion benches of the model functions one control cycle uses, on every registered
//! robot: RNEA (inverse dynamics), CRBA (mass matrix), forward dynamics, Jacobian and the
//! task-space cycle terms. Each iteration calls the function on the next of 64 varied
//! states. `armctl bench dynamics` reports the same figures as medians without criterion.
//!
//! `cargo bench -p armd-core --bench dynamics`

use std::hint::black_box;

use armd_core::model::{robot_by_name, JVec, RobotModel, RobotVisitor, ROBOT_NAMES};
use criterion::{criterion_group, criterion_main, Criterion};

const STATES: usize = 64;

struct Bench<'a> {
    c: &'a mut Criterion,
}

impl RobotVisitor for Bench<'_> {
    type Output = ();

    fn visit<const N: usize>(self, m: &dyn RobotModel<N>) {
        // Deterministic varied states (golden-ratio sequence in [-1, 1)).
        let mut x = 0.5f64;
        let mut next = move || {
            x = (x + 0.618_033_988_749_895) % 1.0;
            2.0 * x - 1.0
        };
        let states: Vec<[JVec<N>; 4]> = (0..STATES)
            .map(|_| {
                [
                    JVec::from_fn(|_, _| 2.5 * next()),
                    JVec::from_fn(|_, _| 2.0 * next()),
                    JVec::from_fn(|_, _| 5.0 * next()),
                    JVec::from_fn(|_, _| 10.0 * next()),
                ]
            })
            .collect();
        let name = m.name().to_string();
        let mut group = self.c.benchmark_group(name);
        let mut k = 0usize;
        let mut state = move || {
            k = (k + 1) % STATES;
            k
        };
        group.bench_function("rnea", |b| {
            b.iter(|| {
                let [q, qd, qdd, _] = &states[state()];
                m.inverse_dynamics(black_box(q), black_box(qd), black_box(qdd), None)
            })
        });
        group.bench_function("crba", |b| {
            b.iter(|| m.mass_matrix(black_box(&states[state()][0])))
        });
        group.bench_function("aba", |b| {
            b.iter(|| {
                let [q, qd, _, tau] = &states[state()];
                m.forward_dynamics(black_box(q), black_box(qd), black_box(tau), None)
            })
        });
        group.bench_function("jacobian", |b| {
            b.iter(|| m.jacobian(black_box(&states[state()][0])))
        });
        group.bench_function("cycle_terms", |b| {
            b.iter(|| {
                let [q, qd, _, _] = &states[state()];
                m.cycle_terms(black_box(q), black_box(qd))
            })
        });
        group.finish();
    }
}

fn dynamics(c: &mut Criterion) {
    for name in ROBOT_NAMES {
        robot_by_name(name)
            .expect("registered")
            .visit(Bench { c: &mut *c });
    }
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
