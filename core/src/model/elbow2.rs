//! The two-link elbow of Soltanpour & Shafiei 2009 (robust backstepping, circle tracking).
//!
//! Parameters from the paper's Table 1 (garbled in the seed; the reading is documented in
//! docs/models.md and in `core/data/elbow2.toml`): L = 1, 1 m; Lc = 0.5, 0.5 m; m = 15, 6 kg;
//! I = 5, 2 kg m^2 about the centres of mass; viscous and static friction Fd = Fs = 1;
//! disturbance amplitudes Td = 50, 10 N m. Planar in the vertical plane (gravity along -y).

use super::{ChainPerturbation, JVec, RobotFile, RobotModel, SerialChain};
use crate::sim::Environment;
use nalgebra::Vector6;

/// The project's elbow2 definition.
pub const ELBOW2_TOML: &str = include_str!("../../data/elbow2.toml");

/// The paper's estimate gain: "the link's parameters are estimated by a gain of 0.9 from
/// the real values given in Table 1".
pub const ELBOW2_ESTIMATE_GAIN: f64 = 0.9;

/// The parsed elbow2 robot file (named configurations `start`, `zero`).
pub fn elbow2_file() -> RobotFile {
    RobotFile::from_toml_str(ELBOW2_TOML).expect("embedded elbow2.toml is valid")
}

/// The true elbow2 (the plant): Table 1 with friction.
pub fn elbow2() -> SerialChain<2> {
    elbow2_file()
        .to_chain::<2>()
        .expect("embedded elbow2.toml is valid")
}

/// The controller's model of the elbow: every Table-1 parameter (L, Lc, m, I, Fs, Fd)
/// multiplied by `gain` (the paper uses [`ELBOW2_ESTIMATE_GAIN`] = 0.9). Lengths are scaled
/// too, because the paper's controllers are designed for uncertain kinematics as well as
/// dynamics. For a dynamics-only perturbation use `elbow2().to_scaled_dynamics(gain)`.
/// A thin caller of [`SerialChain::perturbed`] with `lengths = gain` and every dynamic factor
/// `gain` (the motors' armature is zero on this direct-drive model); unchecked like
/// [`SerialChain::to_scaled_dynamics`].
pub fn elbow2_estimated(gain: f64) -> SerialChain<2> {
    let mut c = elbow2().scaled_unchecked(&ChainPerturbation::uniform(gain, gain));
    c.set_name("elbow2-estimated");
    c
}

/// The paper's disturbance and unmodelled dynamics `Td`, as a joint torque acting on the
/// plant. The paper gives only the amplitudes (Table 1: 50 and 10 N m); the time course is
/// our choice, `Td_i(t) = amplitude_i sin(omega t)` (docs/models.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elbow2Disturbance {
    /// Amplitudes, N m.
    pub amplitude: [f64; 2],
    /// Angular frequency, rad/s.
    pub omega: f64,
}

impl Elbow2Disturbance {
    /// Table 1 amplitudes at 1 rad/s.
    pub const TABLE1: Elbow2Disturbance = Elbow2Disturbance {
        amplitude: [50.0, 10.0],
        omega: 1.0,
    };

    /// Disturbance torque at time `t` (s), N m.
    pub fn torque(&self, t: f64) -> JVec<2> {
        let s = (self.omega * t).sin();
        JVec::<2>::new(self.amplitude[0] * s, self.amplitude[1] * s)
    }
}

impl Environment<2> for Elbow2Disturbance {
    fn wrench(&self, _: &dyn RobotModel<2>, _: f64, _: &JVec<2>, _: &JVec<2>) -> Vector6<f64> {
        Vector6::zeros()
    }

    fn joint_disturbance(&self, t: f64, _q: &JVec<2>, _qd: &JVec<2>) -> JVec<2> {
        self.torque(t)
    }
}
