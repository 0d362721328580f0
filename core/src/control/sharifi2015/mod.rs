//! Model-free impedance control with singularity handling after Sharifi, Talebi &
//! Doustmohammadi (2015), "A Safe Interaction of Robot Assisted Rehabilitation, Based on
//! Model-Free Impedance Control with Singularity Avoidance", IJRA 4(2), 98–108. See
//! docs/sharifi2015.md for every interpretation of the paper and of its spec.
//!
//! [`Sharifi2015`] (`sharifi2015`): the impedance law (16)-(23) ([`controller`]) on a rest
//! trajectory shaped by Tan's hybrid automaton ([`rest_trajectory`], composition A), with the
//! desired impedance factorised as (10) ([`impedance`]) and the gains of (22) from the model's
//! bounds ([`gains`]).

pub mod controller;
pub mod error;
pub mod gains;
pub mod impedance;
pub mod params;
pub mod rest_trajectory;

pub use controller::{bounds_config, ImpedanceSignals, Sharifi2015, SHARIFI2015_DIAGNOSTICS};
pub use error::Sharifi2015Error;
pub use gains::{GainBounds, ModelFreeGains};
pub use impedance::Impedance;
pub use params::Sharifi2015Params;
pub use rest_trajectory::{RestSample, RestTrajectory};
