//! Forward kinematics, joint axes and Jacobians of a [`SerialChain`].
//!
//! One pass over the chain produces, per joint, the world pose of the link frame and the
//! joint's spatial axis `S_i` (base coordinates about the base origin, `[angular; linear]`).
//! The geometric Jacobian of any body is then a column stack of axes, and the dynamics in
//! `dynamics.rs` reuse the same pass.

use super::chain::{JointKind, SerialChain};
use super::spatial::{ang, cross_motion, join, lin};
use super::{JVec, Jacobian};
use nalgebra::{Isometry3, Matrix3, Rotation3, Unit, Vector3, Vector6};

/// Rotation and position of a frame in base coordinates (kept as a matrix: cheaper than a
/// quaternion for the many frame-vector products of the dynamics).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frame {
    pub r: Matrix3<f64>,
    pub p: Vector3<f64>,
}

impl Frame {
    fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self {
            r: iso.rotation.to_rotation_matrix().into_inner(),
            p: iso.translation.vector,
        }
    }

    #[inline(always)]
    fn compose(&self, r: &Matrix3<f64>, p: &Vector3<f64>) -> Frame {
        Frame {
            r: self.r * r,
            p: self.p + self.r * p,
        }
    }

    pub fn to_isometry(self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(self.r);
        Isometry3::from_parts(
            self.p.into(),
            nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
        )
    }
}

/// Result of the kinematic pass at one `q`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct KinematicState<const N: usize> {
    /// World frame of each link (after its joint motion and fixed transform).
    pub frames: [Frame; N],
    /// Spatial axis of each joint.
    pub axes: [Vector6<f64>; N],
    /// End-effector (tool) frame.
    pub ee: Frame,
}

impl<const N: usize> SerialChain<N> {
    pub(crate) fn kinematic_state(&self, q: &JVec<N>) -> KinematicState<N> {
        let identity = Frame {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        };
        let mut frames = [identity; N];
        let mut axes = [Vector6::zeros(); N];
        let mut parent = Frame::from_isometry(&self.base);
        for (i, joint) in self.joints.iter().enumerate() {
            let z = parent.r * joint.axis;
            let qi = q[i] + joint.offset;
            let (motion_r, motion_p) = match joint.kind {
                JointKind::Revolute => {
                    axes[i] = join(&z, &parent.p.cross(&z));
                    (rotation_about(&joint.axis, qi), Vector3::zeros())
                }
                JointKind::Prismatic => {
                    axes[i] = join(&Vector3::zeros(), &z);
                    (Matrix3::identity(), joint.axis * qi)
                }
            };
            let moved = parent.compose(&motion_r, &motion_p);
            let (fixed_r, fixed_p) = joint.fixed_parts();
            let frame = moved.compose(fixed_r, fixed_p);
            frames[i] = frame;
            parent = frame;
        }
        let ee = parent.compose(
            &self.tool.rotation.to_rotation_matrix().into_inner(),
            &self.tool.translation.vector,
        );
        KinematicState { frames, axes, ee }
    }

    /// Geometric Jacobian `[v; omega]` of the point `p` (base coordinates) on the last link.
    pub(crate) fn point_jacobian(&self, ks: &KinematicState<N>, p: &Vector3<f64>) -> Jacobian<N> {
        let mut j = Jacobian::<N>::zeros();
        for i in 0..N {
            let s = &ks.axes[i];
            let w = ang(s);
            let v = lin(s) + w.cross(p);
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&w);
        }
        j
    }

    /// Spatial velocities of every link, and `Sdot_i qd_i = v_i x S_i qd_i` per joint.
    pub(crate) fn velocities(
        &self,
        ks: &KinematicState<N>,
        qd: &JVec<N>,
    ) -> ([Vector6<f64>; N], [Vector6<f64>; N]) {
        let mut v = [Vector6::zeros(); N];
        let mut sdot = [Vector6::zeros(); N];
        let mut prev = Vector6::zeros();
        for i in 0..N {
            v[i] = prev + ks.axes[i] * qd[i];
            sdot[i] = cross_motion(&v[i], &ks.axes[i]);
            prev = v[i];
        }
        (v, sdot)
    }

    /// `Jdot qd` of the end-effector point: classical acceleration `[a_p; alpha]` at `qdd = 0`.
    pub(crate) fn jdot_qd_from(
        &self,
        ks: &KinematicState<N>,
        v: &[Vector6<f64>; N],
        sdot: &[Vector6<f64>; N],
        qd: &JVec<N>,
    ) -> Vector6<f64> {
        if N == 0 {
            return Vector6::zeros();
        }
        let mut a = Vector6::zeros();
        for i in 0..N {
            a += sdot[i] * qd[i];
        }
        let vn = v[N - 1];
        let (w, alpha) = (ang(&vn), ang(&a));
        let p = ks.ee.p;
        let vp = lin(&vn) + w.cross(&p);
        // Spatial acceleration -> classical acceleration of the moving point p.
        let ap = lin(&a) + alpha.cross(&p) + w.cross(&vp);
        Vector6::new(ap[0], ap[1], ap[2], alpha[0], alpha[1], alpha[2])
    }
}

/// Rotation matrix about a unit `axis` by `angle` (fast path for the DH z axis).
#[inline(always)]
fn rotation_about(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    if axis.x == 0.0 && axis.y == 0.0 && axis.z == 1.0 {
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    } else {
        Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), angle).into_inner()
    }
}
