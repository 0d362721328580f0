//! The compliance `e = H f` of Kazerooni 1990: a first-order low-pass per axis of a contact
//! frame, mapping a measured force in base coordinates to a displacement in base coordinates.
//!
//! The contact frame is a rotation `R` from base: its columns are the contact axes in base
//! coordinates (for a wall, one column is the wall normal). Per axis `i` of that frame
//! `H_i(s) = H0_i / (T_i s + 1)` (H0 in m/N, T in s; `H0_i = 0` for an axis without
//! compliance, `T_i = 0` for no lag). One period:
//!
//! ```text
//! f_c = Rᵀ f              force in the contact frame, N
//! y   ← filter(f_c)       per axis, exact under a zero-order hold (first_order_filter.rs)
//! e   = R y               displacement in base coordinates, m
//! ```
//!
//! so in base coordinates `H(s) = R diag(H_i(s)) Rᵀ`. The sign convention is the caller's:
//! Kazerooni's command is `r − H f` with `f` the force the robot applies on the environment
//! (`f = −w` with the project's wrench `w`, the force of the environment on the end effector).
//! Only forces (translational compliance) are filtered.

use super::first_order_filter::{FilterError, FirstOrderFilter};
use nalgebra::{Matrix3, Rotation3, Vector3};

/// A per-axis first-order compliance in a contact frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComplianceFilter {
    /// Contact frame in base coordinates (columns = contact axes).
    rotation: Matrix3<f64>,
    /// DC gain per contact axis, m/N.
    h0: Vector3<f64>,
    filter: FirstOrderFilter<3>,
}

impl ComplianceFilter {
    /// `H_i = h0_i / (t_i s + 1)` in the contact frame `rotation` (from base), for period `dt`
    /// (s). `h0` in m/N (finite; 0 = rigid axis), `t` in s (finite, `≥ 0`).
    pub fn new(
        rotation: Rotation3<f64>,
        h0: Vector3<f64>,
        t: Vector3<f64>,
        dt: f64,
    ) -> Result<Self, FilterError> {
        Ok(Self {
            rotation: rotation.into_inner(),
            h0,
            filter: FirstOrderFilter::low_pass(h0, t, dt)?,
        })
    }

    /// Compliance along one base-frame direction `normal` only (Kazerooni's eq. (15): H0/(Ts+1)
    /// normal to the wall, 0 on the other axes). The contact frame's x axis is `normal`
    /// (normalised); the other two complete a right-handed frame.
    pub fn normal_only(
        normal: Vector3<f64>,
        h0: f64,
        t: f64,
        dt: f64,
    ) -> Result<Self, FilterError> {
        let n = normal.normalize();
        // Any vector not parallel to n gives the tangents.
        let helper = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let t1 = n.cross(&helper).normalize();
        let t2 = n.cross(&t1);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[n, t1, t2]));
        Self::new(r, Vector3::new(h0, 0.0, 0.0), Vector3::new(t, t, t), dt)
    }

    /// One period with the force `f` (base coordinates, N) held: the displacement `H f` at
    /// the period's end, base coordinates, m.
    #[inline]
    pub fn step(&mut self, f: &Vector3<f64>) -> Vector3<f64> {
        let fc = self.rotation.transpose() * f;
        self.rotation * self.filter.step(&fc)
    }

    /// The current displacement, base coordinates, m.
    #[inline]
    pub fn displacement(&self) -> Vector3<f64> {
        self.rotation * self.filter.output()
    }

    /// Its rate, m/s, for a held force `f` (Kazerooni's option of differentiating the
    /// compliant command).
    #[inline]
    pub fn displacement_rate(&self, f: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * self.filter.rate(&(self.rotation.transpose() * f))
    }

    /// Back to zero displacement.
    pub fn reset(&mut self) {
        self.filter.reset(&Vector3::zeros());
    }

    /// The DC compliance matrix in base coordinates, `R diag(H0) Rᵀ`, m/N.
    pub fn dc_matrix(&self) -> Matrix3<f64> {
        self.rotation * Matrix3::from_diagonal(&self.h0) * self.rotation.transpose()
    }

    /// DC gain per contact axis, m/N.
    pub fn h0(&self) -> &Vector3<f64> {
        &self.h0
    }

    /// The contact frame (columns = axes in base coordinates).
    pub fn frame(&self) -> &Matrix3<f64> {
        &self.rotation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rot(axis: Vector3<f64>, angle: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
    }

    #[test]
    fn normal_axis_only_responds_with_its_first_order_step() {
        let (h0, t, dt) = (0.0003, 0.05, 1e-3);
        let normal = Vector3::new(1.0, 0.0, 0.0);
        let mut c = ComplianceFilter::normal_only(normal, h0, t, dt).unwrap();
        // A force with normal and tangential parts: only the normal part is filtered through.
        let f = Vector3::new(20.0, -5.0, 3.0);
        for k in 1..=1000 {
            let e = c.step(&f);
            let exact = h0 * 20.0 * -(-(k as f64) * dt / t).exp_m1();
            assert!((e.x - exact).abs() < 1e-15, "{} vs {exact}", e.x);
            assert!(e.y.abs() < 1e-18 && e.z.abs() < 1e-18, "{e}");
        }
        let dc = c.dc_matrix();
        assert!((dc - Matrix3::from_diagonal(&Vector3::new(h0, 0.0, 0.0))).norm() < 1e-18);
    }

    #[test]
    fn rotating_frame_and_force_together_rotates_the_displacement() {
        let frame = rot(Vector3::new(0.2, -0.4, 1.0), 0.7);
        let h0 = Vector3::new(0.001, 0.0005, 0.0);
        let t = Vector3::new(0.05, 0.0, 0.02);
        let q = rot(Vector3::new(-1.0, 0.3, 0.5), 1.9);
        let mut a = ComplianceFilter::new(frame, h0, t, 1e-3).unwrap();
        let mut b = ComplianceFilter::new(q * frame, h0, t, 1e-3).unwrap();
        for k in 0..200 {
            let f = Vector3::new(10.0, (k as f64 * 0.05).cos() * 4.0, -2.0);
            let ea = a.step(&f);
            let eb = b.step(&(q * f));
            assert!((q * ea - eb).norm() < 1e-15, "{k}");
        }
        assert!((q * a.displacement() - b.displacement()).norm() < 1e-15);
    }

    #[test]
    fn static_compliance_is_h_f_in_base_coordinates() {
        let frame = rot(Vector3::z(), std::f64::consts::FRAC_PI_4);
        let mut c =
            ComplianceFilter::new(frame, Vector3::new(0.002, 0.0, 0.0), Vector3::zeros(), 1e-3)
                .unwrap();
        // Contact x axis = (1, 1, 0)/sqrt 2: a base-x force of 10 N has 10/sqrt 2 along it.
        let e = c.step(&Vector3::new(10.0, 0.0, 0.0));
        assert!((e - Vector3::new(0.01, 0.01, 0.0)).norm() < 1e-15, "{e}");
        assert!((e - c.dc_matrix() * Vector3::new(10.0, 0.0, 0.0)).norm() < 1e-15);
        c.reset();
        assert_eq!(c.displacement(), Vector3::zeros());
    }
}
