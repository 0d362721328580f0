//! The PUMA 560 (standard DH, Corke's model after Armstrong, Khatib & Burdick 1986).

use super::{JVec, RobotFile, SerialChain, SingularConditions};

/// The project's copy of the PUMA 560 definition (see the file header for sources).
pub const PUMA560_TOML: &str = include_str!("../../data/puma560.toml");

/// The PUMA 560 with armature and friction, torque limits, and singular conditions.
pub fn puma560() -> SerialChain<6> {
    RobotFile::from_toml_str(PUMA560_TOML)
        .and_then(|f| f.to_chain::<6>())
        .expect("embedded puma560.toml is valid")
        .with_singular_conditions(puma560_singular_conditions)
}

/// The PUMA 560's parsed robot file (named configurations qz, qr, qs, qn).
pub fn puma560_file() -> RobotFile {
    RobotFile::from_toml_str(PUMA560_TOML).expect("embedded puma560.toml is valid")
}

/// Singular conditions for this DH convention. `det J` factors as
/// `a2 (d4 c3 + a3 s3) (a2 c2 + a3 c23 - d4 s23) s5`, giving
/// - boundary `gamma_b = d4 c3 + a3 s3` (arm fully stretched or folded),
/// - interior `gamma_i = a2 c2 + a3 c23 - d4 s23` (wrist centre on the shoulder axis),
/// - wrist `gamma_w = s5` (axes 4 and 6 aligned).
///
/// Units: gamma_b and gamma_i in m, gamma_w dimensionless.
pub fn puma560_singular_conditions(chain: &SerialChain<6>, q: &JVec<6>) -> SingularConditions {
    let dh = |i: usize| chain.joints[i].dh.expect("puma560 joints are DH");
    let (a2, a3, d4) = (dh(1).a, dh(2).a, dh(3).d);
    let (q2, q3, q5) = (
        q[1] + dh(1).offset,
        q[2] + dh(2).offset,
        q[4] + dh(4).offset,
    );
    let (s3, c3) = q3.sin_cos();
    let (s23, c23) = (q2 + q3).sin_cos();
    let gamma_b = d4 * c3 + a3 * s3;
    let gamma_i = a2 * q2.cos() + a3 * c23 - d4 * s23;
    let gamma_w = q5.sin();
    SingularConditions {
        names: &["boundary", "interior", "wrist"],
        values: [gamma_b, gamma_i, gamma_w],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotModel;

    /// roboticstoolbox-python: `Puma560().gravload(qn)` = [0, 31.6399, 6.0351, 0, 0.0283, 0].
    #[test]
    fn gravity_at_qn_matches_roboticstoolbox() {
        let robot = puma560();
        let qn = puma560_file().configuration::<6>("qn").unwrap();
        let g = robot.gravity(&qn);
        let expected = [0.0, 31.6399, 6.0351, 0.0, 0.0283, 0.0];
        for i in 0..6 {
            assert!(
                (g[i] - expected[i]).abs() < 5e-4,
                "joint {i}: {} vs {}",
                g[i],
                expected[i]
            );
        }
    }

    #[test]
    fn det_jacobian_factors_into_the_singular_conditions() {
        let robot = puma560();
        for q in [
            [0.1, 0.7, -1.2, 0.3, 0.9, -0.4],
            [1.0, -0.3, 0.4, 2.0, -1.1, 0.5],
        ] {
            let q = JVec::<6>::from(q);
            let det = robot.jacobian(&q).determinant();
            let s = robot.singular_conditions(&q).values;
            let product = 0.4318 * s[0] * s[1] * s[2];
            assert!(
                (det.abs() - product.abs()).abs() < 1e-12,
                "{det} vs {product}"
            );
        }
    }
}
