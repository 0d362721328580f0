//! A per-component first-order linear filter `ẏ = −a ⊙ y + b ⊙ u`, discretised exactly for a
//! zero-order-hold input.
//!
//! With the input held at `u_k` over one period `Δt`, the exact solution at the end of the
//! period is, per component,
//!
//! ```text
//! y_{k+1} = e^{−a Δt} y_k + (1 − e^{−a Δt}) (b / a) u_k      (a > 0)
//! y_{k+1} = y_k + b Δt u_k                                   (a = 0: an integrator)
//! ```
//!
//! (`1 − e^{−aΔt}` is computed as `−expm1(−aΔt)`, accurate for small `aΔt`). The two
//! coefficients are computed once at construction, so a step is one multiply-add per
//! component, allocation-free.
//!
//! Uses in the papers:
//! - Sharifi et al. 2015, the interaction-torque estimator (18) `l̂̇ + Ξ l̂ = K_f τ̂_d`:
//!   `a = diag(Ξ)` (1/s), `b = diag(K_f) = diag(M_d⁻¹)` (1/(kg m²)), `u = τ̂_d` (N m), `y = l̂`
//!   (rad/s). [`FirstOrderFilter::rate`] gives `l̂̇` for `q̈_r`.
//! - Kazerooni 1990, the compliance `H0/(T s + 1)` per axis: [`FirstOrderFilter::low_pass`]
//!   with DC gain `H0` (m/N) and time constant `T` (s); see
//!   [`super::compliance_filter::ComplianceFilter`].

use nalgebra::SVector;

/// Why a filter could not be built.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum FilterError {
    #[error("first-order filter: {what}[{index}] = {value} must be {expected}")]
    Parameter {
        what: &'static str,
        index: usize,
        value: f64,
        expected: &'static str,
    },
    #[error("first-order filter: period {0} s must be finite and > 0")]
    Period(f64),
}

/// `ẏ = −a ⊙ y + b ⊙ u` per component, exact under a zero-order-hold input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderFilter<const N: usize> {
    /// Pole magnitudes, 1/s (`+∞` for a static component of [`Self::low_pass`]).
    a: SVector<f64, N>,
    /// Input gains (output unit per input unit per second; the DC gain for static ones).
    b: SVector<f64, N>,
    /// Control period, s.
    dt: f64,
    /// `e^{−a Δt}`.
    decay: SVector<f64, N>,
    /// `(1 − e^{−a Δt}) b / a`, or `b Δt` for `a = 0`, or the gain for static components.
    input_gain: SVector<f64, N>,
    /// Components with no dynamics (`T = 0` in [`Self::low_pass`]).
    static_gain: [bool; N],
    y: SVector<f64, N>,
}

fn period(dt: f64) -> Result<f64, FilterError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(dt)
    } else {
        Err(FilterError::Period(dt))
    }
}

impl<const N: usize> FirstOrderFilter<N> {
    /// The filter `ẏ = −a ⊙ y + b ⊙ u` for period `dt` (s), state 0. `a_i` finite and `≥ 0`
    /// (`a_i = 0` is an integrator), `b_i` finite.
    pub fn new(a: SVector<f64, N>, b: SVector<f64, N>, dt: f64) -> Result<Self, FilterError> {
        let dt = period(dt)?;
        for i in 0..N {
            if !(a[i].is_finite() && a[i] >= 0.0) {
                return Err(FilterError::Parameter {
                    what: "a",
                    index: i,
                    value: a[i],
                    expected: "finite and >= 0 (a stable or integrating pole)",
                });
            }
            if !b[i].is_finite() {
                return Err(FilterError::Parameter {
                    what: "b",
                    index: i,
                    value: b[i],
                    expected: "finite",
                });
            }
        }
        let decay = a.map(|ai| (-ai * dt).exp());
        let input_gain = SVector::from_fn(|i, _| {
            if a[i] > 0.0 {
                -(-a[i] * dt).exp_m1() * b[i] / a[i]
            } else {
                b[i] * dt
            }
        });
        Ok(Self {
            a,
            b,
            dt,
            decay,
            input_gain,
            static_gain: [false; N],
            y: SVector::zeros(),
        })
    }

    /// The low-pass `k / (T s + 1)` per component: DC gain `gain_i` (any finite value, 0 for
    /// an axis without compliance) and time constant `time_constant_i` (s, finite `≥ 0`).
    /// `T_i = 0` makes component `i` a static gain `y_i = k_i u_i` (no lag).
    pub fn low_pass(
        gain: SVector<f64, N>,
        time_constant: SVector<f64, N>,
        dt: f64,
    ) -> Result<Self, FilterError> {
        for i in 0..N {
            if !(time_constant[i].is_finite() && time_constant[i] >= 0.0) {
                return Err(FilterError::Parameter {
                    what: "time_constant",
                    index: i,
                    value: time_constant[i],
                    expected: "finite and >= 0 s",
                });
            }
            if !gain[i].is_finite() {
                return Err(FilterError::Parameter {
                    what: "gain",
                    index: i,
                    value: gain[i],
                    expected: "finite",
                });
            }
        }
        let static_gain: [bool; N] = std::array::from_fn(|i| time_constant[i] == 0.0);
        // Dynamic components: a = 1/T, b = k/T. Static ones get placeholders, fixed below.
        let a = SVector::from_fn(|i, _| {
            if static_gain[i] {
                1.0
            } else {
                1.0 / time_constant[i]
            }
        });
        let b = SVector::from_fn(|i, _| {
            if static_gain[i] {
                gain[i]
            } else {
                gain[i] / time_constant[i]
            }
        });
        let mut f = Self::new(a, b, dt)?;
        for i in 0..N {
            if static_gain[i] {
                f.a[i] = f64::INFINITY;
                f.b[i] = gain[i];
                f.decay[i] = 0.0;
                f.input_gain[i] = gain[i];
            }
        }
        f.static_gain = static_gain;
        Ok(f)
    }

    /// Advance one period with the input held at `u` (the sample at the period's start):
    /// returns `y` at the period's end.
    #[inline]
    pub fn step(&mut self, u: &SVector<f64, N>) -> SVector<f64, N> {
        self.y = self.decay.component_mul(&self.y) + self.input_gain.component_mul(u);
        self.y
    }

    /// The current output `y`.
    #[inline]
    pub fn output(&self) -> &SVector<f64, N> {
        &self.y
    }

    /// `ẏ = −a ⊙ y + b ⊙ u` at the current state (static components: 0, their output is
    /// piecewise constant under a held input).
    #[inline]
    pub fn rate(&self, u: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::from_fn(|i, _| {
            if self.static_gain[i] {
                0.0
            } else {
                -self.a[i] * self.y[i] + self.b[i] * u[i]
            }
        })
    }

    /// Set the state to `y0`.
    pub fn reset(&mut self, y0: &SVector<f64, N>) {
        self.y = *y0;
    }

    /// Set the state to the steady state for a constant input `u` (`y = (b/a) u`); integrating
    /// components (`a = 0`) keep their state.
    pub fn reset_steady(&mut self, u: &SVector<f64, N>) {
        for i in 0..N {
            if self.static_gain[i] {
                self.y[i] = self.b[i] * u[i];
            } else if self.a[i] > 0.0 {
                self.y[i] = self.b[i] / self.a[i] * u[i];
            }
        }
    }

    /// DC gain `b/a` per component (`+∞`/NaN-free: an integrator reports `f64::INFINITY`
    /// times the sign of `b`, or 0 when `b = 0`).
    pub fn dc_gain(&self) -> SVector<f64, N> {
        SVector::from_fn(|i, _| {
            if self.static_gain[i] {
                self.b[i]
            } else if self.a[i] > 0.0 {
                self.b[i] / self.a[i]
            } else if self.b[i] == 0.0 {
                0.0
            } else {
                f64::INFINITY.copysign(self.b[i])
            }
        })
    }

    /// The period the coefficients were computed for, s.
    pub fn period(&self) -> f64 {
        self.dt
    }

    /// Pole magnitudes `a`, 1/s (`+∞` for static components).
    pub fn poles(&self) -> &SVector<f64, N> {
        &self.a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn step_response_matches_the_closed_form_at_every_sample() {
        // y(t) = (b/a) u (1 - e^{-a t}) from rest.
        let (a, b, dt) = (Vector2::new(10.0, 0.5), Vector2::new(3.0, -2.0), 1e-3);
        let mut f = FirstOrderFilter::new(a, b, dt).unwrap();
        let u = Vector2::new(2.0, 4.0);
        for k in 1..=5000 {
            let y = f.step(&u);
            let t = k as f64 * dt;
            for i in 0..2 {
                let exact = b[i] / a[i] * u[i] * -(-a[i] * t).exp_m1();
                assert!(
                    (y[i] - exact).abs() <= 1e-12 * (1.0 + exact.abs()),
                    "k {k} i {i}: {} vs {exact}",
                    y[i]
                );
            }
        }
    }

    #[test]
    fn dc_gain_is_b_over_a_and_is_reached() {
        let mut f =
            FirstOrderFilter::new(Vector2::new(20.0, 5.0), Vector2::new(0.1, 0.5), 1e-3).unwrap();
        assert_eq!(f.dc_gain(), Vector2::new(0.1 / 20.0, 0.1));
        let u = Vector2::new(-7.0, 3.0);
        for _ in 0..20_000 {
            f.step(&u);
        }
        assert!((f.output() - f.dc_gain().component_mul(&u)).norm() < 1e-12);
        // At steady state the rate vanishes.
        assert!(f.rate(&u).norm() < 1e-10);
    }

    #[test]
    fn integrator_component_accumulates_b_dt_u() {
        let mut f =
            FirstOrderFilter::new(Vector2::new(0.0, 1.0), Vector2::new(2.0, 1.0), 0.01).unwrap();
        for _ in 0..100 {
            f.step(&Vector2::new(1.5, 0.0));
        }
        assert!((f.output()[0] - 2.0 * 1.5 * 1.0).abs() < 1e-12);
        assert_eq!(f.dc_gain()[0], f64::INFINITY);
    }

    #[test]
    fn rate_is_the_right_hand_side_and_matches_the_discrete_derivative() {
        let mut f =
            FirstOrderFilter::new(Vector2::new(10.0, 10.0), Vector2::new(1.0, 1.0), 1e-6).unwrap();
        f.reset(&Vector2::new(0.3, -0.2));
        let u = Vector2::new(1.0, -1.0);
        let r = f.rate(&u);
        assert_eq!(r, Vector2::new(-3.0 + 1.0, 2.0 - 1.0));
        let y0 = *f.output();
        let y1 = f.step(&u);
        assert!(((y1 - y0) / 1e-6 - r).norm() < 1e-4);
    }

    #[test]
    fn kazerooni_low_pass_matches_the_specs_update() {
        // Spec 1.4: x_f <- a x_f + (1 - a) H0 f_n, a = exp(-Ts/T).
        let (h0, t, dt) = (0.0003, 0.05, 1e-3);
        let mut f = FirstOrderFilter::<1>::low_pass(
            nalgebra::Vector1::new(h0),
            nalgebra::Vector1::new(t),
            dt,
        )
        .unwrap();
        let a = (-dt / t).exp();
        let mut x = 0.0;
        for k in 0..300 {
            let fn_ = 10.0 + (k as f64 * 0.1).sin();
            x = a * x + (1.0 - a) * h0 * fn_;
            let y = f.step(&nalgebra::Vector1::new(fn_))[0];
            assert!((y - x).abs() < 1e-15, "{y} vs {x}");
        }
        assert!((f.dc_gain()[0] - h0).abs() < 1e-18);
    }

    #[test]
    fn zero_time_constant_is_a_static_gain_and_zero_gain_stays_zero() {
        let mut f = FirstOrderFilter::low_pass(
            Vector3::new(0.001, 0.0, 0.002),
            Vector3::new(0.0, 0.05, 0.05),
            1e-3,
        )
        .unwrap();
        let y = f.step(&Vector3::new(10.0, 10.0, 10.0));
        assert_eq!(y[0], 0.01);
        assert_eq!(y[1], 0.0);
        assert!(y[2] > 0.0 && y[2] < 0.02);
        assert_eq!(f.rate(&Vector3::new(10.0, 10.0, 10.0))[0], 0.0);
        f.reset_steady(&Vector3::new(1.0, 1.0, 1.0));
        assert_eq!(*f.output(), Vector3::new(0.001, 0.0, 0.002));
    }

    #[test]
    fn bad_parameters_name_the_component() {
        let e = FirstOrderFilter::new(Vector2::new(1.0, -1.0), Vector2::new(1.0, 1.0), 1e-3)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "first-order filter: a[1] = -1 must be finite and >= 0 (a stable or integrating pole)"
        );
        let e =
            FirstOrderFilter::new(Vector2::new(1.0, 1.0), Vector2::new(1.0, 1.0), 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "first-order filter: period 0 s must be finite and > 0"
        );
        let e =
            FirstOrderFilter::low_pass(Vector2::new(1.0, 1.0), Vector2::new(f64::NAN, 1.0), 1e-3)
                .unwrap_err();
        assert!(e.to_string().contains("time_constant[0] = NaN"), "{e}");
    }
}
