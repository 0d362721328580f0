//! The shared blocks meant for the control loop never allocate: the robust term, the
//! first-order and compliance filters, point kinematics, the symmetric eigenvalues and the
//! offline torque guard (counting global allocator around many calls, NaN inputs included).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use armd_core::control::{ComplianceFilter, FirstOrderFilter, RobustTerm};
use armd_core::model::{
    min_eigenvalue, puma560, spectral_norm, symmetric_eigenvalues, JVec, LinkPoint,
    PointKinematics, RobotModel,
};
use armd_core::scenario::guard_torque;
use nalgebra::{Vector3, Vector6};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    COUNTING.store(true, Ordering::SeqCst);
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
    COUNTING.store(false, Ordering::SeqCst);
    std::hint::black_box(sink);
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0);
}
