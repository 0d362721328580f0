//! Structural properties of every registered robot's dynamics on random states:
//! M symmetric positive definite, Mdot - 2C skew-symmetric, RNEA = M qdd + C qd + g - friction,
//! C(q, qd) qd = coriolis, Jdot qd = d/dt (J qd), forward dynamics inverts inverse dynamics,
//! cycle terms equal the individual functions, and energy is conserved by the plant
//! integrator for unforced frictionless motion.

use armd_core::model::{
    ddarm, elbow2, hyriso, hyriso_from, puma560, robot_by_name, HyrisoParams, Inertial, JMat, JVec,
    RobotModel, RobotVisitor, SerialChain, ROBOT_NAMES,
};
use armd_core::sim::{integrate_period, FreeSpace, PlantState};
use nalgebra::{Isometry3, Vector3, Vector6};

/// xorshift64: reproducible states without a dependency.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn vec<const N: usize>(&mut self, scale: f64) -> JVec<N> {
        JVec::<N>::from_fn(|_, _| self.uniform(-scale, scale))
    }

    /// Positions inside the joint limits (clipped to +-pi).
    fn q<const N: usize>(&mut self, m: &dyn RobotModel<N>) -> JVec<N> {
        let l = m.limits();
        JVec::<N>::from_fn(|i, _| {
            let (lo, hi) = (l.q_min[i].max(-3.0), l.q_max[i].min(3.0));
            self.uniform(lo, hi)
        })
    }
}

fn scale_of<const N: usize>(m: &JMat<N>) -> f64 {
    m.abs().max().max(1e-300)
}

struct Properties {
    seed: u64,
}

impl RobotVisitor for Properties {
    type Output = ();

    fn visit<const N: usize>(self, m: &dyn RobotModel<N>) {
        let name = m.name().to_string();
        let mut rng = Rng(self.seed);
        for trial in 0..25 {
            let q = rng.q(m);
            let qd = rng.vec::<N>(1.5);
            let qdd = rng.vec::<N>(3.0);
            let tag = format!("{name} trial {trial} q={q:?} qd={qd:?}");

            // M symmetric positive definite.
            let mm = m.mass_matrix(&q);
            let s = scale_of(&mm);
            assert!(
                (mm - mm.transpose()).abs().max() <= 1e-13 * s,
                "{tag}: M not symmetric"
            );
            let eig = nalgebra::DMatrix::from_fn(N, N, |i, j| mm[(i, j)]).symmetric_eigenvalues();
            assert!(
                eig.min() > 1e-9 * s,
                "{tag}: M not positive definite, eigenvalues {eig:?}"
            );

            // Mdot (central difference along qd) - 2C skew-symmetric.
            let h = 1e-6;
            let mdot = (m.mass_matrix(&(q + qd * h)) - m.mass_matrix(&(q - qd * h))) / (2.0 * h);
            let c = m.coriolis_matrix(&q, &qd);
            let n = mdot - c * 2.0;
            // Central-difference error ~ h^2 M''' and rounding ~ eps M / h.
            let ns = s * (1.0 + qd.abs().max());
            assert!(
                (n + n.transpose()).abs().max() <= 1e-8 * ns,
                "{tag}: Mdot - 2C not skew:\n{n}"
            );
            // C qd is the Coriolis vector.
            let cv = m.coriolis(&q, &qd);
            assert!(
                (c * qd - cv).abs().max() <= 1e-11 * (1.0 + cv.abs().max()),
                "{tag}: C qd != coriolis"
            );

            // RNEA = M qdd + C qd + g - friction.
            let tau = m.inverse_dynamics(&q, &qd, &qdd, None);
            let composed = mm * qdd + cv + m.gravity(&q) - m.friction(&q, &qd);
            let ts = 1.0 + tau.abs().max();
            assert!(
                (tau - composed).abs().max() <= 1e-10 * ts,
                "{tag}: RNEA {tau:?} vs {composed:?}"
            );

            // Forward dynamics inverts inverse dynamics, with and without a wrench.
            let back = m.forward_dynamics(&q, &qd, &tau, None);
            assert!(
                (back - qdd).abs().max() <= 1e-7 * (1.0 + qdd.abs().max()),
                "{tag}: FD(ID) {back:?}"
            );
            let w = Vector6::new(3.0, -2.0, 1.0, 0.2, -0.1, 0.3);
            let tau_w = m.inverse_dynamics(&q, &qd, &qdd, Some(&w));
            let jac = m.jacobian(&q);
            assert!(
                (tau - jac.transpose() * w - tau_w).abs().max() <= 1e-10 * ts,
                "{tag}: wrench term"
            );
            let back_w = m.forward_dynamics(&q, &qd, &tau_w, Some(&w));
            assert!(
                (back_w - qdd).abs().max() <= 1e-7 * (1.0 + qdd.abs().max()),
                "{tag}: FD(ID, w)"
            );

            // Jdot qd = d/dt (J(q) qd) at constant qd (central difference).
            let h = 1e-6;
            let fd = (m.jacobian(&(q + qd * h)) * qd - m.jacobian(&(q - qd * h)) * qd) / (2.0 * h);
            let jdqd = m.jdot_qd(&q, &qd);
            assert!(
                (fd - jdqd).abs().max() <= 1e-6 * (1.0 + jdqd.abs().max()),
                "{tag}: Jdot qd {jdqd:?} vs {fd:?}"
            );
            // Jacobian linear rows = derivative of the FK position.
            let p = |q: &JVec<N>| m.fk(q).translation.vector;
            let v_fd = (p(&(q + qd * h)) - p(&(q - qd * h))) / (2.0 * h);
            let v = (jac * qd).fixed_rows::<3>(0).into_owned();
            assert!(
                (v - v_fd).abs().max() <= 1e-7 * (1.0 + v.abs().max()),
                "{tag}: J v vs FK"
            );

            // Cycle terms are the same numbers as the individual calls.
            let ct = m.cycle_terms(&q, &qd);
            assert!((ct.mass - mm).abs().max() <= 1e-12 * s, "{tag}: cycle mass");
            assert!(
                (ct.coriolis - cv).abs().max() <= 1e-12 * (1.0 + cv.abs().max()),
                "{tag}: cycle C qd"
            );
            assert!(
                (ct.gravity - m.gravity(&q)).abs().max() <= 1e-12 * ts,
                "{tag}: cycle g"
            );
            assert!((ct.jacobian - jac).abs().max() <= 1e-14, "{tag}: cycle J");
            assert!(
                (ct.jdot_qd - jdqd).abs().max() <= 1e-12 * (1.0 + jdqd.abs().max()),
                "{tag}: cycle Jdot qd"
            );
            assert!(
                (ct.pose.to_homogeneous() - m.fk(&q).to_homogeneous())
                    .abs()
                    .max()
                    <= 1e-14,
                "{tag}: cycle pose"
            );
        }
        // Planar robots stay in the base x-y plane.
        if !matches!(m.task_space(), armd_core::model::TaskSpace::Spatial) {
            let q = rng.q(m);
            assert!(
                m.fk(&q).translation.vector.z.abs() < 1e-15,
                "{name}: planar z"
            );
            assert!(
                m.jacobian(&q).row(2).abs().max() < 1e-15,
                "{name}: planar vz"
            );
        }
    }
}

#[test]
fn every_registered_robot_satisfies_the_dynamics_identities() {
    for (k, name) in ROBOT_NAMES.iter().enumerate() {
        let robot = robot_by_name(name).unwrap();
        robot.visit(Properties {
            seed: 0x1234_5678 + k as u64,
        });
        robot.to_rigid().visit(Properties {
            seed: 0x8765_4321 + k as u64,
        });
    }
}

#[test]
fn hyriso_identities_hold_at_and_near_straight_segments() {
    // The soft-segment map switches to its Taylor series below |q| = 0.1: exercise it.
    let m = hyriso();
    let mut rng = Rng(77);
    for kappa in [0.0, 1e-9, -3e-5, 0.05, -0.0999, 0.1001] {
        let mut q = rng.q(&m);
        q[3] = kappa;
        q[5] = -kappa;
        let qd = rng.vec::<6>(1.0);
        let mm = m.mass_matrix(&q);
        assert!(mm.symmetric_eigenvalues().min() > 0.0, "kappa {kappa}");
        let h = 1e-6;
        let mdot = (m.mass_matrix(&(q + qd * h)) - m.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let n = mdot - m.coriolis_matrix(&q, &qd) * 2.0;
        assert!(
            (n + n.transpose()).abs().max() < 1e-8,
            "kappa {kappa}: skew"
        );
        let fd = (m.jacobian(&(q + qd * h)) * qd - m.jacobian(&(q - qd * h)) * qd) / (2.0 * h);
        assert!(
            (fd - m.jdot_qd(&q, &qd)).abs().max() < 1e-7,
            "kappa {kappa}: Jdot qd"
        );
    }
}

/// Potential energy of a chain's link masses in its gravity field.
fn potential<const N: usize>(chain: &SerialChain<N>, frames: &[Isometry3<f64>]) -> f64 {
    let g = chain.gravity_vector();
    chain
        .joints()
        .iter()
        .zip(frames)
        .map(|(j, f)| -j.inertial.m * g.dot(&(f * nalgebra::Point3::from(j.inertial.r)).coords))
        .sum()
}

fn frictionless<const N: usize>(chain: &SerialChain<N>) -> SerialChain<N> {
    let mut c = chain.clone();
    for j in c.joints_mut().iter_mut() {
        j.drive.b = 0.0;
        j.drive.tc = [0.0, 0.0];
    }
    c
}

/// Relative energy drift of unforced motion over `duration` s at a 1 ms period, 4 RK4
/// substeps, and the initial kinetic energy.
fn energy_drift<const N: usize>(
    m: &dyn RobotModel<N>,
    energy: impl Fn(&JVec<N>, &JVec<N>) -> f64,
    q0: JVec<N>,
    qd0: JVec<N>,
    duration: f64,
) -> (f64, f64) {
    let mut state = PlantState::at_rest(q0);
    state.qd = qd0;
    let e0 = energy(&q0, &qd0);
    let kinetic = 0.5 * qd0.dot(&(m.mass_matrix(&q0) * qd0));
    let mut worst: f64 = 0.0;
    let steps = (duration / 1e-3).round() as usize;
    for _ in 0..steps {
        integrate_period(m, &FreeSpace, &mut state, &JVec::zeros(), 1e-3, 4);
        worst = worst.max((energy(&state.q, &state.qd) - e0).abs());
    }
    (worst / kinetic, kinetic)
}

/// Energy tolerance: drift below 1e-6 of the initial kinetic energy over the run.
const ENERGY_TOL: f64 = 1e-6;

#[test]
fn plant_integrator_conserves_energy_of_unforced_frictionless_serial_chains() {
    // Armature stays (it is inertia), friction goes.
    let chain6 = frictionless(&puma560());
    let q0 = JVec::<6>::from([0.2, 0.6, -2.5, 0.4, 0.8, -0.3]);
    let qd0 = JVec::<6>::from([0.5, -0.4, 0.6, 1.0, -0.8, 1.2]);
    let energy = |q: &JVec<6>, qd: &JVec<6>| {
        let mut frames = [Isometry3::identity(); 6];
        chain6.frames_to(q, &mut frames);
        0.5 * qd.dot(&(chain6.mass_matrix(q) * qd)) + potential(&chain6, &frames)
    };
    let (drift, kinetic) = energy_drift(&chain6, energy, q0, qd0, 1.0);
    assert!(
        drift < ENERGY_TOL,
        "puma560: drift {drift:e} of T0 = {kinetic}"
    );
    for chain2 in [frictionless(&elbow2()), frictionless(&ddarm())] {
        let energy = |q: &JVec<2>, qd: &JVec<2>| {
            let mut frames = [Isometry3::identity(); 2];
            chain2.frames_to(q, &mut frames);
            0.5 * qd.dot(&(chain2.mass_matrix(q) * qd)) + potential(&chain2, &frames)
        };
        let (drift, kinetic) = energy_drift(
            &chain2,
            energy,
            JVec::<2>::new(0.3, 1.0),
            JVec::<2>::new(1.0, -2.0),
            2.0,
        );
        assert!(
            drift < ENERGY_TOL,
            "{}: drift {drift:e} of T0 = {kinetic}",
            chain2.name()
        );
    }
}

#[test]
fn plant_integrator_conserves_energy_of_the_undamped_soft_robot() {
    // Stiffness stays (elastic energy 1/2 q^T K q), damping removed.
    let params = HyrisoParams {
        damping: [0.0, 0.0],
        ..HyrisoParams::nominal()
    };
    let m = hyriso_from(&params);
    let k = m.stiffness_matrix();
    let energy =
        |q: &JVec<6>, qd: &JVec<6>| 0.5 * qd.dot(&(m.mass_matrix(q) * qd)) + 0.5 * q.dot(&(k * q));
    let q0 = JVec::<6>::from([0.3, -0.5, 0.4, 0.6, -0.2, 0.05]);
    let qd0 = JVec::<6>::from([0.5, -0.5, 0.8, -1.5, 1.0, 2.0]);
    let (drift, kinetic) = energy_drift(&m, energy, q0, qd0, 1.0);
    assert!(
        drift < ENERGY_TOL,
        "hyriso: drift {drift:e} of T0 = {kinetic}"
    );
    // With its damping the same motion loses energy.
    let damped = hyriso();
    let (e_start, mut state) = (
        energy(&q0, &qd0),
        PlantState {
            qd: qd0,
            ..PlantState::at_rest(q0)
        },
    );
    for _ in 0..500 {
        integrate_period(&damped, &FreeSpace, &mut state, &JVec::zeros(), 1e-3, 4);
    }
    assert!(energy(&state.q, &state.qd) < e_start * 0.99);
}

#[test]
fn hyriso_kinetic_energy_matches_an_independent_pcc_model() {
    // Positions of the lumped masses from the closed-form PCC kinematics (not the augmented
    // chain), velocities by central differences, T = sum 1/2 m v^2 + 1/2 I w^2.
    let p = HyrisoParams::nominal();
    let m = hyriso();
    // Returns the point masses and the angles of the bodies with rotational inertia: link 1
    // (motor 2), link 2 (motor 3), the tip tangent of segment 3 (motor 4), the end effector.
    let points = |q: &JVec<6>| -> (Vec<(f64, Vector3<f64>)>, Vec<f64>) {
        let mut angles = Vec::new();
        let mut out = Vec::new();
        let mut pos = Vector3::zeros();
        let mut ang = 0.0;
        let dir = |a: f64| Vector3::new(a.cos(), a.sin(), 0.0);
        for i in 0..2 {
            ang += q[i];
            out.push((p.rigid_mass[i], pos + dir(ang) * (0.5 * p.rigid_length[i])));
            pos += dir(ang) * p.rigid_length[i];
            out.push((p.motor_mass[i], pos));
            angles.push(ang);
        }
        for (s, (qa, qk)) in [(2usize, 3usize), (4, 5)].into_iter().enumerate() {
            ang += q[qa];
            let [tx, ty] = armd_core::model::tip_position(p.soft_length[s], q[qk]);
            let tip = Vector3::new(
                ang.cos() * tx - ang.sin() * ty,
                ang.sin() * tx + ang.cos() * ty,
                0.0,
            );
            out.push((p.soft_mass[s], pos + tip * 0.5));
            pos += tip;
            ang += q[qk];
            out.push((if s == 0 { p.motor_mass[2] } else { p.ee_mass }, pos));
            angles.push(ang);
        }
        (out, angles)
    };
    let mut rng = Rng(4242);
    for _ in 0..20 {
        let q = rng.q(&m);
        let qd = rng.vec::<6>(1.0);
        let h = 1e-6;
        let (plus, ang_p) = points(&(q + qd * h));
        let (minus, ang_m) = points(&(q - qd * h));
        let mut t = 0.0;
        for (inertia, (a, b)) in [
            p.motor_inertia[0],
            p.motor_inertia[1],
            p.motor_inertia[2],
            p.ee_inertia,
        ]
        .iter()
        .zip(ang_p.iter().zip(&ang_m))
        {
            t += 0.5 * inertia * ((a - b) / (2.0 * h)).powi(2);
        }
        for (a, b) in plus.iter().zip(&minus) {
            t += 0.5 * a.0 * ((a.1 - b.1) / (2.0 * h)).norm_squared();
        }
        let t_model = 0.5 * qd.dot(&(m.mass_matrix(&q) * qd));
        assert!(
            (t - t_model).abs() < 1e-8 * t_model.max(1e-6),
            "T {t} vs model {t_model}"
        );
        // And the end effector is where the PCC kinematics put it.
        let (pts, angles) = points(&q);
        let ang = angles[3];
        let tip = pts.last().unwrap().1;
        let pose = m.fk(&q);
        assert!((pose.translation.vector - tip).norm() < 1e-12);
        assert!((pose.rotation.angle() - ang.sin().atan2(ang.cos()).abs()).abs() < 1e-9);
    }
}

#[test]
fn elbow2_matches_the_textbook_two_link_model() {
    // M, g and friction of the planar two-link arm (e.g. Spong, Hutchinson & Vidyasagar),
    // with Table 1 of Soltanpour & Shafiei 2009.
    let (l1, lc1, lc2, m1, m2, i1, i2, g0) = (1.0, 0.5, 0.5, 15.0, 6.0, 5.0, 2.0, 9.81);
    let robot = elbow2();
    let mut rng = Rng(2009);
    for _ in 0..20 {
        let q = JVec::<2>::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let qd = JVec::<2>::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
        let c2 = q[1].cos();
        let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        let want = JMat::<2>::new(m11, m12, m12, m22);
        assert!((robot.mass_matrix(&q) - want).abs().max() < 1e-12);
        let (c1, c12) = (q[0].cos(), (q[0] + q[1]).cos());
        let g = JVec::<2>::new(
            (m1 * lc1 + m2 * l1) * g0 * c1 + m2 * lc2 * g0 * c12,
            m2 * lc2 * g0 * c12,
        );
        assert!((robot.gravity(&q) - g).abs().max() < 1e-11);
        // Centrifugal/Coriolis: h = -m2 l1 lc2 s2.
        let hh = -m2 * l1 * lc2 * q[1].sin();
        let cq = JVec::<2>::new(
            hh * qd[1] * qd[1] + 2.0 * hh * qd[0] * qd[1],
            -hh * qd[0] * qd[0],
        );
        assert!((robot.coriolis(&q, &qd) - cq).abs().max() < 1e-11);
        // Friction Fd qd + Fs sign(qd), Fd = Fs = 1, acting against the motion.
        let f = robot.friction(&q, &qd);
        for i in 0..2 {
            assert!((f[i] + qd[i] + qd[i].signum()).abs() < 1e-15);
        }
    }
}

#[test]
fn elbow2_estimated_model_scales_every_table1_parameter() {
    let truth = elbow2();
    let est = armd_core::model::elbow2_estimated(0.9);
    for (a, b) in truth.joints().iter().zip(est.joints()) {
        let (ia, ib): (&Inertial, &Inertial) = (&a.inertial, &b.inertial);
        assert!((ib.m - 0.9 * ia.m).abs() < 1e-12);
        assert!((ib.r - ia.r * 0.9).norm() < 1e-12);
        assert!((ib.i - ia.i * 0.9).abs().max() < 1e-12);
        assert!((b.drive.b - 0.9 * a.drive.b).abs() < 1e-12);
        assert!((b.fixed().translation.vector - a.fixed().translation.vector * 0.9).norm() < 1e-12);
    }
    // Start of the circle task: (1, 1) for the true arm, (0.9, 0.9) for the estimate.
    let start = armd_core::model::elbow2_file()
        .configuration::<2>("start")
        .unwrap();
    let p = truth.fk(&start).translation.vector;
    assert!((p - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
    assert!((est.fk(&start).translation.vector - Vector3::new(0.9, 0.9, 0.0)).norm() < 1e-12);
    let d = armd_core::model::Elbow2Disturbance::TABLE1;
    let peak = d.torque(std::f64::consts::FRAC_PI_2 / d.omega);
    assert!((peak - JVec::<2>::new(50.0, 10.0)).norm() < 1e-12);
}

#[test]
fn ddarm_moves_in_the_horizontal_plane_with_the_papers_peak_torques() {
    let robot = ddarm();
    let mut rng = Rng(1990);
    for _ in 0..10 {
        let q = rng.q(&robot);
        assert!(robot.gravity(&q).abs().max() < 1e-12, "no gravity torque");
    }
    assert_eq!(robot.limits().tau_max, JVec::<2>::new(118.0, 58.0));
}

#[test]
fn unknown_robot_error_lists_the_valid_names() {
    let err = robot_by_name("puma600").unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown robot 'puma600' (known robots: puma560, elbow2, ddarm, hyriso)"
    );
    for name in ROBOT_NAMES {
        let r = robot_by_name(name).unwrap();
        assert_eq!(r.name(), name);
    }
}

#[test]
fn robot_files_round_trip_through_any_robot() {
    let robot = armd_core::model::AnyRobot::from_toml_str(armd_core::model::PUMA560_TOML).unwrap();
    assert_eq!(robot.dof(), 6);
    let armd_core::model::AnyRobot::Serial6(puma) = &robot else {
        panic!("a six-link file is a Serial6");
    };
    let q = JVec::<6>::from([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    assert_eq!(
        puma.singular_conditions(&q),
        puma560().singular_conditions(&q)
    );
    assert_eq!(armd_core::with_robot!(&robot, m => m.frame_count()), 6);
    let elbow = armd_core::model::AnyRobot::from_toml_str(armd_core::model::ELBOW2_TOML).unwrap();
    assert_eq!((elbow.name(), elbow.dof()), ("elbow2", 2));
    let soft = armd_core::model::AnyRobot::from_toml_str(armd_core::model::HYRISO_TOML).unwrap();
    assert_eq!((soft.name(), soft.dof()), ("hyriso", 6));
    let no_inertia =
        armd_core::model::HYRISO_TOML.replace("ee_inertia = 1.0e-4", "ee_inertia = 0.0");
    assert_eq!(
        armd_core::model::AnyRobot::from_toml_str(&no_inertia).unwrap_err().to_string(),
        "hybrid robot file 'hyriso': motor_inertia[2] and ee_inertia must be positive (M is singular at straight segments otherwise)"
    );
    let bad = armd_core::model::AnyRobot::from_toml_str(
        "name = \"x\"\n[[link]]\na = 1.0\nd = 0.0\nalpha = 0.0\n",
    );
    assert_eq!(
        bad.unwrap_err().to_string(),
        "robot file 'x': 1 links; supported serial chains have 2 or 6 links"
    );
}

#[test]
fn identities_hold_with_a_tool_offset_and_a_moved_base() {
    use nalgebra::{Translation3, UnitQuaternion};
    let tool = Isometry3::from_parts(
        Translation3::new(0.02, -0.03, 0.15),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5),
    );
    let base = Isometry3::from_parts(
        Translation3::new(0.5, -0.2, 0.8),
        UnitQuaternion::from_euler_angles(0.1, 0.4, -0.7),
    );
    let moved = puma560().with_tool(tool).with_base(base);
    Properties { seed: 99 }.visit::<6>(&moved);
    // The tool point is where FK says: the flange pose composed with the tool offset.
    let q = JVec::<6>::from([0.1, 0.5, -1.0, 0.3, 0.7, -0.2]);
    let expected = base * puma560().fk(&q) * tool;
    assert!(
        (moved.fk(&q).to_homogeneous() - expected.to_homogeneous())
            .abs()
            .max()
            < 1e-12
    );
}
