//! The regressor of the hyriso dynamics and its per-row parametrisation (spec §1.3, the
//! extended linearity (8) of the review).
//!
//! Physical form: the dynamics are linear in 16 parameters Θ (the 12 lumped masses and
//! rotational inertias of `HyrisoParams`, the two curvature stiffnesses and the two curvature
//! dampings):
//!
//! ```text
//! Y(q, q̇, v, a) Θ = M(q) a + C(q, q̇) v + D v + K q + G(q)
//! ```
//!
//! Column j of Y is the same expression for a robot that has parameter j equal to 1 and every
//! other of the 16 zero (the mass matrix and the Christoffel C are sums over point masses
//! and inertias; K and D are diagonal).
//!
//! Point-mass form (how it is computed): each of the 12 inertial parameters is one unit point
//! mass or one unit rotational inertia (about z) fixed on a link of the augmented chain. For a
//! point mass at p(q) with the position Jacobian J = ∂p/∂q (the augmented chain's J_aug
//! composed with the map, J = J_aug Jξ), M = Jᵀ J and the Christoffel matrix is exactly Jᵀ J̇
//! (Γ_ijk = J_i · ∂²p/∂q_j∂q_k), so the column is
//!
//! ```text
//! Jᵀ (J a + J̇(q̇) v − g)          (g: the chain's gravity; zero in hyriso's horizontal plane)
//! ```
//!
//! and for a rotational inertia with angular-velocity row j_ω (z) it is j_ωᵀ(j_ω a + j̇_ω v).
//! `J̇(q̇) v` is a symmetric bilinear form B(q̇, v) of which the kinematic pass gives the
//! diagonal `J̇(w) w` (point_jacobian.rs); polarisation gives it exactly,
//! `B(q̇, v) = ¼ [f(q̇ + v) − f(q̇ − v)]`: two kinematic passes of the 12-joint chain serve all
//! 12 columns, instead of 12 mass matrices and 12 Christoffel matrices (the reference form,
//! kept as the test's oracle: `physical_reference`).
//!
//! Per-row form: with the actuator map τ = A p, row i of (4) is (1/a_i) Y_i Θ. The review
//! writes `Y_2 Θ_2 = M_0 a + C_0 v + D_0 v + K_0 q + G_0` with M_0 = A⁻¹M, which is not
//! symmetric for a non-scalar A, so its Lyapunov argument fails. The spec's fix, used here:
//! Θ_2 stacks one copy of Θ per row, divided by that row's a_i, and Y_2 is block-diagonal in
//! rows; then A Y_2 Θ̃_2 = Y_2 A_blk Θ̃_2 and the Slotine–Li argument holds with the same
//! adaptation law. Normalised (spec): the entries of Θ_2 are ratios to the nominal values,
//! `(θ_j / a_i) / (θ_nom,j / a_nom,i)`, so Θ_2 = 1 for the nominal robot and Γ = γ I is
//! meaningful; Y_2's columns carry the nominal values.

use nalgebra::{SMatrix, SVector, Vector3};

use crate::model::{
    hyriso_from, Hyriso, HyrisoParams, JVec, JointKind, LinkPoint, PointKinematics,
};
// The reference form (tests) evaluates the unit robots' dynamics.
#[cfg(test)]
use crate::model::RobotModel;

/// Physical parameters of the hyriso dynamics.
pub const PARAMETERS: usize = 16;
/// Rows (configuration variables).
pub const ROWS: usize = 6;
/// Entries of the per-row parameter vector Θ_2.
pub const ROW_PARAMETERS: usize = ROWS * PARAMETERS;

/// Θ, physical units (kg, kg m², N m/rad, N m s/rad).
pub type Parameters = SVector<f64, PARAMETERS>;
/// Y, rows in N m (generalised forces).
pub type Regressor = SMatrix<f64, ROWS, PARAMETERS>;
/// Θ_2, normalised (1 = nominal).
pub type RowParameters = SVector<f64, ROW_PARAMETERS>;
/// Y_2, rows in actuator units (N m for revolute rows, kPa for curvature rows).
pub type RowRegressor = SMatrix<f64, ROWS, ROW_PARAMETERS>;

/// The names of Θ's entries, in order.
pub const PARAMETER_NAMES: [&str; PARAMETERS] = [
    "rigid_mass_1",
    "rigid_mass_2",
    "soft_mass_3",
    "soft_mass_4",
    "motor_mass_2",
    "motor_mass_3",
    "motor_mass_4",
    "motor_inertia_2",
    "motor_inertia_3",
    "motor_inertia_4",
    "ee_mass",
    "ee_inertia",
    "stiffness_3",
    "stiffness_4",
    "damping_3",
    "damping_4",
];

/// Inertial parameters among Θ's first entries.
const INERTIAL: usize = 12;

/// Θ of `p`.
pub fn parameters_of(p: &HyrisoParams) -> Parameters {
    Parameters::from([
        p.rigid_mass[0],
        p.rigid_mass[1],
        p.soft_mass[0],
        p.soft_mass[1],
        p.motor_mass[0],
        p.motor_mass[1],
        p.motor_mass[2],
        p.motor_inertia[0],
        p.motor_inertia[1],
        p.motor_inertia[2],
        p.ee_mass,
        p.ee_inertia,
        p.stiffness[0],
        p.stiffness[1],
        p.damping[0],
        p.damping[1],
    ])
}

/// `p` with every dynamic parameter zero except inertial parameter `j` (= 1).
fn unit_inertial(p: &HyrisoParams, j: usize) -> HyrisoParams {
    let mut u = *p;
    u.rigid_mass = [0.0; 2];
    u.soft_mass = [0.0; 2];
    u.motor_mass = [0.0; 3];
    u.motor_inertia = [0.0; 3];
    u.ee_mass = 0.0;
    u.ee_inertia = 0.0;
    u.stiffness = [0.0; 2];
    u.damping = [0.0; 2];
    match j {
        0 | 1 => u.rigid_mass[j] = 1.0,
        2 | 3 => u.soft_mass[j - 2] = 1.0,
        4..=6 => u.motor_mass[j - 4] = 1.0,
        7..=9 => u.motor_inertia[j - 7] = 1.0,
        10 => u.ee_mass = 1.0,
        _ => u.ee_inertia = 1.0,
    }
    u
}

/// The actuator gains a_i of `p` (the diagonal of A), per row.
pub fn actuation_of(p: &HyrisoParams) -> JVec<ROWS> {
    JVec::<ROWS>::from([
        p.joint_actuation[0],
        p.joint_actuation[1],
        p.joint_actuation[2],
        p.soft_actuation[0],
        p.joint_actuation[3],
        p.soft_actuation[1],
    ])
}

/// Links of the augmented chain.
const AUGMENTED: usize = 12;

/// What one inertial parameter is on the augmented chain.
#[derive(Clone, Copy, Debug, PartialEq)]
enum UnitBody {
    /// A unit point mass (1 kg) at a point of a link.
    PointMass(LinkPoint),
    /// A unit rotational inertia (1 kg m², about z) on a link: its angular-velocity row over
    /// the augmented coordinates (1 for every revolute joint up to the link).
    Inertia([f64; AUGMENTED]),
}

/// Builds Y and Y_2 for robots with the geometry of `nominal` (lengths are not estimated).
pub struct HyrisoRegressor {
    /// The nominal robot: its augmented chain and map (the geometry every column shares).
    robot: Hyriso,
    bodies: [UnitBody; INERTIAL],
    /// The point masses' points, in `bodies` order (for one kinematic pass).
    points: [LinkPoint; INERTIAL],
    point_count: usize,
    /// The unit robots of the reference form (the tests' oracle).
    #[cfg(test)]
    unit: [Hyriso; INERTIAL],
    nominal: Parameters,
    actuation: JVec<ROWS>,
}

/// The one body of a unit robot (every other link massless), as a [`UnitBody`].
fn unit_body(unit: &Hyriso) -> UnitBody {
    let joints = unit.augmented().joints();
    let (link, inertial) = joints
        .iter()
        .enumerate()
        .find(|(_, j)| j.inertial.m != 0.0 || j.inertial.i.norm() != 0.0)
        .map(|(k, j)| (k, j.inertial))
        .expect("a unit robot has one body");
    if inertial.m != 0.0 {
        UnitBody::PointMass(LinkPoint::new(link, inertial.r))
    } else {
        let mut row = [0.0; AUGMENTED];
        for (k, j) in joints.iter().enumerate().take(link + 1) {
            if j.kind == JointKind::Revolute {
                row[k] = 1.0;
            }
        }
        UnitBody::Inertia(row)
    }
}

/// The curvature rows (where K and D act).
const CURVATURE_ROWS: [usize; 2] = [3, 5];

impl HyrisoRegressor {
    /// For the nominal model `nominal` (its Θ and A set the normalisation).
    pub fn new(nominal: &HyrisoParams) -> Self {
        let unit: [Hyriso; INERTIAL] =
            std::array::from_fn(|j| hyriso_from(&unit_inertial(nominal, j)));
        let bodies: [UnitBody; INERTIAL] = std::array::from_fn(|j| unit_body(&unit[j]));
        let mut points = [LinkPoint::new(0, Vector3::zeros()); INERTIAL];
        let mut point_count = 0;
        for b in &bodies {
            if let UnitBody::PointMass(p) = b {
                points[point_count] = *p;
                point_count += 1;
            }
        }
        Self {
            robot: hyriso_from(nominal),
            bodies,
            points,
            point_count,
            #[cfg(test)]
            unit,
            nominal: parameters_of(nominal),
            actuation: actuation_of(nominal),
        }
    }

    /// Y(q, q̇, v, a), physical (the point-mass form, module docs).
    pub fn physical(
        &self,
        q: &JVec<ROWS>,
        qd: &JVec<ROWS>,
        v: &JVec<ROWS>,
        a: &JVec<ROWS>,
    ) -> Regressor {
        let chain = self.robot.augmented();
        let s = self.robot.augmented_state(q, qd);
        let jxi = s.jxi;
        // J̇ξ(q̇) v: the map's part of the second derivative.
        let jxi_dot_v = self.robot.jxi_dot(q, qd) * v;
        // B_aug(ξ̇, u) for u = Jξ v by polarisation of the augmented J̇(w) w.
        let u = jxi * v;
        let empty = PointKinematics {
            position: Vector3::zeros(),
            jacobian: SMatrix::zeros(),
            jdot_qd: Vector3::zeros(),
        };
        let mut plus = [empty; INERTIAL];
        let mut minus = [empty; INERTIAL];
        let points = &self.points[..self.point_count];
        chain
            .link_points_kinematics(&s.xi, &(s.xid + u), points, &mut plus)
            .expect("the unit bodies' links are on the chain");
        chain
            .link_points_kinematics(&s.xi, &(s.xid - u), points, &mut minus)
            .expect("the unit bodies' links are on the chain");
        let g = chain.gravity;
        let mut y = Regressor::zeros();
        let mut next_point = 0;
        for (j, body) in self.bodies.iter().enumerate() {
            let col = match body {
                UnitBody::PointMass(_) => {
                    let k = &plus[next_point];
                    let b = (k.jdot_qd - minus[next_point].jdot_qd) * 0.25;
                    next_point += 1;
                    let jq = k.jacobian * jxi;
                    jq.transpose() * (jq * a + b + k.jacobian * jxi_dot_v - g)
                }
                UnitBody::Inertia(row) => {
                    let row = nalgebra::SMatrix::<f64, 1, AUGMENTED>::from_row_slice(row);
                    let jw = row * jxi;
                    jw.transpose() * (jw * a + row * jxi_dot_v)
                }
            };
            y.set_column(j, &col);
        }
        for (k, row) in CURVATURE_ROWS.iter().enumerate() {
            y[(*row, INERTIAL + k)] = q[*row];
            y[(*row, INERTIAL + 2 + k)] = v[*row];
        }
        y
    }

    /// Y(q, q̇, v, a), physical, from the unit robots' mass, Christoffel and gravity terms
    /// (12 of each per call): the definition, the oracle of the point-mass form.
    #[cfg(test)]
    fn physical_reference(
        &self,
        q: &JVec<ROWS>,
        qd: &JVec<ROWS>,
        v: &JVec<ROWS>,
        a: &JVec<ROWS>,
    ) -> Regressor {
        let mut y = Regressor::zeros();
        for (j, robot) in self.unit.iter().enumerate() {
            let col =
                robot.mass_matrix(q) * a + robot.coriolis_matrix(q, qd) * v + robot.gravity(q);
            y.set_column(j, &col);
        }
        for (k, row) in CURVATURE_ROWS.iter().enumerate() {
            y[(*row, INERTIAL + k)] = q[*row];
            y[(*row, INERTIAL + 2 + k)] = v[*row];
        }
        y
    }

    /// `C(q, q̇) v` of a robot with this geometry and the parameters `theta`, C the
    /// Christoffel matrix the regressor uses (module docs): the inertial columns of
    /// `Y(q, q̇, v, 0) − Y(q, q̇, 0, 0)` weighted by Θ.
    pub fn christoffel_times(
        &self,
        theta: &Parameters,
        q: &JVec<ROWS>,
        qd: &JVec<ROWS>,
        v: &JVec<ROWS>,
    ) -> JVec<ROWS> {
        let zero = JVec::<ROWS>::zeros();
        let y = self.physical(q, qd, v, &zero) - self.physical(q, qd, &zero, &zero);
        let mut out = JVec::<ROWS>::zeros();
        for j in 0..INERTIAL {
            out += y.column(j) * theta[j];
        }
        out
    }

    /// Y_2 of a physical Y: row i, block i, column j = Y_ij θ_nom,j / a_nom,i.
    pub fn per_row(&self, y: &Regressor) -> RowRegressor {
        let mut y2 = RowRegressor::zeros();
        for i in 0..ROWS {
            for j in 0..PARAMETERS {
                y2[(i, i * PARAMETERS + j)] = y[(i, j)] * self.nominal[j] / self.actuation[i];
            }
        }
        y2
    }

    /// Θ_2 (normalised) of a robot with parameters `p`: `(θ_j / a_i) / (θ_nom,j / a_nom,i)`,
    /// 0 where the nominal value is 0.
    pub fn row_parameters(&self, p: &HyrisoParams) -> RowParameters {
        let theta = parameters_of(p);
        let act = actuation_of(p);
        RowParameters::from_fn(|k, _| {
            let (i, j) = (k / PARAMETERS, k % PARAMETERS);
            if self.nominal[j] == 0.0 {
                0.0
            } else {
                (theta[j] / act[i]) / (self.nominal[j] / self.actuation[i])
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::JMat;

    fn perturbed() -> HyrisoParams {
        // The spec's uncertainty pattern, in reverse (the "true" robot off the nominal one).
        let mut p = HyrisoParams::nominal();
        for m in p.rigid_mass.iter_mut().chain(p.soft_mass.iter_mut()) {
            *m *= 1.25;
        }
        for m in p.motor_mass.iter_mut().chain(p.motor_inertia.iter_mut()) {
            *m *= 0.9;
        }
        p.ee_mass *= 1.1;
        p.ee_inertia *= 0.8;
        p.stiffness = [p.stiffness[0] / 1.3, p.stiffness[1] * 1.2];
        p.damping = [p.damping[0] / 0.7, p.damping[1] * 0.9];
        p.soft_actuation = [p.soft_actuation[0] / 0.7, p.soft_actuation[1] * 1.1];
        p.joint_actuation = [0.9, 1.1, 1.05, 0.95];
        p
    }

    /// H9: Y_2 Θ_2 = M_0 a + C_0 v + D_0 v + K_0 q + G_0 (= A⁻¹ of the physical form) for a
    /// robot off the nominal one, at random states, to 1e-10 (relative to the row's size).
    #[test]
    fn h9_the_per_row_regressor_reproduces_the_dynamics() {
        let nominal = HyrisoParams::nominal();
        let reg = HyrisoRegressor::new(&nominal);
        let p = perturbed();
        let truth = hyriso_from(&p);
        let theta2 = reg.row_parameters(&p);
        let a_true = actuation_of(&p);
        let mut rnd = crate::control::hyriso::test_rng(0x2545_f491_4f6c_dd1d_u64);
        for _ in 0..20 {
            let q = JVec::<6>::from_fn(|_, _| 1.2 * rnd());
            let qd = JVec::<6>::from_fn(|_, _| 2.0 * rnd());
            // v = q̇: C q̇ does not depend on how C is factorised (the model's is not the
            // Christoffel matrix the regressor uses, see below); C at v ≠ q̇ is checked
            // against the Christoffel symbols in its own test.
            let _ = rnd();
            let v = qd;
            let a = JVec::<6>::from_fn(|_, _| 5.0 * rnd());
            let physical = truth.mass_matrix(&q) * a
                + truth.coriolis_matrix(&q, &qd) * v
                + truth.damping_matrix() * v
                + truth.stiffness_matrix() * q
                + truth.gravity(&q);
            // Y Θ with the true Θ (physical form).
            let y = reg.physical(&q, &qd, &v, &a);
            let err = (y * parameters_of(&p) - physical).norm();
            assert!(err <= 1e-10 * physical.norm().max(1.0), "physical: {err}");
            // Per row, in actuator units.
            let expected = JMat::<6>::from_diagonal(&a_true.map(|x| 1.0 / x)) * physical;
            let got = reg.per_row(&y) * theta2;
            let err = (got - expected).norm();
            assert!(err <= 1e-10 * expected.norm().max(1.0), "per row: {err}");
        }
    }

    /// The point-mass form equals the unit robots' dynamics column by column, at random states
    /// including large curvatures, to 1e-10 relative, wherever that comparison is free of the
    /// choice of C: at v = q̇ (C q̇ is the same for every factorisation) and at q̇ = 0 (M a).
    /// At v ≠ q̇ they differ by design: the model's `coriolis_matrix` of the hybrid robot is a
    /// valid factorisation (Ṁ − 2C skew) but not the Christoffel one, and the regressor uses
    /// the Christoffel matrix (next test).
    #[test]
    fn the_point_mass_form_equals_the_unit_robots_dynamics() {
        let reg = HyrisoRegressor::new(&HyrisoParams::nominal());
        let mut rnd = crate::control::hyriso::test_rng(0x9e37_79b9_7f4a_7c15_u64);
        for _ in 0..50 {
            let q = JVec::<6>::from_fn(|_, _| 1.5 * rnd());
            let qd = JVec::<6>::from_fn(|_, _| 3.0 * rnd());
            let v = JVec::<6>::from_fn(|_, _| 3.0 * rnd());
            let a = JVec::<6>::from_fn(|_, _| 10.0 * rnd());
            for (qd, v) in [(qd, qd), (JVec::zeros(), v)] {
                let fast = reg.physical(&q, &qd, &v, &a);
                let reference = reg.physical_reference(&q, &qd, &v, &a);
                for j in 0..PARAMETERS {
                    let (f, r) = (fast.column(j), reference.column(j));
                    let err = (f - r).norm();
                    assert!(
                        err <= 1e-10 * r.norm().max(1e-3),
                        "column {j} ({}): {err:e}\nfast {f}\nreference {r}",
                        PARAMETER_NAMES[j]
                    );
                }
            }
        }
    }

    /// The regressor's C (its inertial columns at a = 0, linear in v) is the Christoffel matrix
    /// of each unit robot's M(q), `C_ij = Σ_k ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k`, with M's
    /// derivatives by central differences (h = 1e-6): to 1e-7 relative.
    #[test]
    fn the_regressors_coriolis_matrix_is_the_christoffel_one() {
        let reg = HyrisoRegressor::new(&HyrisoParams::nominal());
        let mut rnd = crate::control::hyriso::test_rng(0x1234_5678_9abc_def1_u64);
        let h = 1e-6;
        for _ in 0..5 {
            let q = JVec::<6>::from_fn(|_, _| 1.2 * rnd());
            let qd = JVec::<6>::from_fn(|_, _| 2.0 * rnd());
            for (j, robot) in reg.unit.iter().enumerate() {
                let dm: Vec<JMat<6>> = (0..6)
                    .map(|k| {
                        let mut e = JVec::<6>::zeros();
                        e[k] = h;
                        (robot.mass_matrix(&(q + e)) - robot.mass_matrix(&(q - e))) / (2.0 * h)
                    })
                    .collect();
                let mut christoffel = JMat::<6>::zeros();
                for r in 0..6 {
                    for c in 0..6 {
                        for k in 0..6 {
                            christoffel[(r, c)] +=
                                0.5 * (dm[k][(r, c)] + dm[c][(r, k)] - dm[r][(c, k)]) * qd[k];
                        }
                    }
                }
                let mut c = JMat::<6>::zeros();
                for i in 0..6 {
                    let mut e = JVec::<6>::zeros();
                    e[i] = 1.0;
                    let y = reg.physical(&q, &qd, &e, &JVec::zeros())
                        - reg.physical(&q, &qd, &JVec::zeros(), &JVec::zeros());
                    c.set_column(i, &y.column(j));
                }
                let err = (c - christoffel).norm();
                assert!(
                    err <= 1e-7 * christoffel.norm().max(1e-3),
                    "column {j} ({}): {err:e}",
                    PARAMETER_NAMES[j]
                );
            }
        }
    }

    /// Θ_2 of the nominal robot is 1 wherever the nominal parameter is not zero.
    #[test]
    fn the_nominal_row_parameters_are_ones() {
        let nominal = HyrisoParams::nominal();
        let reg = HyrisoRegressor::new(&nominal);
        let t = reg.row_parameters(&nominal);
        let theta = parameters_of(&nominal);
        for k in 0..ROW_PARAMETERS {
            let j = k % PARAMETERS;
            let want = if theta[j] == 0.0 { 0.0 } else { 1.0 };
            assert!((t[k] - want).abs() < 1e-15, "{k}: {}", t[k]);
        }
    }
}
