//! The stiff wall of issue 15 §3: a penalty contact at 1e6 N/m integrated at 1 ms with RK4
//! substeps must not gain energy, however often contact is made and lost (the integrator
//! splits steps at contact events: core/src/sim/integrator.rs).

use armd_core::model::{ddarm, JVec, RobotFile, RobotModel, SerialChain, DDARM_TOML};
use armd_core::scenario::soltanpour2009_run::planar_ik;
use armd_core::sim::{integrate_period, PlantState, Wall, WallContact};
use nalgebra::{Vector2, Vector3};

/// The ddarm without friction (B and Tc zero): a conservative robot.
fn frictionless_ddarm() -> SerialChain<2> {
    let text = DDARM_TOML
        .replace("B = 0.2", "B = 0.0")
        .replace("B = 0.1", "B = 0.0")
        .replace("Tc = [0.5, -0.5]", "Tc = [0.0, 0.0]")
        .replace("Tc = [0.3, -0.3]", "Tc = [0.0, 0.0]");
    RobotFile::from_toml_str(&text)
        .unwrap()
        .to_chain::<2>()
        .unwrap()
}

#[test]
fn a_bouncing_contact_at_1e6_n_per_m_without_damping_does_not_gain_energy() {
    // A constant joint torque presses the frictionless arm on an undamped 1e6 N/m wall: it
    // bounces many times per second. E = T + k d²/2 − τᵀq is conserved by the dynamics; RK4
    // with the scenarios' 4 substeps of the 1 ms period must not let it grow.
    let m = frictionless_ddarm();
    let wall = Wall {
        point: Vector3::new(0.65, 0.0, 0.0),
        normal: Vector3::new(-1.0, 0.0, 0.0),
        stiffness: 1e6,
        damping: 0.0,
    };
    let env = WallContact(wall);
    // Start at rest 5 mm in front of the wall; the torque is Jᵀ of a 30 N push along +x there.
    let q0 = planar_ik(
        &ddarm(),
        &Vector2::new(0.645, -0.15),
        JVec::<2>::new(-std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_2),
    );
    let j = m.jacobian(&q0);
    let tau = JVec::<2>::new(j[(0, 0)], j[(0, 1)]) * 30.0;
    let energy = |s: &PlantState<2>| {
        let t = 0.5 * (s.qd.transpose() * m.mass_matrix(&s.q) * s.qd)[0];
        t + wall.potential(&m.fk(&s.q).translation.vector) - tau.dot(&s.q)
    };
    let mut s = PlantState::at_rest(q0);
    let e0 = energy(&s);
    let (mut contacts, mut in_contact, mut e_max) = (0, false, e0);
    for _ in 0..2000 {
        integrate_period(&m, &env, &mut s, &tau, 1e-3, 4);
        let c = wall.depth(&m.fk(&s.q).translation.vector) > 0.0;
        contacts += usize::from(c && !in_contact);
        in_contact = c;
        e_max = e_max.max(energy(&s));
    }
    assert!(
        contacts >= 10,
        "the arm must bounce: {contacts} contacts in 2 s"
    );
    // The scale of the energy exchanged per bounce: the kinetic energy at impact, ~0.1 J.
    // The energy exchanged per bounce is the 30 N push over the 5 mm gap, 0.15 J. Splitting
    // the steps at the contact events keeps RK4's error to its own slight dissipation
    // (measured: -7.6e-3, -2.8e-4, -9.1e-6 J at 2, 4, 8 substeps: fifth order); without the
    // split the energy grew by up to 0.23 J (2 substeps) and 0.029 J (8).
    let (growth, drift) = (e_max - e0, energy(&s) - e0);
    assert!(
        growth < 1e-9,
        "energy grew by {growth} J over {contacts} contacts"
    );
    assert!(
        drift.abs() < 1e-3,
        "energy drift {drift} J over {contacts} contacts"
    );
}
