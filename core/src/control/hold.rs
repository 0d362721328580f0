//! `hold`: joint PD with gravity compensation about a held position.

use super::{ControlDiagnostics, ControlInput, ControlMode, ControlOutput, Controller, Reference};
use crate::model::{JVec, RobotModel};

/// Gains of [`Hold`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldGains<const N: usize> {
    /// Position gain per joint, N m/rad.
    pub kp: JVec<N>,
    /// Velocity (damping) gain per joint, N m s/rad.
    pub kd: JVec<N>,
}

impl<const N: usize> HoldGains<N> {
    pub fn uniform(kp: f64, kd: f64) -> Self {
        Self {
            kp: JVec::repeat(kp),
            kd: JVec::repeat(kd),
        }
    }
}

/// `tau = Kp (q_hold - q) + Kd (qd_ref - qd) + g(q)`.
///
/// The held position is the joint reference when the loop supplies one (the loop holds by
/// handing a joint reference at rest), otherwise the position captured by [`Controller::reset`].
/// With exact gravity compensation the steady-state error is zero whatever the gains; the
/// gains set stiffness against disturbances and friction.
#[derive(Clone, Copy, Debug)]
pub struct Hold<const N: usize> {
    pub gains: HoldGains<N>,
    anchor: JVec<N>,
}

impl<const N: usize> Hold<N> {
    pub fn new(gains: HoldGains<N>) -> Self {
        Self {
            gains,
            anchor: JVec::zeros(),
        }
    }
}

impl<const N: usize> Controller<N> for Hold<N> {
    fn name(&self) -> &'static str {
        "hold"
    }

    fn reset(&mut self, _model: &dyn RobotModel<N>, q: &JVec<N>, _qd: &JVec<N>) {
        self.anchor = *q;
    }

    /// A PD about the reference: Coulomb friction leaves it short of a goal (0.037 rad on the
    /// PUMA 560 base joint after a 0.3 rad move, beyond the default goal tolerance).
    fn tracks_trajectories(&self) -> bool {
        false
    }

    fn step(&mut self, model: &dyn RobotModel<N>, input: &ControlInput<N>) -> ControlOutput<N> {
        let (q_ref, qd_ref) = match &input.reference {
            Reference::Joint(r) => (r.q, r.qd),
            Reference::Task(_) => (self.anchor, JVec::zeros()),
        };
        let e = q_ref - input.q;
        let tau = self.gains.kp.component_mul(&e)
            + self.gains.kd.component_mul(&(qd_ref - input.qd))
            + model.gravity(&input.q);
        ControlOutput {
            tau,
            diagnostics: ControlDiagnostics {
                mode: ControlMode::Hold,
                joint_error: e.norm(),
                task_error: f64::NAN,
                gamma: [f64::NAN; 3],
                lambda: 0.0,
                ..Default::default()
            },
        }
    }
}
