//! Deliberately perturbed copies of a serial chain: a controller's nominal model that differs
//! from the plant in its kinematics and its dynamics, separately.
//!
//! Each group has its own factor, per link (a uniform factor is the same value for every
//! link). Exactly this scales, for link `i` (the link moved by joint `i`):
//!
//! | group | what is multiplied by the factor |
//! |---|---|
//! | `lengths` | the translation of joint `i`'s fixed transform (standard DH: `a_i` and `d_i`, and the stored [`Dh`] record, so DH-based singular conditions see the scaled lengths); the joint offset of a prismatic joint (a length; a revolute joint's offset is an angle and is kept); link `i`'s centre of mass `r_i` (link frame); for the last link also the tool translation |
//! | `mass` | link mass `m_i` |
//! | `inertia` | link inertia tensor about its centre of mass `I_i` |
//! | `friction` | viscous `B_i` and both Coulomb values `Tc_i` (motor side; the joint-side friction `G² B`, `G Tc` scales the same way) |
//! | `armature` | rotor inertia `Jm_i` (so the reflected `Jm G²`) |
//!
//! Not changed: DH twists `α_i`, revolute offsets, gear ratios, the base pose, gravity, the
//! joint limits, the task space, the singular-condition function. A length factor does not
//! rescale the inertia tensor about the centre of mass (that is the `inertia` factor's job), so
//! `lengths = k` alone is a purely kinematic error on the positions of joints, centres of mass
//! and the tool; the dynamics change only through those positions.
//!
//! Factor 1 everywhere gives a bit-identical chain (`x * 1.0 == x`, and a DH joint's fixed
//! transform is rebuilt by the same constructor from the same numbers).
//! [`SerialChain::to_scaled_dynamics`] and [`super::elbow2_estimated`] are thin callers.

use super::chain::{Dh, Joint, JointKind, SerialChain};
use super::{HyrisoParams, JVec};
use nalgebra::{Isometry3, Translation3};
use serde::{Deserialize, Serialize};

/// Factors of a perturbed chain, per link. See the module documentation for what each
/// scales.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainPerturbation<const N: usize> {
    pub lengths: JVec<N>,
    pub mass: JVec<N>,
    pub inertia: JVec<N>,
    pub friction: JVec<N>,
    pub armature: JVec<N>,
}

/// A factor that cannot be applied.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PerturbationError {
    /// `link` counts from 1.
    #[error("perturbation: {group} factor of link {link} = {value} must be finite and > 0")]
    Factor {
        group: &'static str,
        link: usize,
        value: f64,
    },
    #[error("perturbation: {group} has {found} per-link factors, the robot has {expected} links")]
    Count {
        group: &'static str,
        expected: usize,
        found: usize,
    },
}

impl<const N: usize> Default for ChainPerturbation<N> {
    fn default() -> Self {
        Self::identity()
    }
}

impl<const N: usize> ChainPerturbation<N> {
    /// Every factor 1: the chain itself.
    pub fn identity() -> Self {
        let one = JVec::<N>::repeat(1.0);
        Self {
            lengths: one,
            mass: one,
            inertia: one,
            friction: one,
            armature: one,
        }
    }

    /// Masses, inertias, friction and armature all times `factor`; kinematics exact.
    pub fn dynamics(factor: f64) -> Self {
        Self::uniform(1.0, factor)
    }

    /// Lengths times `kinematic`, every dynamic parameter times `dynamic`.
    pub fn uniform(kinematic: f64, dynamic: f64) -> Self {
        let d = JVec::<N>::repeat(dynamic);
        Self {
            lengths: JVec::repeat(kinematic),
            mass: d,
            inertia: d,
            friction: d,
            armature: d,
        }
    }

    /// Check every factor (finite and > 0).
    pub fn validate(&self) -> Result<(), PerturbationError> {
        for (group, v) in self.groups() {
            for (link, &value) in v.iter().enumerate() {
                if !(value.is_finite() && value > 0.0) {
                    return Err(PerturbationError::Factor {
                        group,
                        link: link + 1,
                        value,
                    });
                }
            }
        }
        Ok(())
    }

    fn groups(&self) -> [(&'static str, &JVec<N>); 5] {
        [
            ("lengths", &self.lengths),
            ("mass", &self.mass),
            ("inertia", &self.inertia),
            ("friction", &self.friction),
            ("armature", &self.armature),
        ]
    }

    /// Whether every factor is exactly 1.
    pub fn is_identity(&self) -> bool {
        self.groups()
            .iter()
            .all(|(_, v)| v.iter().all(|&x| x == 1.0))
    }
}

impl<const N: usize> SerialChain<N> {
    /// A perturbed copy (factors checked: finite and > 0). The name is kept; set another with
    /// [`SerialChain::set_name`] if the copy should say what it is.
    pub fn perturbed(&self, p: &ChainPerturbation<N>) -> Result<Self, PerturbationError> {
        p.validate()?;
        Ok(self.scaled_unchecked(p))
    }

    /// The scaling itself, without checking the factors (the historical
    /// [`SerialChain::to_scaled_dynamics`] accepts any factor).
    pub(crate) fn scaled_unchecked(&self, p: &ChainPerturbation<N>) -> Self {
        let mut c = self.clone();
        for (i, j) in c.joints.iter_mut().enumerate() {
            scale_joint_lengths(j, p.lengths[i]);
            j.inertial.r *= p.lengths[i];
            j.inertial.m *= p.mass[i];
            j.inertial.i *= p.inertia[i];
            j.drive.b *= p.friction[i];
            j.drive.tc[0] *= p.friction[i];
            j.drive.tc[1] *= p.friction[i];
            j.drive.jm *= p.armature[i];
        }
        if N > 0 {
            let k = p.lengths[N - 1];
            let mut tool = c.tool;
            tool.translation.vector *= k;
            c.tool = tool;
        }
        c
    }
}

fn scale_joint_lengths(j: &mut Joint, k: f64) {
    if j.kind == JointKind::Prismatic {
        j.offset *= k;
    }
    match j.dh {
        Some(dh) if j.kind == JointKind::Revolute => {
            let scaled = Dh {
                a: dh.a * k,
                d: dh.d * k,
                ..dh
            };
            // The same constructor that built the joint, so factor 1 rebuilds the same bits.
            let rebuilt = Joint::revolute_dh(scaled, j.inertial, j.drive);
            j.set_fixed(*rebuilt.fixed());
            j.dh = Some(scaled);
        }
        _ => {
            let fixed = *j.fixed();
            j.set_fixed(Isometry3::from_parts(
                Translation3::from(fixed.translation.vector * k),
                fixed.rotation,
            ));
        }
    }
}

/// One group's factor as written in configuration files and scenario parameters: a number for
/// every link, or one number per link.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Factor {
    Uniform(f64),
    PerLink(Vec<f64>),
}

impl Default for Factor {
    fn default() -> Self {
        Factor::Uniform(1.0)
    }
}

impl Factor {
    fn resolve<const N: usize>(&self, group: &'static str) -> Result<JVec<N>, PerturbationError> {
        match self {
            Factor::Uniform(v) => Ok(JVec::repeat(*v)),
            Factor::PerLink(v) if v.len() == N => Ok(JVec::from_column_slice(v)),
            Factor::PerLink(v) => Err(PerturbationError::Count {
                group,
                expected: N,
                found: v.len(),
            }),
        }
    }
}

/// The serialisable form of [`ChainPerturbation`] (TOML/JSON: `lengths = 0.9`,
/// `mass = [1.0, 0.8]`, ...; missing groups are 1).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerturbationFactors {
    pub lengths: Factor,
    pub mass: Factor,
    pub inertia: Factor,
    pub friction: Factor,
    pub armature: Factor,
}

impl PerturbationFactors {
    /// The factors for an `N`-link chain, checked.
    pub fn resolve<const N: usize>(&self) -> Result<ChainPerturbation<N>, PerturbationError> {
        let p = ChainPerturbation {
            lengths: self.lengths.resolve("lengths")?,
            mass: self.mass.resolve("mass")?,
            inertia: self.inertia.resolve("inertia")?,
            friction: self.friction.resolve("friction")?,
            armature: self.armature.resolve("armature")?,
        };
        p.validate()?;
        Ok(p)
    }
}

/// Factors of a perturbed hybrid rigid-soft robot (`hyriso`): a controller's nominal model
/// (or a plant) that differs from the robot in the parameter groups of the HyRiSo review's
/// uncertainty ("mass, stiffness, damping, and actuation"), one factor each. Exactly this
/// scales, in [`HyrisoParams`]:
///
/// | group | fields |
/// |---|---|
/// | `mass` | `rigid_mass`, `soft_mass`, `motor_mass`, `ee_mass` |
/// | `inertia` | `motor_inertia`, `ee_inertia` |
/// | `stiffness` | `stiffness` (K of both segments) |
/// | `damping` | `damping` (D of both segments) |
/// | `joint_actuation` | `joint_actuation` (A of the four revolute joints) |
/// | `soft_actuation` | `soft_actuation` (A of the two curvatures) |
///
/// Lengths and limits are not changed. Missing groups are 1 (TOML/JSON: `mass = 0.8`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HyrisoPerturbation {
    pub mass: f64,
    pub inertia: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub joint_actuation: f64,
    pub soft_actuation: f64,
}

impl Default for HyrisoPerturbation {
    fn default() -> Self {
        Self {
            mass: 1.0,
            inertia: 1.0,
            stiffness: 1.0,
            damping: 1.0,
            joint_actuation: 1.0,
            soft_actuation: 1.0,
        }
    }
}

/// A hyriso factor that cannot be applied.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("uncertainty.{group}: the factor must be finite and > 0, got {value}")]
pub struct HyrisoPerturbationError {
    pub group: &'static str,
    pub value: f64,
}

impl HyrisoPerturbation {
    /// The spec's controller-side model of HY1a (spec §3.2): masses and inertias × 0.8,
    /// K × 1.3, D × 0.7, soft actuator gains × 0.7, revolute × 1.1.
    pub fn spec_nominal() -> Self {
        Self {
            mass: 0.8,
            inertia: 0.8,
            stiffness: 1.3,
            damping: 0.7,
            joint_actuation: 1.1,
            soft_actuation: 0.7,
        }
    }

    /// Every factor is finite and positive.
    pub fn validate(&self) -> Result<(), HyrisoPerturbationError> {
        for (group, value) in [
            ("mass", self.mass),
            ("inertia", self.inertia),
            ("stiffness", self.stiffness),
            ("damping", self.damping),
            ("joint_actuation", self.joint_actuation),
            ("soft_actuation", self.soft_actuation),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(HyrisoPerturbationError { group, value });
            }
        }
        Ok(())
    }

    /// `params` with every group scaled (call [`Self::validate`] first).
    pub fn apply(&self, params: &HyrisoParams) -> HyrisoParams {
        let mut p = *params;
        let scale = |v: &mut [f64], k: f64| v.iter_mut().for_each(|x| *x *= k);
        scale(&mut p.rigid_mass, self.mass);
        scale(&mut p.soft_mass, self.mass);
        scale(&mut p.motor_mass, self.mass);
        p.ee_mass *= self.mass;
        scale(&mut p.motor_inertia, self.inertia);
        p.ee_inertia *= self.inertia;
        scale(&mut p.stiffness, self.stiffness);
        scale(&mut p.damping, self.damping);
        scale(&mut p.joint_actuation, self.joint_actuation);
        scale(&mut p.soft_actuation, self.soft_actuation);
        p
    }

    pub fn is_identity(&self) -> bool {
        *self == Self::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{elbow2, elbow2_estimated, elbow2_file, puma560, JVec, RobotModel};

    fn states<const N: usize>(count: usize) -> Vec<(JVec<N>, JVec<N>)> {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..count)
            .map(|_| {
                (
                    JVec::<N>::from_fn(|_, _| 3.0 * next()),
                    JVec::<N>::from_fn(|_, _| 2.0 * next()),
                )
            })
            .collect()
    }

    #[test]
    fn identity_is_bit_identical() {
        let m = puma560();
        let p = m.perturbed(&ChainPerturbation::identity()).unwrap();
        assert_eq!(m.joints(), p.joints());
        assert_eq!(m.tool, p.tool);
        // Non-DH joints (hyriso's augmented chain: prismatic joints built from a fixed
        // transform), through the unchanged `to_scaled_dynamics(1.0)` as hyriso calls it.
        let aug = crate::model::hyriso().augmented().clone();
        assert_eq!(aug.to_scaled_dynamics(1.0).joints(), aug.joints());
        let same = aug.perturbed(&ChainPerturbation::identity()).unwrap();
        assert_eq!(same.joints(), aug.joints());
        for (q, qd) in states::<6>(20) {
            assert_eq!(m.mass_matrix(&q), p.mass_matrix(&q));
            assert_eq!(m.gravity(&q), p.gravity(&q));
            assert_eq!(m.coriolis(&q, &qd), p.coriolis(&q, &qd));
            assert_eq!(m.fk(&q), p.fk(&q));
            assert_eq!(m.singular_conditions(&q), p.singular_conditions(&q));
        }
    }

    #[test]
    fn scaled_lengths_scale_elbow2_positions_exactly() {
        let m = elbow2();
        let mut pert = ChainPerturbation::<2>::identity();
        pert.lengths = JVec::<2>::new(0.9, 1.2);
        let p = m.perturbed(&pert).unwrap();
        for (q, _) in states::<2>(50) {
            let (c1, s1) = (q[0].cos(), q[0].sin());
            let (c12, s12) = ((q[0] + q[1]).cos(), (q[0] + q[1]).sin());
            let x = p.fk(&q).translation.vector;
            assert!((x.x - (0.9 * c1 + 1.2 * c12)).abs() < 1e-15, "{x}");
            assert!((x.y - (0.9 * s1 + 1.2 * s12)).abs() < 1e-15, "{x}");
            assert_eq!(x.z, 0.0);
            // Uniform factor: every position scales by it.
            let u = m.perturbed(&ChainPerturbation::uniform(0.9, 1.0)).unwrap();
            let expected = m.fk(&q).translation.vector * 0.9;
            assert!((u.fk(&q).translation.vector - expected).norm() < 1e-15);
        }
        // The centre of mass moved with the link: gravity torque of joint 2 at q = 0 is
        // m2 g (1.2 * 0.5) (Lc scales with L).
        let g = p.gravity(&JVec::<2>::zeros());
        assert!((g[1] - 6.0 * 9.81 * 0.6).abs() < 1e-12, "{g}");
    }

    #[test]
    fn mass_factors_scale_gravity_and_all_dynamic_factors_scale_the_inertia_matrix() {
        let m = puma560();
        let heavy = m
            .perturbed(&ChainPerturbation {
                mass: JVec::repeat(0.9),
                ..ChainPerturbation::identity()
            })
            .unwrap();
        let all = m.perturbed(&ChainPerturbation::dynamics(0.9)).unwrap();
        for (q, qd) in states::<6>(20) {
            let g = m.gravity(&q);
            assert!((heavy.gravity(&q) - g * 0.9).norm() <= 1e-12 * (1.0 + g.norm()));
            let mm = m.mass_matrix(&q);
            assert!((all.mass_matrix(&q) - mm * 0.9).norm() <= 1e-12 * mm.norm());
            let c = m.coriolis(&q, &qd);
            assert!((all.coriolis(&q, &qd) - c * 0.9).norm() <= 1e-12 * (1.0 + c.norm()));
            let f = m.friction(&q, &qd);
            assert!((all.friction(&q, &qd) - f * 0.9).norm() <= 1e-12 * (1.0 + f.norm()));
        }
    }

    #[test]
    fn to_scaled_dynamics_is_the_dynamics_perturbation() {
        let m = puma560();
        let a = m.to_scaled_dynamics(0.8);
        let b = m.perturbed(&ChainPerturbation::dynamics(0.8)).unwrap();
        assert_eq!(a.joints(), b.joints());
    }

    /// The pre-refactor elbow2 estimate (scaling in the robot file), kept as the reference.
    fn elbow2_estimated_from_file(gain: f64) -> SerialChain<2> {
        let mut file = elbow2_file();
        for link in file.links.iter_mut() {
            link.a *= gain;
            link.r.iter_mut().for_each(|x| *x *= gain);
            link.m *= gain;
            link.inertia.iter_mut().for_each(|x| *x *= gain);
            link.b *= gain;
            link.tc.iter_mut().for_each(|x| *x *= gain);
        }
        file.name = "elbow2-estimated".to_string();
        file.to_chain::<2>().unwrap()
    }

    #[test]
    fn elbow2_estimate_is_bit_identical_to_the_file_scaling() {
        for gain in [0.9, 0.5, 1.0, 1.3] {
            let a = elbow2_estimated(gain);
            let b = elbow2_estimated_from_file(gain);
            assert_eq!(a.joints(), b.joints(), "{gain}");
            assert_eq!(a.name(), b.name());
            for (q, qd) in states::<2>(10) {
                assert_eq!(a.mass_matrix(&q), b.mass_matrix(&q));
                assert_eq!(a.coriolis(&q, &qd), b.coriolis(&q, &qd));
                assert_eq!(a.fk(&q), b.fk(&q));
            }
        }
    }

    #[test]
    fn factors_from_configuration_text() {
        let f: PerturbationFactors = toml::from_str("lengths = 0.9\nmass = [1.0, 0.5]\n").unwrap();
        let p = f.resolve::<2>().unwrap();
        assert_eq!(p.lengths, JVec::<2>::new(0.9, 0.9));
        assert_eq!(p.mass, JVec::<2>::new(1.0, 0.5));
        assert_eq!(p.inertia, JVec::<2>::new(1.0, 1.0));
        let e = f.resolve::<6>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "perturbation: mass has 2 per-link factors, the robot has 6 links"
        );
        let bad: PerturbationFactors = toml::from_str("friction = -1.0\n").unwrap();
        assert_eq!(
            bad.resolve::<2>().unwrap_err().to_string(),
            "perturbation: friction factor of link 1 = -1 must be finite and > 0"
        );
        assert!(toml::from_str::<PerturbationFactors>("length = 1.0\n").is_err());
    }
}
