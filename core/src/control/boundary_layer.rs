//! The robust (discontinuous) term of sliding-mode and Lyapunov-redesign controllers, with a
//! boundary layer that makes it continuous.
//!
//! Three published forms share one block:
//!
//! - **Per component** (Sharifi et al. 2015, switching torque (21)): `α_i sat(z_i / φ_i)` with
//!   `sat(x) = clamp(x, -1, 1)`. `φ_i = 0` gives the pure sign `α_i sgn(z_i)` with
//!   `sgn(0) = 0`.
//! - **Linear** (Soltanpour & Shafiei 2009, reading R1 of the lost (22)): `α z`.
//! - **Unit vector** (Soltanpour reading R2; HyRiSo's Spong term with `ρ = α`, `ε = φ`):
//!   `α z / max(‖z‖, φ)`, i.e. `α z/‖z‖` outside the layer `‖z‖ > φ` and `(α/φ) z` inside.
//!   `φ = 0` gives the pure unit vector, and 0 at `z = 0`.
//!
//! Units: `z` and `φ` share a unit (rad/s, m/s, or whatever the sliding variable is); the
//! result has the unit of `α` (per component and unit vector) or of `α` times `z` (linear).
//! Signs are the caller's: the block returns `+α ...`, and a law such as (21) negates it.
//!
//! NaN safety: a non-finite `z` gives a NaN result in every component it reaches (per
//! component: that component; unit vector: all of them, since the norm is NaN), never a
//! plausible-looking 0 or ±α, so the daemon's torque guard sees it and faults. Parameters are
//! checked once, at construction: `α`, `φ` finite and `≥ 0`.
//!
//! Everything is fixed-size, `Copy` and allocation-free (callable from the real-time loop).

use nalgebra::SVector;

/// Why a robust term could not be built.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum BoundaryLayerError {
    #[error("robust term: {what}[{index}] = {value} must be finite and >= 0")]
    Negative {
        what: &'static str,
        index: usize,
        value: f64,
    },
}

/// `sgn(x)` with `sgn(0) = 0` (also for `-0.0`) and NaN for NaN. (`f64::signum(0.0)` is 1.)
#[inline]
pub fn sign0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else if x == 0.0 {
        0.0
    } else {
        f64::NAN
    }
}

/// `sat(z / φ)` for one component: `clamp(z/φ, -1, 1)`; for `φ = 0` the sign with
/// `sgn(0) = 0`. NaN in, NaN out. `φ` must be `≥ 0` (checked by the constructors).
#[inline]
pub fn sat(z: f64, phi: f64) -> f64 {
    if phi > 0.0 {
        // Constant bounds: `clamp` cannot panic here, and it passes NaN through.
        (z / phi).clamp(-1.0, 1.0)
    } else {
        sign0(z)
    }
}

/// `sat(z_i / φ_i)` per component.
#[inline]
pub fn sat_vector<const D: usize>(z: &SVector<f64, D>, phi: &SVector<f64, D>) -> SVector<f64, D> {
    z.zip_map(phi, sat)
}

/// `z / max(‖z‖, φ)`: the unit vector of `z` outside the layer, `z/φ` inside; 0 at `z = 0`
/// when `φ = 0`. A non-finite `‖z‖` gives all NaN (`f64::max` would have hidden a NaN norm).
#[inline]
pub fn unit_vector<const D: usize>(z: &SVector<f64, D>, phi: f64) -> SVector<f64, D> {
    let norm = scaled_norm(z);
    if !norm.is_finite() {
        return SVector::repeat(f64::NAN);
    }
    let scale = if norm > phi { norm } else { phi };
    if scale > 0.0 {
        z / scale
    } else {
        SVector::zeros()
    }
}

/// `‖z‖` without underflow for tiny `z` (a plain `sqrt(Σ z_i²)` is 0 below ~1e-154, which
/// would turn the pure unit vector off); NaN if any component is not finite.
#[inline]
fn scaled_norm<const D: usize>(z: &SVector<f64, D>) -> f64 {
    let mut m = 0.0f64;
    for &v in z.iter() {
        if !v.is_finite() {
            return f64::NAN;
        }
        m = m.max(v.abs());
    }
    if m == 0.0 {
        return 0.0;
    }
    (z / m).norm() * m
}

/// Which form of the robust term (configuration name in parentheses).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobustForm {
    /// `α_i sat(z_i/φ_i)` (`per_component`).
    PerComponent,
    /// `α z` (`linear`).
    Linear,
    /// `α z / max(‖z‖, φ)` (`unit_vector`).
    UnitVector,
}

impl RobustForm {
    pub const NAMES: [&'static str; 3] = ["per_component", "linear", "unit_vector"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "per_component" => Some(Self::PerComponent),
            "linear" => Some(Self::Linear),
            "unit_vector" => Some(Self::UnitVector),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::PerComponent => "per_component",
            Self::Linear => "linear",
            Self::UnitVector => "unit_vector",
        }
    }
}

/// A robust term of dimension `D` with its gains and boundary layer.
///
/// For the linear and unit-vector forms the gain and layer are scalars (stored in
/// component 0 of `alpha` and `phi`); for the per-component form they are per component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustTerm<const D: usize> {
    form: RobustForm,
    alpha: SVector<f64, D>,
    phi: SVector<f64, D>,
}

fn check<const D: usize>(
    what: &'static str,
    v: &SVector<f64, D>,
) -> Result<(), BoundaryLayerError> {
    for (index, &value) in v.iter().enumerate() {
        if !(value.is_finite() && value >= 0.0) {
            return Err(BoundaryLayerError::Negative { what, index, value });
        }
    }
    Ok(())
}

impl<const D: usize> RobustTerm<D> {
    /// `α_i sat(z_i/φ_i)`: gains `alpha` (output unit), layer widths `phi` (unit of z,
    /// 0 = pure sign).
    pub fn per_component(
        alpha: SVector<f64, D>,
        phi: SVector<f64, D>,
    ) -> Result<Self, BoundaryLayerError> {
        check("alpha", &alpha)?;
        check("phi", &phi)?;
        Ok(Self {
            form: RobustForm::PerComponent,
            alpha,
            phi,
        })
    }

    /// `α z`.
    pub fn linear(alpha: f64) -> Result<Self, BoundaryLayerError> {
        let a = SVector::<f64, D>::repeat(alpha);
        check("alpha", &SVector::<f64, 1>::new(alpha))?;
        Ok(Self {
            form: RobustForm::Linear,
            alpha: a,
            phi: SVector::zeros(),
        })
    }

    /// `α z / max(‖z‖, φ)` (Spong's term with `ρ = alpha`, `ε = phi`).
    pub fn unit_vector(alpha: f64, phi: f64) -> Result<Self, BoundaryLayerError> {
        check("alpha", &SVector::<f64, 1>::new(alpha))?;
        check("phi", &SVector::<f64, 1>::new(phi))?;
        Ok(Self {
            form: RobustForm::UnitVector,
            alpha: SVector::repeat(alpha),
            phi: SVector::repeat(phi),
        })
    }

    /// A form by name with scalar gain and layer (per component: the same for every
    /// component).
    pub fn new(form: RobustForm, alpha: f64, phi: f64) -> Result<Self, BoundaryLayerError> {
        match form {
            RobustForm::PerComponent => {
                Self::per_component(SVector::repeat(alpha), SVector::repeat(phi))
            }
            RobustForm::Linear => Self::linear(alpha),
            RobustForm::UnitVector => Self::unit_vector(alpha, phi),
        }
    }

    pub fn form(&self) -> RobustForm {
        self.form
    }

    /// Gains (per component; the scalar forms repeat theirs).
    pub fn alpha(&self) -> &SVector<f64, D> {
        &self.alpha
    }

    /// Layer widths (per component; the scalar forms repeat theirs, linear has none: 0).
    pub fn phi(&self) -> &SVector<f64, D> {
        &self.phi
    }

    /// The term at `z`.
    #[inline]
    pub fn eval(&self, z: &SVector<f64, D>) -> SVector<f64, D> {
        match self.form {
            RobustForm::PerComponent => self.alpha.component_mul(&sat_vector(z, &self.phi)),
            RobustForm::Linear => z * self.alpha[0],
            RobustForm::UnitVector => unit_vector(z, self.phi[0]) * self.alpha[0],
        }
    }

    /// Whether `z` lies inside the boundary layer, where the term is linear in `z` (per
    /// component: every component; linear form: always; NaN: no).
    pub fn inside_layer(&self, z: &SVector<f64, D>) -> bool {
        match self.form {
            RobustForm::PerComponent => (0..D).all(|i| z[i].abs() <= self.phi[i]),
            RobustForm::Linear => z.iter().all(|v| v.is_finite()),
            RobustForm::UnitVector => scaled_norm(z) <= self.phi[0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn sign_of_zero_is_zero_and_nan_stays_nan() {
        assert_eq!(sign0(0.0), 0.0);
        assert_eq!(sign0(-0.0), 0.0);
        assert_eq!(sign0(1e-300), 1.0);
        assert_eq!(sign0(-3.0), -1.0);
        assert!(sign0(f64::NAN).is_nan());
        assert_eq!(sat(0.0, 0.0), 0.0);
        assert_eq!(sat(-2.0, 0.0), -1.0);
        assert!(sat(f64::NAN, 0.0).is_nan());
        assert!(sat(f64::NAN, 0.1).is_nan());
    }

    #[test]
    fn saturation_is_linear_inside_the_layer_and_clamped_outside() {
        assert_eq!(sat(0.01, 0.03), 0.01 / 0.03);
        assert_eq!(sat(-0.015, 0.03), -0.5);
        assert_eq!(sat(0.03, 0.03), 1.0);
        assert_eq!(sat(5.0, 0.03), 1.0);
        assert_eq!(sat(-5.0, 0.03), -1.0);
        assert_eq!(sat(f64::INFINITY, 0.03), 1.0);
    }

    #[test]
    fn per_component_term_is_sharifis_switching_magnitude() {
        let t =
            RobustTerm::per_component(Vector3::new(10.0, 20.0, 30.0), Vector3::new(0.1, 0.0, 0.2))
                .unwrap();
        let out = t.eval(&Vector3::new(0.05, -0.001, 1.0));
        assert_eq!(out, Vector3::new(5.0, -20.0, 30.0));
        assert_eq!(t.eval(&Vector3::zeros()), Vector3::zeros());
        let nan = t.eval(&Vector3::new(f64::NAN, 1.0, 0.0));
        assert!(nan[0].is_nan() && nan[1] == 20.0 && nan[2] == 0.0);
    }

    #[test]
    fn unit_vector_term_has_norm_alpha_outside_and_is_linear_inside() {
        let t = RobustTerm::<2>::unit_vector(20.0, 0.02).unwrap();
        let out = t.eval(&Vector2::new(3.0, 4.0));
        assert!((out.norm() - 20.0).abs() < 1e-12);
        assert!((out - Vector2::new(12.0, 16.0)).norm() < 1e-12);
        // Inside: (alpha / phi) z.
        let z = Vector2::new(0.006, -0.008);
        assert!((t.eval(&z) - z * (20.0 / 0.02)).norm() < 1e-12);
        assert!(t.inside_layer(&z) && !t.inside_layer(&Vector2::new(3.0, 4.0)));
        // Continuous across the layer's edge.
        let edge = Vector2::new(0.02, 0.0);
        let just_in = t.eval(&(edge * (1.0 - 1e-12)));
        let just_out = t.eval(&(edge * (1.0 + 1e-12)));
        assert!((just_in - just_out).norm() < 1e-9);
        // Pure unit vector: 0 at the origin, unit norm elsewhere.
        let pure = RobustTerm::<2>::unit_vector(1.0, 0.0).unwrap();
        assert_eq!(pure.eval(&Vector2::zeros()), Vector2::zeros());
        assert!((pure.eval(&Vector2::new(1e-200, 0.0)).norm() - 1.0).abs() < 1e-12);
        // NaN anywhere poisons the whole vector (the norm is NaN).
        let nan = t.eval(&Vector2::new(f64::NAN, 0.0));
        assert!(nan.iter().all(|v| v.is_nan()));
        let inf = t.eval(&Vector2::new(f64::INFINITY, 0.0));
        assert!(inf.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn linear_term_is_alpha_z() {
        let t = RobustTerm::<3>::linear(20.0).unwrap();
        assert_eq!(
            t.eval(&Vector3::new(1.0, -2.0, 0.5)),
            Vector3::new(20.0, -40.0, 10.0)
        );
    }

    #[test]
    fn spong_term_equals_the_two_branch_definition() {
        // HyRiSo (19): -rho v/|v| if |v| > eps, -(rho/eps) v otherwise (sign applied outside).
        let (rho, eps) = (3.0, 0.5);
        let t = RobustTerm::<3>::unit_vector(rho, eps).unwrap();
        for v in [
            Vector3::new(1.0, 2.0, -2.0),
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(0.5, 0.0, 0.0),
        ] {
            let n = v.norm();
            let expected = if n > eps {
                v * (rho / n)
            } else {
                v * (rho / eps)
            };
            assert!((t.eval(&v) - expected).norm() < 1e-12, "{v}");
        }
    }

    #[test]
    fn bad_parameters_are_rejected_by_name() {
        let e = RobustTerm::<2>::unit_vector(1.0, -0.1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "robust term: phi[0] = -0.1 must be finite and >= 0"
        );
        let e =
            RobustTerm::per_component(Vector2::new(1.0, f64::NAN), Vector2::zeros()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "robust term: alpha[1] = NaN must be finite and >= 0"
        );
        assert_eq!(
            RobustForm::from_name("unit_vector"),
            Some(RobustForm::UnitVector)
        );
        assert_eq!(RobustForm::from_name("sign"), None);
    }
}
