//! Why a `sharifi2015` controller could not be built. Messages name the key as written in
//! `[controllers.sharifi2015]`.

use crate::control::first_order_filter::FilterError;
use crate::model::BoundsError;

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Sharifi2015Error {
    #[error("{key}: {given} values given, the robot has {joints} joints (give 1 or {joints})")]
    JointCount {
        key: &'static str,
        given: usize,
        joints: usize,
    },
    /// A per-joint value; `joint` counts from 1.
    #[error("{key}[{joint}]: must be in {range}, got {value}")]
    OutOfRange {
        key: &'static str,
        joint: usize,
        range: &'static str,
        value: f64,
    },
    /// A single setting.
    #[error("{key}: must be in {range}, got {value}")]
    Setting {
        key: &'static str,
        range: &'static str,
        value: f64,
    },
    #[error(
        "cd[{joint}]: under-damped desired impedance ((cd/md)² = {kd2} < 4 gd/md = {four_kp}): \
         Λ + Ξ = K_d, ΞΛ = K_p of (10) has no real positive solution; give cd ≥ \
         2 √(md gd) = {cd_min}"
    )]
    UnderDamped {
        joint: usize,
        kd2: f64,
        four_kp: f64,
        cd_min: f64,
    },
    #[error(
        "{key}[{joint}] = {value} is below the model's bound {bound} of (22) ({what}); \
         raise it or set allow_below_bounds = true"
    )]
    BelowBound {
        key: &'static str,
        joint: usize,
        value: f64,
        bound: f64,
        what: &'static str,
    },
    #[error("model bounds: {0}")]
    Bounds(#[from] BoundsError),
    #[error("the bounds describe {found} joints, the controller has {expected}")]
    BoundsJoints { expected: usize, found: usize },
    #[error("estimator: {0}")]
    Filter(#[from] FilterError),
}
