//! The shared blocks meant for the control loop never allocate: the robust term, the
//! first-order and compliance filters, point kinematics, the symmetric eigenvalues and the
//! offline torque guard (counting global allocator around many calls, NaN inputs included).

use armd_core::control::{ComplianceFilter, FirstOrderFilter, RobustTerm};
use armd_core::model::{
    min_eigenvalue, puma560, spectral_norm, symmetric_eigenvalues, JVec, LinkPoint,
    PointKinematics, RobotModel,
};
use armd_core::scenario::guard_torque;
use nalgebra::{Vector3, Vector6};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[global_allocator]
static GLOBAL: counting_alloc::Counting = counting_alloc::Counting;

#[test]
fn loop_blocks_allocate_nothing() {
    let m = puma560();
    let per = RobustTerm::per_component(JVec::<6>::repeat(10.0), JVec::<6>::repeat(0.03)).unwrap();
    let unit = RobustTerm::<6>::unit_vector(20.0, 0.02).unwrap();
    let lin = RobustTerm::<6>::linear(20.0).unwrap();
    let mut filter =
        FirstOrderFilter::new(JVec::<6>::repeat(10.0), JVec::<6>::repeat(0.5), 1e-3).unwrap();
    let mut compliance = ComplianceFilter::normal_only(Vector3::x(), 3e-4, 0.05, 1e-3).unwrap();
    let points = [
        LinkPoint::new(1, Vector3::new(-0.2, 0.0, 0.1)),
        LinkPoint::new(3, Vector3::zeros()),
        LinkPoint::new(5, Vector3::new(0.0, 0.0, 0.1)),
    ];
    let mut out = [m
        .link_point_kinematics(&JVec::zeros(), &JVec::zeros(), &points[0])
        .unwrap(); 3];
    let mut sink = 0.0;
    counting_alloc::reset();
    counting_alloc::start();
    for k in 0..2000 {
        let x = k as f64 * 1e-3;
        let mut z = JVec::<6>::from_fn(|i, _| (x * (i + 1) as f64).sin() * 0.05);
        if k % 97 == 0 {
            z[2] = f64::NAN;
        }
        sink += per.eval(&z)[0] + unit.eval(&z)[1] + lin.eval(&z)[2];
        sink += filter.step(&z)[3] + filter.rate(&z)[4];
        sink += compliance.step(&Vector3::new(20.0 + x, -3.0, 1.0)).x;
        let q = JVec::<6>::from_fn(|i, _| x + i as f64 * 0.1);
        m.link_points_kinematics(&q, &z, &points, &mut out).unwrap();
        let single: PointKinematics<6> = m.link_point_kinematics(&q, &z, &points[2]).unwrap();
        sink += out[0].jdot_qd.x + single.position.y;
        let mass = m.mass_matrix(&q);
        sink += symmetric_eigenvalues(&mass)[5] + min_eigenvalue(&mass);
        sink += spectral_norm(&m.jacobian(&q));
        sink += guard_torque(&z, &m.limits().tau_max)[0];
        sink += Vector6::repeat(x).norm();
    }
    counting_alloc::stop();
    std::hint::black_box(sink);
    assert_eq!(counting_alloc::allocations(), 0);
}

#[test]
fn regression_blocks_alloc_counted_the_harness_threads() {
    use std::sync::atomic::{AtomicBool, Ordering};
    // This thread's allocation is counted.
    counting_alloc::reset();
    counting_alloc::start();
    let v = std::hint::black_box(vec![1u8; 64]);
    counting_alloc::stop();
    drop(v);
    assert_eq!(counting_alloc::allocations(), 1);
    // Another thread's 100 allocations, made while this thread counts, are not.
    static GO: AtomicBool = AtomicBool::new(false);
    static DONE: AtomicBool = AtomicBool::new(false);
    let other = std::thread::spawn(|| {
        while !GO.load(Ordering::SeqCst) {
            std::hint::spin_loop();
        }
        let n: usize = (0..100)
            .map(|i| std::hint::black_box(vec![i as u8; 64]).len())
            .sum();
        DONE.store(true, Ordering::SeqCst);
        n
    });
    counting_alloc::reset();
    counting_alloc::start();
    GO.store(true, Ordering::SeqCst);
    while !DONE.load(Ordering::SeqCst) {
        std::hint::spin_loop();
    }
    counting_alloc::stop();
    assert_eq!(counting_alloc::allocations(), 0);
    assert_eq!(other.join().unwrap(), 6400);
}
