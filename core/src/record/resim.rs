//! Re-simulation: a recording's controllers re-run on its recorded inputs, cycle by cycle,
//! and compared bit for bit with the torque each one asked for (`armctl replay --verify`).
//!
//! The controller table is rebuilt from the recorded configuration exactly as the daemon
//! built it ([`crate::control::registry::build_table`] on `[controllers]`), and every cycle
//! is replayed as the loop ran it:
//! - the controller recorded as active is reset at the measured state where the loop reset it
//!   (`FLAG_CONTROLLER_RESET`: first cycle, plant return, switch, Resume after a fault; also
//!   at the first cycle replayed and wherever the recorded controller changes, for recordings
//!   made before the flag existed), stale cycles included;
//! - on cycles with a fresh state it is stepped with the recorded time, measured state,
//!   measured torque and wrench, reference and goal ([`CycleRecord::control_input`]);
//! - stale-state cycles are not stepped (the loop repeats the previous torque), nor are the
//!   cycles of the wrench guard's compliant stop (the loop sends the stop torque);
//! - the run-time obstacles (`SetObstacles`, issue 13) are applied from the recording's
//!   `obstacles_set` events ([`Resim::set_obstacles`]) before the cycle each names, as the
//!   loop applied them before that cycle's step.

use serde::Deserialize;

use super::cycle::{CycleRecord, UnrecordedInput};
use crate::control::registry::{build_table, ControllersConfig, RegistryError};
use crate::control::ControllerTable;
use crate::model::RobotModel;

/// What the re-simulation needs of a recording's configuration (the daemon's effective
/// configuration, recorded as TOML in the metadata): the robot, the loop period and
/// `[controllers]`. Every other key is ignored.
#[derive(Clone, Debug, Deserialize)]
#[serde(default)]
pub struct RecordedSetup {
    pub robot: String,
    #[serde(rename = "loop")]
    pub cycle: RecordedLoop,
    pub controllers: ControllersConfig,
}

/// `[loop]` of a recorded configuration.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(default)]
pub struct RecordedLoop {
    /// Control period, s.
    pub period: f64,
}

impl Default for RecordedLoop {
    fn default() -> Self {
        Self { period: 1e-3 }
    }
}

impl Default for RecordedSetup {
    fn default() -> Self {
        Self {
            robot: "puma560".into(),
            cycle: RecordedLoop::default(),
            controllers: ControllersConfig::default(),
        }
    }
}

/// Why a recording cannot be re-simulated at all.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ResimError {
    #[error("the recorded configuration does not parse: {message}")]
    Config { message: String },
    #[error("the recorded controllers cannot be rebuilt: {0}")]
    Controllers(RegistryError),
    #[error(
        "the recorded controller table [{recorded}] differs from the one this armctl builds [{built}]"
    )]
    TableDiffers { recorded: String, built: String },
}

impl RecordedSetup {
    /// The setup of a recorded configuration.
    pub fn from_toml(text: &str) -> Result<Self, ResimError> {
        toml::from_str(text).map_err(|e: toml::de::Error| ResimError::Config {
            message: e.to_string().trim_end().to_owned(),
        })
    }
}

/// Why one recorded cycle cannot be re-run (the re-simulation stops there).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Unsupported {
    #[error("{recorded} joints recorded, robot has {robot}")]
    JointCount { recorded: u8, robot: usize },
    #[error("controller index {0} is not in the table")]
    UnknownController(u8),
    #[error("fault hold after a non-finite torque (the hold step is not recorded)")]
    FaultHoldStep,
    #[error(transparent)]
    Input(#[from] UnrecordedInput),
}

/// What re-running one recorded cycle found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Replayed {
    /// The recomputed torque equals the recorded one, bit for bit.
    Agreed,
    /// A cycle the loop did not step the controller on (nor does this): a stale state, or the
    /// wrench guard's compliant stop (`FLAG_WRENCH_STOP`).
    Stale,
    /// The recomputed torque of `joint` (0-based) differs from the recorded one.
    Differs {
        joint: usize,
        recorded: f64,
        recomputed: f64,
    },
}

/// The controllers of one recording, re-running its cycles in order.
pub struct Resim<const N: usize> {
    table: ControllerTable<N>,
    period: f64,
    /// The controller of the previous cycle replayed.
    active: Option<u8>,
}

impl<const N: usize> Resim<N> {
    /// The controllers of `setup` for an `N`-joint robot, checked against the names the
    /// recording lists (`RecordingMetadata::controllers`), in table order: the built table
    /// must begin with the recorded one (controllers appended since are accepted).
    pub fn new(setup: &RecordedSetup, recorded_names: &[String]) -> Result<Self, ResimError> {
        let table =
            build_table::<N>(&setup.controllers, &setup.robot).map_err(ResimError::Controllers)?;
        let built: Vec<&str> = table.names().collect();
        // Recorded cycles name controllers by index: a table that extends the recorded one
        // at its end (controllers added since, e.g. `sharifi2015`) gives every recorded index
        // the same controller.
        let extends = built.len() >= recorded_names.len()
            && built
                .iter()
                .zip(recorded_names)
                .all(|(b, r)| *b == r.as_str());
        if !extends {
            return Err(ResimError::TableDiffers {
                recorded: recorded_names.join(", "),
                built: built.join(", "),
            });
        }
        Ok(Self {
            table,
            period: setup.cycle.period,
            active: None,
        })
    }

    /// Apply a recorded `obstacles_set` event (before the cycle it names is re-run): every
    /// controller of the table with an obstacle subtask gets `obstacles`, as the loop does.
    pub fn set_obstacles(&mut self, obstacles: &crate::wire::ObstacleSet) {
        for i in 0..self.table.len() {
            if let Some(c) = self.table.get_mut(i) {
                if c.obstacles().is_some() {
                    c.set_obstacles(obstacles);
                }
            }
        }
    }

    /// Re-run recorded cycle `r` (cycles in recorded order) on `model`.
    pub fn cycle(
        &mut self,
        model: &dyn RobotModel<N>,
        r: &CycleRecord,
    ) -> Result<Replayed, Unsupported> {
        if r.dof as usize != N {
            return Err(Unsupported::JointCount {
                recorded: r.dof,
                robot: N,
            });
        }
        let controller = self
            .table
            .get_mut(r.controller as usize)
            .ok_or(Unsupported::UnknownController(r.controller))?;
        if self.active != Some(r.controller) || r.flags & CycleRecord::FLAG_CONTROLLER_RESET != 0 {
            let (q, qd) = r.measured::<N>();
            controller.reset(model, &q, &qd);
            self.active = Some(r.controller);
        }
        // The loop steps no controller on a stale state, nor in the wrench guard's compliant
        // stop (it is reset where the stop is released: FLAG_CONTROLLER_RESET).
        if r.flags & (CycleRecord::FLAG_STALE_STATE | CycleRecord::FLAG_WRENCH_STOP) != 0 {
            return Ok(Replayed::Stale);
        }
        if r.flags & CycleRecord::FLAG_FAULT_HOLD != 0
            && r.tau_controller[..N].iter().any(|v| !v.is_finite())
        {
            return Err(Unsupported::FaultHoldStep);
        }
        let input = r.control_input::<N>(self.period)?;
        let tau = controller.step(model, &input).tau;
        for j in 0..N {
            if tau[j].to_bits() != r.tau_controller[j].to_bits() {
                return Ok(Replayed::Differs {
                    joint: j,
                    recorded: r.tau_controller[j],
                    recomputed: tau[j],
                });
            }
        }
        Ok(Replayed::Agreed)
    }
}
