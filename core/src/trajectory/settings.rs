//! Range checks of the `[trajectory]` (with `[trajectory.ik]`) and `[executor]` settings.
//!
//! Every numeric setting has a range; a value outside it (NaN included: every check is written
//! `!(lo <= v && v <= hi)`) is refused with the key, the value and the range, so that a typo
//! cannot silently disable a safety function (a NaN `path_tolerance` used to switch the path
//! check off). The daemon calls [`ValidationConfig::validate`] and [`ExecutorConfig::validate`]
//! with its control period before anything starts. Why each range is what it is: see the
//! comments below and docs/protocol.md ("Validation").

use super::executor::ExecutorConfig;
use super::ik::IkConfig;
use super::number::Compact;
use super::validate::ValidationConfig;

/// Hard ceiling of `max_segment_duration`, s (one day). A single segment longer than this is a
/// unit mistake (ms typed as s), not a motion.
pub const MAX_SEGMENT_DURATION_CEILING: f64 = 86_400.0;
/// Hard ceiling of `max_duration`, s (one week). f64 time keeps 0.1 ns resolution there and
/// every quintic term stays many orders of magnitude from overflow (h^5 < 1e29).
pub const MAX_DURATION_CEILING: f64 = 604_800.0;
/// Largest `max_points`: 10 million points are 2 GB on the wire.
pub const MAX_POINTS_CEILING: usize = 10_000_000;

/// A setting outside its range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SettingsError {
    #[error("{key}: must be in {range}, got {value}")]
    OutOfRange {
        /// `section.key`, e.g. `executor.path_tolerance`.
        key: &'static str,
        /// The value as configured (compact notation).
        value: String,
        /// The accepted range with its unit, e.g. `(0, 1] rad`.
        range: String,
    },
}

impl SettingsError {
    pub fn key(&self) -> &'static str {
        match self {
            SettingsError::OutOfRange { key, .. } => key,
        }
    }
}

/// Whether the lower end of a range is included.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Lower {
    Closed,
    Open,
}

/// `value` in `[lo, hi]` (or `(lo, hi]`); NaN is always outside.
fn real(
    key: &'static str,
    value: f64,
    lower: Lower,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<(), SettingsError> {
    let above_lo = match lower {
        Lower::Closed => value >= lo,
        Lower::Open => value > lo,
    };
    if above_lo && value <= hi {
        return Ok(());
    }
    let open = if lower == Lower::Open { "(" } else { "[" };
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Err(SettingsError::OutOfRange {
        key,
        value: Compact(value).to_string(),
        range: format!("{open}{}, {}]{unit}", Compact(lo), Compact(hi)),
    })
}

fn integer(key: &'static str, value: usize, lo: usize, hi: usize) -> Result<(), SettingsError> {
    if (lo..=hi).contains(&value) {
        return Ok(());
    }
    Err(SettingsError::OutOfRange {
        key,
        value: value.to_string(),
        range: format!("[{lo}, {hi}]"),
    })
}

impl ValidationConfig {
    /// Checks every setting against its range. `period` is the daemon's control period
    /// (`loop.period`, s): no segment may be shorter than one cycle, since the loop samples
    /// the trajectory once per cycle and would see anything faster as a step.
    pub fn validate(&self, period: f64) -> Result<(), SettingsError> {
        integer(
            "trajectory.max_points",
            self.max_points,
            1,
            MAX_POINTS_CEILING,
        )?;
        // Point 0 within this of the robot is taken as is, i.e. the reference may start up
        // to this far from the measured position: a step. 0.1 rad already saturates the
        // PUMA's joint 1 torque under the default gains; farther starts need an approach.
        real(
            "trajectory.start_tolerance",
            self.start_tolerance,
            Lower::Closed,
            0.0,
            0.1,
            "rad",
        )?;
        real(
            "trajectory.start_tolerance_m",
            self.start_tolerance_m,
            Lower::Closed,
            0.0,
            0.05,
            "m",
        )?;
        real(
            "trajectory.start_tolerance_rad",
            self.start_tolerance_rad,
            Lower::Closed,
            0.0,
            0.1,
            "rad",
        )?;
        // The shortest segment: at least one control period (the loop cannot render a
        // faster motion), at most 1 s (a longer minimum refuses ordinary dense paths).
        real(
            "trajectory.min_segment_duration",
            self.min_segment_duration,
            Lower::Closed,
            period,
            1.0,
            "s (from loop.period)",
        )?;
        real(
            "trajectory.max_segment_duration",
            self.max_segment_duration,
            Lower::Closed,
            self.min_segment_duration,
            MAX_SEGMENT_DURATION_CEILING,
            "s (from min_segment_duration)",
        )?;
        real(
            "trajectory.max_duration",
            self.max_duration,
            Lower::Closed,
            self.max_segment_duration,
            MAX_DURATION_CEILING,
            "s (from max_segment_duration)",
        )?;
        // The approach is itself a segment.
        real(
            "trajectory.approach_min_duration",
            self.approach_min_duration,
            Lower::Closed,
            self.min_segment_duration,
            self.max_segment_duration,
            "s (min_segment_duration to max_segment_duration)",
        )?;
        // More than 1 would let the approach exceed the robot's limits (it is then rejected
        // by the path check anyway, but every approach would fail).
        real(
            "trajectory.approach_limit_fraction",
            self.approach_limit_fraction,
            Lower::Open,
            0.0,
            1.0,
            "",
        )?;
        // A quaternion more than 10 % off unit length is not a rounding error of a unit one.
        real(
            "trajectory.quaternion_tolerance",
            self.quaternion_tolerance,
            Lower::Open,
            0.0,
            0.1,
            "",
        )?;
        self.ik.validate()
    }
}

impl IkConfig {
    /// Ranges of `[trajectory.ik]`.
    pub fn validate(&self) -> Result<(), SettingsError> {
        integer(
            "trajectory.ik.max_iterations",
            self.max_iterations,
            1,
            10_000,
        )?;
        // A pose error above 1 cm / 0.01 rad is not "reached".
        real(
            "trajectory.ik.position_tolerance",
            self.position_tolerance,
            Lower::Open,
            0.0,
            0.01,
            "m",
        )?;
        real(
            "trajectory.ik.orientation_tolerance",
            self.orientation_tolerance,
            Lower::Open,
            0.0,
            0.01,
            "rad",
        )?;
        real(
            "trajectory.ik.damping",
            self.damping,
            Lower::Closed,
            0.0,
            1.0,
            "",
        )?;
        real(
            "trajectory.ik.max_step",
            self.max_step,
            Lower::Open,
            0.0,
            std::f64::consts::PI,
            "rad",
        )
    }
}

impl ExecutorConfig {
    /// Checks every setting against its range; `period` is the control period (s).
    pub fn validate(&self, period: f64) -> Result<(), SettingsError> {
        // The path check is the executor's tracking watchdog: it can be loosened, never
        // switched off (0 or NaN), and not beyond 1 rad / 0.5 m, where a stalled or
        // runaway joint would have moved a large part of its range before anything stops it.
        real(
            "executor.path_tolerance",
            self.path_tolerance,
            Lower::Open,
            0.0,
            1.0,
            "rad",
        )?;
        real(
            "executor.path_tolerance_m",
            self.path_tolerance_m,
            Lower::Open,
            0.0,
            0.5,
            "m",
        )?;
        // The path check runs first in the goal window too, so a goal tolerance above the
        // path tolerance is capped by it in effect; only 0 / NaN (never reached) and the
        // path bounds are refused.
        real(
            "executor.goal_tolerance",
            self.goal_tolerance,
            Lower::Open,
            0.0,
            1.0,
            "rad",
        )?;
        real(
            "executor.goal_tolerance_m",
            self.goal_tolerance_m,
            Lower::Open,
            0.0,
            0.5,
            "m",
        )?;
        real(
            "executor.goal_time",
            self.goal_time,
            Lower::Closed,
            period,
            600.0,
            "s (from loop.period)",
        )?;
        // A blend or ramp shorter than one cycle is a step of the reference.
        real(
            "executor.blend_time",
            self.blend_time,
            Lower::Closed,
            period,
            10.0,
            "s (from loop.period)",
        )?;
        real(
            "executor.min_ramp_time",
            self.min_ramp_time,
            Lower::Closed,
            period,
            10.0,
            "s (from loop.period)",
        )?;
        // Stops may not be planned beyond the acceleration limits.
        real(
            "executor.stop_limit_fraction",
            self.stop_limit_fraction,
            Lower::Open,
            0.0,
            1.0,
            "",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD: f64 = 1e-3;

    #[test]
    fn defaults_are_valid() {
        ValidationConfig::default().validate(PERIOD).unwrap();
        ExecutorConfig::default().validate(PERIOD).unwrap();
    }

    #[test]
    fn regression_nan_path_tolerance_is_refused_with_key_value_and_range() {
        let c = ExecutorConfig {
            path_tolerance: f64::NAN,
            ..ExecutorConfig::default()
        };
        let e = c.validate(PERIOD).unwrap_err();
        assert_eq!(
            e.to_string(),
            "executor.path_tolerance: must be in (0, 1] rad, got NaN"
        );
        assert_eq!(e.key(), "executor.path_tolerance");
    }

    #[test]
    fn regression_max_points_zero_and_negative_start_tolerance_are_refused() {
        let c = ValidationConfig {
            max_points: 0,
            ..ValidationConfig::default()
        };
        assert_eq!(
            c.validate(PERIOD).unwrap_err().to_string(),
            "trajectory.max_points: must be in [1, 10000000], got 0"
        );
        let c = ValidationConfig {
            start_tolerance: -1.0,
            ..ValidationConfig::default()
        };
        assert_eq!(
            c.validate(PERIOD).unwrap_err().to_string(),
            "trajectory.start_tolerance: must be in [0, 0.1] rad, got -1"
        );
    }

    #[test]
    fn minimum_segment_below_the_loop_period_is_refused() {
        let c = ValidationConfig {
            min_segment_duration: 5e-4,
            ..ValidationConfig::default()
        };
        assert_eq!(
            c.validate(PERIOD).unwrap_err().to_string(),
            "trajectory.min_segment_duration: must be in [0.001, 1] s (from loop.period), got 5e-4"
        );
        // The same minimum is fine for a 0.5 ms loop.
        c.validate(5e-4).unwrap();
    }

    #[test]
    fn every_field_is_checked() {
        let v = ValidationConfig::default();
        let bad_validation: Vec<(&str, ValidationConfig)> = vec![
            (
                "trajectory.max_points",
                ValidationConfig {
                    max_points: 20_000_000,
                    ..v
                },
            ),
            (
                "trajectory.start_tolerance",
                ValidationConfig {
                    start_tolerance: 0.5,
                    ..v
                },
            ),
            (
                "trajectory.start_tolerance_m",
                ValidationConfig {
                    start_tolerance_m: f64::NAN,
                    ..v
                },
            ),
            (
                "trajectory.start_tolerance_rad",
                ValidationConfig {
                    start_tolerance_rad: -0.1,
                    ..v
                },
            ),
            (
                "trajectory.max_segment_duration",
                ValidationConfig {
                    max_segment_duration: 1e155,
                    ..v
                },
            ),
            (
                "trajectory.max_segment_duration",
                ValidationConfig {
                    max_segment_duration: 1e-4,
                    ..v
                },
            ),
            (
                "trajectory.max_duration",
                ValidationConfig {
                    max_duration: f64::INFINITY,
                    ..v
                },
            ),
            (
                "trajectory.approach_min_duration",
                ValidationConfig {
                    approach_min_duration: 0.0,
                    ..v
                },
            ),
            (
                "trajectory.approach_limit_fraction",
                ValidationConfig {
                    approach_limit_fraction: 1.5,
                    ..v
                },
            ),
            (
                "trajectory.quaternion_tolerance",
                ValidationConfig {
                    quaternion_tolerance: f64::NAN,
                    ..v
                },
            ),
            (
                "trajectory.ik.max_iterations",
                ValidationConfig {
                    ik: IkConfig {
                        max_iterations: 0,
                        ..v.ik
                    },
                    ..v
                },
            ),
            (
                "trajectory.ik.position_tolerance",
                ValidationConfig {
                    ik: IkConfig {
                        position_tolerance: 0.0,
                        ..v.ik
                    },
                    ..v
                },
            ),
            (
                "trajectory.ik.orientation_tolerance",
                ValidationConfig {
                    ik: IkConfig {
                        orientation_tolerance: 1.0,
                        ..v.ik
                    },
                    ..v
                },
            ),
            (
                "trajectory.ik.damping",
                ValidationConfig {
                    ik: IkConfig {
                        damping: f64::NAN,
                        ..v.ik
                    },
                    ..v
                },
            ),
            (
                "trajectory.ik.max_step",
                ValidationConfig {
                    ik: IkConfig {
                        max_step: -1.0,
                        ..v.ik
                    },
                    ..v
                },
            ),
        ];
        for (key, c) in bad_validation {
            assert_eq!(c.validate(PERIOD).map_err(|e| e.key()), Err(key), "{c:?}");
        }
        let x = ExecutorConfig::default();
        let bad_executor: Vec<(&str, ExecutorConfig)> = vec![
            (
                "executor.path_tolerance",
                ExecutorConfig {
                    path_tolerance: 0.0,
                    ..x
                },
            ),
            (
                "executor.path_tolerance_m",
                ExecutorConfig {
                    path_tolerance_m: f64::NAN,
                    ..x
                },
            ),
            (
                "executor.goal_tolerance",
                ExecutorConfig {
                    goal_tolerance: 1.5,
                    ..x
                },
            ),
            (
                "executor.goal_tolerance_m",
                ExecutorConfig {
                    goal_tolerance_m: -0.01,
                    ..x
                },
            ),
            (
                "executor.goal_time",
                ExecutorConfig {
                    goal_time: f64::NAN,
                    ..x
                },
            ),
            (
                "executor.blend_time",
                ExecutorConfig {
                    blend_time: 0.0,
                    ..x
                },
            ),
            (
                "executor.min_ramp_time",
                ExecutorConfig {
                    min_ramp_time: 1e308,
                    ..x
                },
            ),
            (
                "executor.stop_limit_fraction",
                ExecutorConfig {
                    stop_limit_fraction: 2.0,
                    ..x
                },
            ),
        ];
        for (key, c) in bad_executor {
            assert_eq!(c.validate(PERIOD).map_err(|e| e.key()), Err(key), "{c:?}");
        }
        let e = ExecutorConfig {
            min_ramp_time: 1e308,
            ..x
        }
        .validate(PERIOD)
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "executor.min_ramp_time: must be in [0.001, 10] s (from loop.period), got 1e308"
        );
    }
}
