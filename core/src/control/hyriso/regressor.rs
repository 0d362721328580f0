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
//! and inertias; K and D are diagonal). The unit robots are built once, at construction.
//!
//! Per-row form: with the actuator map τ = A p, row i of (4) is (1/a_i) Y_i Θ. The review
//! writes `Y_2 Θ_2 = M_0 a + C_0 v + D_0 v + K_0 q + G_0` with M_0 = A⁻¹M, which is not
//! symmetric for a non-scalar A, so its Lyapunov argument fails. The spec's fix, used here:
//! Θ_2 stacks one copy of Θ per row, divided by that row's a_i, and Y_2 is block-diagonal in
//! rows; then A Y_2 Θ̃_2 = Y_2 A_blk Θ̃_2 and the Slotine–Li argument holds with the same
//! adaptation law. Normalised (spec): the entries of Θ_2 are ratios to the nominal values,
//! `(θ_j / a_i) / (θ_nom,j / a_nom,i)`, so Θ_2 = 1 for the nominal robot and Γ = γ I is
//! meaningful; Y_2's columns carry the nominal values.

use nalgebra::{SMatrix, SVector};

use crate::model::{hyriso_from, Hyriso, HyrisoParams, JVec, RobotModel};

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

/// Builds Y and Y_2 for robots with the geometry of `nominal` (lengths are not estimated).
pub struct HyrisoRegressor {
    unit: [Hyriso; INERTIAL],
    nominal: Parameters,
    actuation: JVec<ROWS>,
}

/// The curvature rows (where K and D act).
const CURVATURE_ROWS: [usize; 2] = [3, 5];

impl HyrisoRegressor {
    /// For the nominal model `nominal` (its Θ and A set the normalisation).
    pub fn new(nominal: &HyrisoParams) -> Self {
        Self {
            unit: std::array::from_fn(|j| hyriso_from(&unit_inertial(nominal, j))),
            nominal: parameters_of(nominal),
            actuation: actuation_of(nominal),
        }
    }

    /// Y(q, q̇, v, a), physical.
    pub fn physical(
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
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..20 {
            let q = JVec::<6>::from_fn(|_, _| 1.2 * rnd());
            let qd = JVec::<6>::from_fn(|_, _| 2.0 * rnd());
            let v = JVec::<6>::from_fn(|_, _| 2.0 * rnd());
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
