//! Joint-level computed torque, `u_j` of Tan, Xi & Wang (2004), eq. (2.1).

use super::{ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller, Reference};
use crate::model::{JVec, RobotModel};

/// Gains of [`JointComputedTorque`]. They act on the error *acceleration*, so they are
/// independent of the robot's inertia.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointGains<const N: usize> {
    /// Position gain per joint, 1/s^2.
    pub kp: JVec<N>,
    /// Velocity gain per joint, 1/s.
    pub kv: JVec<N>,
}

impl<const N: usize> JointGains<N> {
    pub fn uniform(kp: f64, kv: f64) -> Self {
        Self {
            kp: JVec::repeat(kp),
            kv: JVec::repeat(kv),
        }
    }
}

impl JointGains<6> {
    /// The PUMA 560 gains of Tan, Xi & Wang (2004), Section 5: KPq, KVq.
    pub fn tan2004_puma560() -> Self {
        Self {
            kp: JVec::<6>::from([2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0]),
            kv: JVec::<6>::from([50.2, 50.5, 50.1, 36.0, 36.0, 36.0]),
        }
    }
}

/// `u_j = M(q) (qdd_d + KV (qd_d - qd) + KP (q_d - q)) + C(q, qd) qd + g(q) - F(qd_d)`.
///
/// Friction is compensated at the *desired* velocity, not the measured one: the PUMA's
/// Coulomb friction reflected through the gears is up to 25 N m, and switching it on the sign
/// of a noisy measured velocity chatters at rest; the Coulomb step is also ramped over
/// +-[`super::FRICTION_BLEND_VELOCITY`] ([`super::friction_at_reference`]). With a task-space reference (this controller
/// only tracks joint references) it holds the position captured at [`Controller::reset`].
#[derive(Clone, Copy, Debug)]
pub struct JointComputedTorque<const N: usize> {
    pub gains: JointGains<N>,
    anchor: JVec<N>,
}

impl<const N: usize> JointComputedTorque<N> {
    pub fn new(gains: JointGains<N>) -> Self {
        Self {
            gains,
            anchor: JVec::zeros(),
        }
    }

    /// The control law for an explicit joint reference (shared with the hybrid controller).
    pub fn torque(
        &self,
        model: &dyn RobotModel<N>,
        q: &JVec<N>,
        qd: &JVec<N>,
        q_d: &JVec<N>,
        qd_d: &JVec<N>,
        qdd_d: &JVec<N>,
    ) -> JVec<N> {
        let e = q_d - q;
        let ed = qd_d - qd;
        let qdd_cmd = qdd_d + self.gains.kv.component_mul(&ed) + self.gains.kp.component_mul(&e);
        let terms_mass = model.mass_matrix(q);
        terms_mass * qdd_cmd + model.coriolis(q, qd) + model.gravity(q)
            - super::friction_at_reference(model, q, qd_d)
    }
}

impl<const N: usize> Controller<N> for JointComputedTorque<N> {
    fn name(&self) -> &'static str {
        "joint"
    }

    fn reset(&mut self, _model: &dyn RobotModel<N>, q: &JVec<N>, _qd: &JVec<N>) {
        self.anchor = *q;
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        let (q_d, qd_d, qdd_d) = match &input.reference {
            Reference::Joint(r) => (r.q, r.qd, r.qdd),
            Reference::Task(_) => (self.anchor, JVec::zeros(), JVec::zeros()),
        };
        let tau = self.torque(model, &input.q, &input.qd, &q_d, &qd_d, &qdd_d);
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode: ControlMode::Joint,
                ms2: 1.0,
                joint_error: (q_d - input.q).norm(),
                task_error: f64::NAN,
                gamma: [f64::NAN; 3],
                ..Default::default()
            },
        }
    }
}
