//! The model-free gains K1..K4 of (21)-(22) and their check against the model's bounds.
//!
//! (22) with Remark 1's per-joint gains and row bounds (the proof goes through component by
//! component, zᵀv ≤ Σ|z_i||v_i|): `k1,i ≥ k_M,i` (sup ‖row_i M‖), `k2,i ≥ k_C,i` (sup
//! ‖row_i C‖/‖q̇‖, Christoffel form), `k3,i ≥ k_G,i + F_c,i + k_d` (sup |g_i|, the Coulomb
//! friction (1) leaves out, the noise budget of Assumption 1), and, for the viscous friction
//! (1) also leaves out, `k4,i ≥ B_i` on an added `K4 ‖q̇‖` term. Derived gains are margin ×
//! bound (margins ≥ 1, the bounds are sampled lower estimates of a sup).

use super::error::Sharifi2015Error;
use super::params::Sharifi2015Params;
use crate::model::{JVec, ModelBounds};

/// K1 (kg m²), K2 (kg m²), K3 (N m), K4 (N m s/rad), per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelFreeGains<const N: usize> {
    pub k1: JVec<N>,
    pub k2: JVec<N>,
    pub k3: JVec<N>,
    pub k4: JVec<N>,
}

/// The lower bounds (22) of the gains for a model's bounds and a noise budget.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainBounds<const N: usize> {
    pub k1: JVec<N>,
    pub k2: JVec<N>,
    pub k3: JVec<N>,
    pub k4: JVec<N>,
}

impl<const N: usize> GainBounds<N> {
    pub fn from_bounds(bounds: &ModelBounds, noise_budget: f64) -> Result<Self, Sharifi2015Error> {
        if bounds.dof != N {
            return Err(Sharifi2015Error::BoundsJoints {
                expected: N,
                found: bounds.dof,
            });
        }
        Ok(Self {
            k1: JVec::from_fn(|i, _| bounds.mass.rows[i].bound),
            k2: JVec::from_fn(|i, _| bounds.coriolis.rows[i].bound),
            k3: JVec::from_fn(|i, _| {
                bounds.gravity.rows[i].bound + bounds.friction.coulomb[i] + noise_budget
            }),
            k4: JVec::from_fn(|i, _| bounds.friction.viscous[i]),
        })
    }
}

/// A per-joint list (one value = every joint).
pub fn per_joint<const N: usize>(
    key: &'static str,
    values: &[f64],
) -> Result<JVec<N>, Sharifi2015Error> {
    match values.len() {
        1 => Ok(JVec::repeat(values[0])),
        l if l == N => Ok(JVec::from_column_slice(values)),
        l => Err(Sharifi2015Error::JointCount {
            key,
            given: l,
            joints: N,
        }),
    }
}

fn non_negative<const N: usize>(key: &'static str, v: &JVec<N>) -> Result<(), Sharifi2015Error> {
    for (i, x) in v.iter().enumerate() {
        if !(x.is_finite() && *x >= 0.0) {
            return Err(Sharifi2015Error::OutOfRange {
                key,
                joint: i + 1,
                range: "finite values >= 0",
                value: *x,
            });
        }
    }
    Ok(())
}

fn margin(key: &'static str, value: f64) -> Result<f64, Sharifi2015Error> {
    if !(value.is_finite() && value >= 1.0) {
        return Err(Sharifi2015Error::Setting {
            key,
            range: "[1, inf) (a factor over a sampled bound)",
            value,
        });
    }
    Ok(value)
}

impl<const N: usize> ModelFreeGains<N> {
    /// The configured gains, or margin × bound where none are configured; refused below the
    /// bounds unless `allow_below_bounds`.
    pub fn resolve(
        params: &Sharifi2015Params,
        bounds: &GainBounds<N>,
    ) -> Result<Self, Sharifi2015Error> {
        let choose = |key: &'static str,
                      configured: &[f64],
                      derived: JVec<N>|
         -> Result<JVec<N>, Sharifi2015Error> {
            let v = if configured.is_empty() {
                derived
            } else {
                per_joint::<N>(key, configured)?
            };
            non_negative(key, &v)?;
            Ok(v)
        };
        let m1 = margin("k1_margin", params.k1_margin)?;
        let m2 = margin("k2_margin", params.k2_margin)?;
        let m3 = margin("k3_margin", params.k3_margin)?;
        let m4 = margin("k4_margin", params.k4_margin)?;
        if !(params.k2_floor.is_finite() && params.k2_floor >= 0.0) {
            return Err(Sharifi2015Error::Setting {
                key: "k2_floor",
                range: "finite values >= 0",
                value: params.k2_floor,
            });
        }
        let gains = Self {
            k1: choose("k1", &params.k1, bounds.k1 * m1)?,
            k2: choose(
                "k2",
                &params.k2,
                (bounds.k2 * m2).map(|x| x.max(params.k2_floor)),
            )?,
            k3: choose("k3", &params.k3, bounds.k3 * m3)?,
            k4: choose("k4", &params.k4, bounds.k4 * m4)?,
        };
        if !params.allow_below_bounds {
            gains.check(bounds)?;
        }
        Ok(gains)
    }

    /// `Err` naming the first gain below its bound (22).
    pub fn check(&self, bounds: &GainBounds<N>) -> Result<(), Sharifi2015Error> {
        let rows = [
            ("k1", &self.k1, &bounds.k1, "row bound of M, kg m²"),
            ("k2", &self.k2, &bounds.k2, "row bound of C, kg m²"),
            (
                "k3",
                &self.k3,
                &bounds.k3,
                "row bound of g + Coulomb friction + noise budget, N m",
            ),
            ("k4", &self.k4, &bounds.k4, "viscous friction, N m s/rad"),
        ];
        for (key, gain, bound, what) in rows {
            for i in 0..N {
                if !(gain[i].is_finite() && gain[i] >= bound[i]) {
                    return Err(Sharifi2015Error::BelowBound {
                        key,
                        joint: i + 1,
                        value: gain[i],
                        bound: bound[i],
                        what,
                    });
                }
            }
        }
        Ok(())
    }
}
