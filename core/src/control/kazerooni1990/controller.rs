//! The compliance controller of Kazerooni (1990), one period:
//!
//! ```text
//! f    = −w_f                         force of the robot on the environment (base), N
//! d    = H f                          ComplianceFilter: H0/(T s + 1) along the wall normal
//! e    = r − d                        compliant command (task position rows), m
//! θ_d  = kin⁻¹(e)                     Newton on the position rows, warm-started (same branch)
//! θ̇_d  = J(θ_d)⁻¹ ṙ                   (rates = command; compliant: J⁻¹ (ṙ − ḋ))
//! θ̈_d  = J(θ_d)⁻¹ (r̈ − J̇(θ_d) θ̇_d)
//! τ    = Kp (θ_d − θ) + Kv (θ̇_d − θ̇) + M̂(θ_d) θ̈_d + Ĉ(θ_d, θ̇_d)          (2)
//! ```
//!
//! Ĉ includes gravity (the paper's C holds Coriolis, centrifugal and gravity forces); M̂, Ĉ
//! are the loop's model at the desired state. One law everywhere: free space is `f = 0`,
//! where `e = r` exactly (claim K7). Each period the margin of the sufficient condition (14)
//! is evaluated at the measured q: σmin(J Kp⁻¹ Jᵀ), its running infimum since the last reset,
//! and `inf σmin / H0` (below 1 the condition no longer guarantees stable contact).

use super::error::ComplianceError;
use super::params::{ComplianceParams, DesiredRates};
use crate::control::{
    ComplianceFilter, ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller,
    Reference,
};
use crate::model::{cartesian_compliance, compliance_rows, GainInverse, JMat, JVec, RobotModel};
use nalgebra::{Vector3, Vector6};

/// Diagnostic slots of the controller, in order.
pub const COMPLIANCE_DIAGNOSTICS: &[&str] = &[
    "force_normal_n",
    "compliance_displacement_m",
    "sigma_min_m_per_n",
    "sigma_min_inf_m_per_n",
    crate::control::CONTACT_MARGIN_DIAGNOSTIC,
    "ik_residual_m",
];

/// Newton iterations of kin⁻¹ per period (from last period's θ_d it converges in 2-3).
const IK_ITERATIONS: usize = 20;
/// Stop when the position residual is below this, m.
const IK_TOLERANCE: f64 = 1e-12;
/// Damping of the Newton step near a singularity, m² (negligible against J Jᵀ away from it).
const IK_DAMPING: f64 = 1e-12;

/// The compliance controller for an `N`-joint arm whose task space has `N` position rows.
#[derive(Clone, Copy, Debug)]
pub struct Compliance<const N: usize> {
    rows: [usize; N],
    kp: JVec<N>,
    kv: JVec<N>,
    kp_inv: GainInverse<N>,
    h0: f64,
    normal: Vector3<f64>,
    rates: DesiredRates,
    t_filter: f64,
    /// The period the filter is discretised for, s (rebuilt when the loop's differs).
    period: f64,
    filter: ComplianceFilter,
    /// Last period's θ_d, the warm start of the next inverse kinematics.
    theta_d: JVec<N>,
    sigma_min_inf: f64,
}

fn pick<const N: usize>(v: &Vector6<f64>, rows: &[usize; N]) -> JVec<N> {
    JVec::from_fn(|i, _| v[rows[i]])
}

fn pick3<const N: usize>(v: &Vector3<f64>, rows: &[usize; N]) -> JVec<N> {
    JVec::from_fn(|i, _| v[rows[i]])
}

impl<const N: usize> Compliance<N> {
    /// Build from `params` for `model` (its task rows) at control period `dt` (s).
    pub fn new(
        params: &ComplianceParams,
        model: &dyn RobotModel<N>,
        dt: f64,
    ) -> Result<Self, ComplianceError> {
        params.validate_scalars()?;
        let rows = compliance_rows(model)?;
        let kp = params.kp::<N>()?;
        let kv = params.kv::<N>()?;
        let normal = params.normal()?;
        Ok(Self {
            rows,
            kp,
            kv,
            kp_inv: GainInverse::diagonal(&kp)?,
            h0: params.h0,
            normal,
            rates: params.rates()?,
            t_filter: params.t_filter,
            period: dt,
            filter: ComplianceFilter::normal_only(normal, params.h0, params.t_filter, dt)?,
            theta_d: JVec::zeros(),
            sigma_min_inf: f64::INFINITY,
        })
    }

    /// H0, m/N: σmax(Q) of the first-order compliance (claim K1).
    pub fn h0(&self) -> f64 {
        self.h0
    }

    /// The running infimum of σmin(J Kp⁻¹ Jᵀ) at the measured q since the last reset, m/N.
    pub fn sigma_min_inf(&self) -> f64 {
        self.sigma_min_inf
    }

    /// The task rows the controller works on.
    pub fn rows(&self) -> &[usize; N] {
        &self.rows
    }

    /// Square position Jacobian at `q`.
    fn jacobian(&self, model: &dyn RobotModel<N>, q: &JVec<N>) -> JMat<N> {
        let j6 = model.jacobian(q);
        JMat::from_fn(|r, c| j6[(self.rows[r], c)])
    }

    fn position(&self, model: &dyn RobotModel<N>, q: &JVec<N>) -> JVec<N> {
        pick3(&model.fk(q).translation.vector, &self.rows)
    }

    /// `J⁻¹ x`, damped near a singularity (exact to rounding elsewhere).
    fn solve(j: &JMat<N>, x: &JVec<N>) -> JVec<N> {
        let a = j * j.transpose() + JMat::identity() * IK_DAMPING;
        match a.try_inverse() {
            Some(inv) => j.transpose() * (inv * x),
            None => JVec::zeros(),
        }
    }

    /// kin⁻¹(e) from the warm start; the residual, m.
    fn inverse_kinematics(&mut self, model: &dyn RobotModel<N>, e: &JVec<N>) -> f64 {
        let mut q = self.theta_d;
        let mut residual = e - self.position(model, &q);
        for _ in 0..IK_ITERATIONS {
            // NaN stops too.
            if residual.norm().partial_cmp(&IK_TOLERANCE) != Some(std::cmp::Ordering::Greater) {
                break;
            }
            q += Self::solve(&self.jacobian(model, &q), &residual);
            residual = e - self.position(model, &q);
        }
        if q.iter().all(|v| v.is_finite()) {
            self.theta_d = q;
        }
        residual.norm()
    }

    /// The commanded position, velocity and acceleration on the task rows.
    fn command(
        &self,
        model: &dyn RobotModel<N>,
        reference: &Reference<N>,
    ) -> (JVec<N>, JVec<N>, JVec<N>) {
        match reference {
            Reference::Task(r) => (
                pick3(&r.pose.translation.vector, &self.rows),
                pick(&r.twist, &self.rows),
                pick(&r.accel, &self.rows),
            ),
            // A joint reference (holding): its task-space image.
            Reference::Joint(j) => {
                let jac = model.jacobian(&j.q);
                let v = jac * j.qd;
                let a = jac * j.qdd + model.jdot_qd(&j.q, &j.qd);
                (
                    self.position(model, &j.q),
                    pick(&v, &self.rows),
                    pick(&a, &self.rows),
                )
            }
        }
    }
}

impl<const N: usize> Controller<N> for Compliance<N> {
    fn name(&self) -> &'static str {
        "compliance"
    }

    fn reset(&mut self, _model: &dyn RobotModel<N>, q: &JVec<N>, _qd: &JVec<N>) {
        self.filter.reset();
        self.theta_d = *q;
        self.sigma_min_inf = f64::INFINITY;
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        // The daemon builds its controllers before it knows the loop's period: adopt the
        // period the loop runs at (no allocation; the filter is plain data).
        if input.dt != self.period && input.dt.is_finite() && input.dt > 0.0 {
            if let Ok(f) =
                ComplianceFilter::normal_only(self.normal, self.h0, self.t_filter, input.dt)
            {
                self.filter = f;
                self.period = input.dt;
            }
        }
        let (r, rd, rdd) = self.command(model, &input.reference);
        // f = −w: the force the robot applies to the environment.
        let f = -input.wrench.fixed_rows::<3>(0).into_owned();
        let d = self.filter.step(&f);
        let e = r - pick3(&d, &self.rows);
        let ik_residual = self.inverse_kinematics(model, &e);
        let theta_d = self.theta_d;
        let jd = self.jacobian(model, &theta_d);
        let rate = match self.rates {
            DesiredRates::Command => rd,
            DesiredRates::Compliant => rd - pick3(&self.filter.displacement_rate(&f), &self.rows),
        };
        let theta_dd = Self::solve(&jd, &rate);
        let terms = model.cycle_terms(&theta_d, &theta_dd);
        let theta_ddd = Self::solve(&jd, &(rdd - pick(&terms.jdot_qd, &self.rows)));
        let tau = self.kp.component_mul(&(theta_d - input.q))
            + self.kv.component_mul(&(theta_dd - input.qd))
            + terms.mass * theta_ddd
            + terms.coriolis
            + terms.gravity;

        // The online margin of (14) at the measured q.
        let c = cartesian_compliance(model, &self.rows, &self.kp_inv, &input.q);
        let sigma_min = c.sigma_min();
        if sigma_min < self.sigma_min_inf {
            self.sigma_min_inf = sigma_min;
        }
        let margin = if self.h0 > 0.0 {
            self.sigma_min_inf / self.h0
        } else {
            f64::INFINITY
        };
        let mut diagnostics = ControlDiagnostics {
            mode: ControlMode::Joint,
            gamma: [f64::NAN; 3],
            lambda: f64::NAN,
            task_error: (r - self.position(model, &input.q)).norm(),
            joint_error: (theta_d - input.q).norm(),
            ..ControlDiagnostics::default()
        };
        let x = &mut diagnostics.extra;
        // Along the wall normal (out of the wall): the pressing force and the retreat.
        x[0] = self.normal.dot(&input.wrench.fixed_rows::<3>(0));
        x[1] = -self.normal.dot(&d);
        x[2] = sigma_min;
        x[3] = self.sigma_min_inf;
        x[4] = margin;
        x[5] = ik_residual;
        ControlOutput { tau, diagnostics }
    }

    fn diagnostic_names(&self) -> &'static [&'static str] {
        COMPLIANCE_DIAGNOSTICS
    }

    fn takes_task_references(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{JointReference, TaskReference};
    use crate::model::ddarm;
    use nalgebra::{Isometry3, Translation3};

    fn input(q: JVec<2>, reference: Reference<2>, wrench: Vector6<f64>) -> ControlInput<2> {
        ControlInput {
            t: 0.0,
            dt: 1e-3,
            q,
            qd: JVec::zeros(),
            tau_measured: JVec::zeros(),
            wrench,
            reference,
            goal: reference,
        }
    }

    #[test]
    fn at_rest_on_its_own_pose_it_commands_the_model_torque_only() {
        let m = ddarm();
        let q = JVec::<2>::new(-0.7, 1.4);
        let mut c = Compliance::<2>::new(&ComplianceParams::default(), &m, 1e-3).unwrap();
        c.reset(&m, &q, &JVec::zeros());
        let hold = Reference::Joint(JointReference::at_rest(q));
        let out = c.step(&m, &input(q, hold, Vector6::zeros()));
        let g = m.gravity(&q);
        assert!((out.tau - g).norm() < 1e-9, "{} vs {g}", out.tau);
        assert!(out.diagnostics.extra[5] < 1e-12);
    }

    #[test]
    fn a_reference_off_the_pose_pulls_through_kp_on_the_inverse_kinematics() {
        let m = ddarm();
        let q = JVec::<2>::new(-0.7, 1.4);
        let target = JVec::<2>::new(-0.69, 1.41);
        let p = m.fk(&target).translation.vector;
        let mut c = Compliance::<2>::new(&ComplianceParams::default(), &m, 1e-3).unwrap();
        c.reset(&m, &q, &JVec::zeros());
        let r = Reference::Task(TaskReference::at_rest(Isometry3::from_parts(
            Translation3::from(p),
            Default::default(),
        )));
        let out = c.step(&m, &input(q, r, Vector6::zeros()));
        let expected = JVec::<2>::new(300.0 * 0.01, 150.0 * 0.01) + m.gravity(&target);
        assert!((out.tau - expected).norm() < 1e-8, "{}", out.tau);
    }

    #[test]
    fn a_pressing_force_retreats_the_command_along_the_normal_only() {
        let m = ddarm();
        let q = JVec::<2>::new(-0.7, 1.4);
        let params = ComplianceParams {
            t_filter: 0.0,
            ..ComplianceParams::default()
        };
        let mut c = Compliance::<2>::new(&params, &m, 1e-3).unwrap();
        c.reset(&m, &q, &JVec::zeros());
        let hold = Reference::Joint(JointReference::at_rest(q));
        // The wall pushes back along its normal (−x) with 10 N, and 3 N along y.
        let w = Vector6::new(-10.0, 3.0, 0.0, 0.0, 0.0, 0.0);
        let out = c.step(&m, &input(q, hold, w));
        let x = out.diagnostics.extra;
        assert!((x[0] - 10.0).abs() < 1e-12, "force_normal {}", x[0]);
        assert!((x[1] - 0.003).abs() < 1e-15, "displacement {}", x[1]);
        // θ_d reaches e = fk(q) − 3 mm x: the arm is asked to retreat from the wall.
        let e = m.fk(&q).translation.vector - Vector3::new(0.003, 0.0, 0.0);
        let got = m.fk(&c.theta_d).translation.vector;
        assert!((got - e).xy().norm() < 1e-12);
    }

    #[test]
    fn bad_settings_are_refused_with_their_names() {
        let m = ddarm();
        let p = |f: fn(&mut ComplianceParams)| {
            let mut p = ComplianceParams::default();
            f(&mut p);
            Compliance::<2>::new(&p, &m, 1e-3).unwrap_err().to_string()
        };
        assert_eq!(
            p(|p| p.kp = vec![300.0]),
            "kp: 1 values given, the robot has 2 joints"
        );
        assert_eq!(p(|p| p.kv[1] = -1.0), "kv: must be finite and >= 0, got -1");
        assert_eq!(
            p(|p| p.h0 = f64::NAN),
            "h0: must be finite and >= 0 (m/N), got NaN"
        );
        assert_eq!(
            p(|p| p.rates = "filtered".into()),
            "rates: unknown source 'filtered' (known: command, compliant)"
        );
        assert_eq!(
            p(|p| p.wall_normal = [0.0; 3]),
            "wall_normal: must be a finite non-zero vector, got [0.0, 0.0, 0.0]"
        );
        let err =
            Compliance::<6>::new(&ComplianceParams::default(), &crate::model::puma560(), 1e-3)
                .unwrap_err()
                .to_string();
        assert!(
            err.starts_with("compliance bound: robot puma560 has 3"),
            "{err}"
        );
    }
}
