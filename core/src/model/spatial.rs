//! Spatial (6-D) vector algebra in world coordinates.
//!
//! Spatial vectors are `[angular; linear]` (Featherstone's ordering) and are expressed in
//! base coordinates about the base origin (Plücker coordinates). Keeping every quantity in
//! one frame makes composite inertias plain sums and Jacobian columns plain joint axes,
//! which is what the algorithms in `kinematics.rs` and `dynamics.rs` exploit.

use nalgebra::{Matrix3, Vector3, Vector6};

/// Angular part of a spatial vector.
#[inline(always)]
pub(crate) fn ang(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Linear part of a spatial vector.
#[inline(always)]
pub(crate) fn lin(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

#[inline(always)]
pub(crate) fn join(a: &Vector3<f64>, l: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a[0], a[1], a[2], l[0], l[1], l[2])
}

/// Motion cross product `v x m` (derivative of a motion vector `m` carried by a body moving
/// with spatial velocity `v`).
#[inline(always)]
pub(crate) fn cross_motion(v: &Vector6<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = (ang(v), lin(v));
    let (mw, mv) = (ang(m), lin(m));
    join(&w.cross(&mw), &(w.cross(&mv) + vo.cross(&mw)))
}

/// Force cross product `v x* f`.
#[inline(always)]
pub(crate) fn cross_force(v: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (w, vo) = (ang(v), lin(v));
    let (n, fl) = (ang(f), lin(f));
    join(&(w.cross(&n) + vo.cross(&fl)), &w.cross(&fl))
}

/// Spatial inertia of a rigid body (or a composite of bodies) about the base origin, in base
/// coordinates: mass `m`, first moment `h = m c` and rotational inertia `i_o` about the
/// origin. All three are additive, so composite inertias are sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia {
    /// Mass, kg.
    pub m: f64,
    /// First mass moment m * c, kg m.
    pub h: Vector3<f64>,
    /// Rotational inertia about the base origin, kg m^2.
    pub i_o: Matrix3<f64>,
}

impl SpatialInertia {
    pub fn zero() -> Self {
        Self {
            m: 0.0,
            h: Vector3::zeros(),
            i_o: Matrix3::zeros(),
        }
    }

    /// A body of mass `m` with centre of mass `c` and inertia `i_c` about its centre of mass,
    /// both in base coordinates.
    pub fn from_body(m: f64, c: &Vector3<f64>, i_c: &Matrix3<f64>) -> Self {
        // Parallel-axis theorem: I_o = I_c + m (|c|^2 1 - c c^T).
        let i_o = i_c + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        Self { m, h: c * m, i_o }
    }

    /// Momentum `I v` of a body moving with spatial velocity `v`.
    #[inline(always)]
    pub fn apply(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let (w, vo) = (ang(v), lin(v));
        let linear = vo * self.m + w.cross(&self.h);
        let angular = self.i_o * w + self.h.cross(&vo);
        join(&angular, &linear)
    }

    #[inline(always)]
    pub fn add_mut(&mut self, other: &SpatialInertia) {
        self.m += other.m;
        self.h += other.h;
        self.i_o += other.i_o;
    }
}
