//! Kinematics of points fixed on intermediate links of a serial chain: position, position
//! Jacobian (3 x N) and `Jdot qd` (HyRiSo's obstacle-avoidance control points, robot-body
//! distance checks, or any point other than the end effector).
//!
//! A point on link `k` (the link moved by joint `k`, counted from 0; its frame is
//! `frames_to(q)[k]`) at `offset` in that frame moves with joints `0..=k` only, so columns
//! `k+1..N` of its Jacobian are zero. With the joint axes `S_j = [ω_j; v_j]` (base
//! coordinates, about the base origin) of the kinematic pass and the point `p` in base
//! coordinates:
//!
//! ```text
//! J_p[:, j] = v_j + ω_j × p          (j ≤ k),   0 otherwise
//! Jdot_p qd = a_k + α_k × p + ω_k × (v_k + ω_k × p)
//! ```
//!
//! with `[ω_k; v_k] = Σ_{j≤k} S_j qd_j` the spatial velocity of link k and
//! `[α_k; a_k] = Σ_{j≤k} (V_j × S_j) qd_j` its spatial acceleration at `qdd = 0` (the classical
//! acceleration of a moving point from spatial quantities, as for the end effector in
//! `kinematics.rs`). One kinematic pass serves any number of points
//! ([`SerialChain::link_points_kinematics`]); nothing allocates.
//!
//! For an augmented-rigid robot (hyriso) call these on its augmented chain with `(ξ, ξ̇)` and
//! compose with the map: `J = J_aug Jξ`, `Jdot qd = Jdot_aug ξ̇ + J_aug (Jξ_dot qd)`.

use super::chain::SerialChain;
use super::spatial::{ang, lin};
use super::JVec;
use nalgebra::{SMatrix, Vector3};

/// A point fixed in one link's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkPoint {
    /// The link, counted from 0 (the link moved by joint `link`).
    pub link: usize,
    /// Position in that link's frame, m.
    pub offset: Vector3<f64>,
}

impl LinkPoint {
    pub fn new(link: usize, offset: Vector3<f64>) -> Self {
        Self { link, offset }
    }
}

/// Position, position Jacobian and `Jdot qd` of a [`LinkPoint`], base coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointKinematics<const N: usize> {
    /// m.
    pub position: Vector3<f64>,
    /// `d position / d q`, m/rad (m/m for prismatic joints); zero columns beyond the link.
    pub jacobian: SMatrix<f64, 3, N>,
    /// `Jdot(q, qd) qd`, m/s² (the point's acceleration at `qdd = 0`).
    pub jdot_qd: Vector3<f64>,
}

impl<const N: usize> PointKinematics<N> {
    /// The point's velocity `J qd`, m/s.
    pub fn velocity(&self, qd: &JVec<N>) -> Vector3<f64> {
        self.jacobian * qd
    }
}

/// Why point kinematics could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PointJacobianError {
    /// A point on a link the chain does not have.
    #[error("point on link {link}: the chain has links 0..{links}")]
    Link { link: usize, links: usize },
    /// The output slice has fewer entries than there are points.
    #[error("point kinematics: {points} points but room for {slots} results")]
    Output { points: usize, slots: usize },
}

impl<const N: usize> SerialChain<N> {
    fn check_link(&self, point: &LinkPoint) -> Result<(), PointJacobianError> {
        if point.link < N {
            Ok(())
        } else {
            Err(PointJacobianError::Link {
                link: point.link,
                links: N,
            })
        }
    }

    /// Base-frame position of `point`, m.
    pub fn link_point_position(
        &self,
        q: &JVec<N>,
        point: &LinkPoint,
    ) -> Result<Vector3<f64>, PointJacobianError> {
        self.check_link(point)?;
        let f = self.kinematic_state(q).frames[point.link];
        Ok(f.p + f.r * point.offset)
    }

    /// Position and position Jacobian (3 x N) of `point`.
    pub fn link_point_jacobian(
        &self,
        q: &JVec<N>,
        point: &LinkPoint,
    ) -> Result<(Vector3<f64>, SMatrix<f64, 3, N>), PointJacobianError> {
        let k = self.link_point_kinematics(q, &JVec::zeros(), point)?;
        Ok((k.position, k.jacobian))
    }

    /// Position, Jacobian and `Jdot qd` of `point`.
    pub fn link_point_kinematics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        point: &LinkPoint,
    ) -> Result<PointKinematics<N>, PointJacobianError> {
        let mut out = [PointKinematics {
            position: Vector3::zeros(),
            jacobian: SMatrix::zeros(),
            jdot_qd: Vector3::zeros(),
        }];
        self.link_points_kinematics(q, qd, std::slice::from_ref(point), &mut out)?;
        Ok(out[0])
    }

    /// [`SerialChain::link_point_kinematics`] of every point in `points` with one kinematic
    /// pass, written to `out[..points.len()]` (`out` must be at least as long; extra entries
    /// are left alone). Checks every link index before writing anything.
    pub fn link_points_kinematics(
        &self,
        q: &JVec<N>,
        qd: &JVec<N>,
        points: &[LinkPoint],
        out: &mut [PointKinematics<N>],
    ) -> Result<(), PointJacobianError> {
        for p in points {
            self.check_link(p)?;
        }
        if out.len() < points.len() {
            return Err(PointJacobianError::Output {
                points: points.len(),
                slots: out.len(),
            });
        }
        let ks = self.kinematic_state(q);
        let (v, sdot) = self.velocities(&ks, qd);
        // Prefix sums of the spatial acceleration terms: a[k] = Σ_{j≤k} sdot_j qd_j.
        let mut acc = [nalgebra::Vector6::zeros(); N];
        let mut running = nalgebra::Vector6::zeros();
        for j in 0..N {
            running += sdot[j] * qd[j];
            acc[j] = running;
        }
        for (point, o) in points.iter().zip(out.iter_mut()) {
            let k = point.link;
            let f = &ks.frames[k];
            let p = f.p + f.r * point.offset;
            let mut jac = SMatrix::<f64, 3, N>::zeros();
            for j in 0..=k {
                let s = &ks.axes[j];
                let col = lin(s) + ang(s).cross(&p);
                jac.fixed_view_mut::<3, 1>(0, j).copy_from(&col);
            }
            let (w, vo) = (ang(&v[k]), lin(&v[k]));
            let (alpha, ao) = (ang(&acc[k]), lin(&acc[k]));
            let vp = vo + w.cross(&p);
            o.position = p;
            o.jacobian = jac;
            o.jdot_qd = ao + alpha.cross(&p) + w.cross(&vp);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{elbow2, puma560, RobotModel};
    use nalgebra::Isometry3;

    fn states(count: usize) -> Vec<(JVec<6>, JVec<6>)> {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..count)
            .map(|_| {
                (
                    JVec::<6>::from_fn(|_, _| 3.0 * next()),
                    JVec::<6>::from_fn(|_, _| 2.0 * next()),
                )
            })
            .collect()
    }

    #[test]
    fn the_tool_point_on_the_last_link_is_the_end_effector() {
        // A tool 0.12 m out along the flange's z axis, so the point is not the wrist centre.
        let m = puma560().with_tool(Isometry3::translation(0.0, 0.0, 0.12));
        let tool = LinkPoint::new(5, m.tool.translation.vector);
        for (q, qd) in states(20) {
            let k = m.link_point_kinematics(&q, &qd, &tool).unwrap();
            let j = m.jacobian(&q);
            assert!((k.position - m.fk(&q).translation.vector).norm() < 1e-14);
            assert!((k.jacobian - j.fixed_rows::<3>(0)).norm() < 1e-14);
            assert!((k.jdot_qd - m.jdot_qd(&q, &qd).fixed_rows::<3>(0)).norm() < 1e-12);
        }
    }

    #[test]
    fn intermediate_points_match_finite_differences_and_ignore_later_joints() {
        let m = puma560();
        let points = [
            LinkPoint::new(0, Vector3::new(0.1, -0.2, 0.05)),
            LinkPoint::new(1, Vector3::new(-0.2, 0.01, 0.15)),
            LinkPoint::new(2, Vector3::new(0.0, 0.3, -0.1)),
            LinkPoint::new(4, Vector3::new(0.05, 0.05, 0.05)),
        ];
        let mut out = [m
            .link_point_kinematics(&JVec::zeros(), &JVec::zeros(), &points[0])
            .unwrap(); 4];
        let h = 1e-6;
        for (q, qd) in states(20) {
            m.link_points_kinematics(&q, &qd, &points, &mut out)
                .unwrap();
            for (p, k) in points.iter().zip(&out) {
                // Jacobian column by column.
                for j in 0..6 {
                    let mut dq = JVec::<6>::zeros();
                    dq[j] = h;
                    let fd = (m.link_point_position(&(q + dq), p).unwrap()
                        - m.link_point_position(&(q - dq), p).unwrap())
                        / (2.0 * h);
                    let col = k.jacobian.column(j);
                    assert!((fd - col).norm() < 1e-8, "link {} col {j}", p.link);
                    if j > p.link {
                        assert_eq!(col.norm(), 0.0);
                    }
                }
                // Jdot qd = d/dt (J(q(t))) qd along q(t) = q + t qd.
                let jp = m.link_point_jacobian(&(q + qd * h), p).unwrap().1;
                let jm = m.link_point_jacobian(&(q - qd * h), p).unwrap().1;
                let fd = (jp - jm) / (2.0 * h) * qd;
                assert!((fd - k.jdot_qd).norm() < 1e-6, "link {}", p.link);
                // Velocity is J qd, and matches the position's time derivative.
                let v = (m.link_point_position(&(q + qd * h), p).unwrap()
                    - m.link_point_position(&(q - qd * h), p).unwrap())
                    / (2.0 * h);
                assert!((v - k.velocity(&qd)).norm() < 1e-7);
            }
        }
    }

    #[test]
    fn planar_elbow_joint_point_is_at_l1() {
        let m = elbow2();
        // Link 0's frame sits at its distal end (a = L1): offset 0 is the elbow joint.
        let elbow = LinkPoint::new(0, Vector3::zeros());
        let q = JVec::<2>::new(0.3, -1.1);
        let (p, j) = m.link_point_jacobian(&q, &elbow).unwrap();
        assert!((p - Vector3::new(0.3f64.cos(), 0.3f64.sin(), 0.0)).norm() < 1e-15);
        assert!((j.column(0) - Vector3::new(-0.3f64.sin(), 0.3f64.cos(), 0.0)).norm() < 1e-15);
        assert_eq!(j.column(1).norm(), 0.0);
        let mut frames = [Isometry3::identity(); 2];
        m.frames_to(&q, &mut frames);
        assert!((frames[0].translation.vector - p).norm() < 1e-15);
    }

    #[test]
    fn a_link_beyond_the_chain_is_an_error() {
        let m = elbow2();
        let e = m
            .link_point_position(&JVec::<2>::zeros(), &LinkPoint::new(2, Vector3::zeros()))
            .unwrap_err();
        assert_eq!(e.to_string(), "point on link 2: the chain has links 0..2");
    }
}
