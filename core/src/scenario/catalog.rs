//! The scenario catalogue: every scenario declares, in one place (its
//! [`ScenarioDefinition`] implementation), its name, robot, controllers, parameter table,
//! primary time series (what `armctl scenario sweep` compares across runs) and metrics, and
//! runs from a [`ParamSet`] to a [`ScenarioReport`] (metrics, primary series, figures,
//! summary lines). The CLI (`armctl scenario list/show/run/sweep`) knows nothing else about
//! a scenario.
//!
//! To add a scenario: implement [`ScenarioDefinition`] in its own file under
//! `core/src/scenario/` and add one line to [`SCENARIOS`].

use super::figure::Figure;
use super::params::{ParamError, ParamSet, ParamTable};
use super::runner::RunConfig;
use super::ScenarioError;
use serde::Serialize;

/// The time series a scenario's runs are compared by.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SeriesSpec {
    /// Short name (used in file names: `<key>.png`).
    pub key: &'static str,
    /// Axis label.
    pub label: &'static str,
    pub unit: &'static str,
}

/// One key of a scenario's metrics JSON.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MetricSpec {
    pub key: &'static str,
    /// SI unit ("" for counts, flags and text).
    pub unit: &'static str,
    pub doc: &'static str,
}

/// What `armctl scenario list/show` prints about a scenario.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ScenarioInfo {
    pub name: &'static str,
    pub description: &'static str,
    /// Registry name of the robot (`armd_core::model::robot_by_name`).
    pub robot: &'static str,
    /// Controllers the scenario can run; the first is the default.
    pub controllers: &'static [&'static str],
    pub primary: SeriesSpec,
    pub metrics: &'static [MetricSpec],
}

/// A run's metrics: any serialisable record (field order is kept in the JSON text).
pub trait MetricsRecord: std::fmt::Debug + Send + Sync {
    /// The record as JSON text, pretty (metrics.json, `--json`) or on one line (sweeps).
    fn to_json_text(&self, pretty: bool) -> Result<String, serde_json::Error>;
    /// The record as a JSON value (for programmatic checks).
    fn to_json_value(&self) -> Result<serde_json::Value, serde_json::Error>;
}

impl<T: Serialize + std::fmt::Debug + Send + Sync> MetricsRecord for T {
    fn to_json_text(&self, pretty: bool) -> Result<String, serde_json::Error> {
        if pretty {
            serde_json::to_string_pretty(self)
        } else {
            serde_json::to_string(self)
        }
    }

    fn to_json_value(&self) -> Result<serde_json::Value, serde_json::Error> {
        serde_json::to_value(self)
    }
}

/// What one run produced.
#[derive(Debug)]
pub struct ScenarioReport {
    pub scenario: &'static str,
    pub controller: String,
    /// The run reached its end (false: aborted or diverged; `armctl` exits 1).
    pub completed: bool,
    pub metrics: Box<dyn MetricsRecord>,
    /// Sample times, s (one per control period).
    pub t: Vec<f64>,
    /// The scenario's primary series ([`ScenarioInfo::primary`]), one value per sample.
    pub primary: Vec<f64>,
    pub figures: Vec<Figure>,
    /// Human-readable summary, one line each (`armctl scenario run` without `--json`).
    pub summary: Vec<String>,
}

/// One run's request.
#[derive(Clone, Copy, Debug)]
pub struct RunRequest<'a> {
    /// One of [`ScenarioInfo::controllers`].
    pub controller: &'a str,
    pub params: &'a ParamSet,
    /// Runner settings (RK4 substeps, divergence limits). Its `duration` override, if set,
    /// wins over the `duration` parameter (tests shorten runs with it).
    pub config: RunConfig,
}

/// A scenario: its declarations and its run.
pub trait ScenarioDefinition: Sync {
    fn info(&self) -> &'static ScenarioInfo;
    /// The parameter table (defaults may come from the model, so it is built on call).
    fn parameters(&self) -> ParamTable;
    fn run(&self, request: &RunRequest) -> Result<ScenarioReport, ScenarioError>;
}

/// Every scenario, in the order `armctl scenario list` shows them. One line each.
pub static SCENARIOS: &[&dyn ScenarioDefinition] = &[
    &super::tan2004::BOUNDARY,
    &super::tan2004::INTERIOR_WRIST,
    &super::sharifi2015::REST,
    &super::sharifi2015::EXERCISE,
    &super::sharifi2015::NOISE,
    &super::soltanpour2009::CIRCLE,
    &super::kazerooni1990::WALL,
    &super::hyriso::CIRCLE,
    &super::hyriso::CIRCLE_DISTURBED,
    &super::hyriso::OBSTACLES,
    &super::hyriso::JOINT_LIMITS,
];

/// The scenario called `name`.
pub fn find_scenario(name: &str) -> Result<&'static dyn ScenarioDefinition, ScenarioError> {
    SCENARIOS
        .iter()
        .copied()
        .find(|s| s.info().name == name)
        .ok_or_else(|| ScenarioError::Unknown {
            name: name.to_string(),
            known: SCENARIOS
                .iter()
                .map(|s| s.info().name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// Parse `assignments` (`KEY=VALUE`) against `scenario`'s table, naming the scenario in
/// errors.
pub fn scenario_params<S: AsRef<str>>(
    scenario: &dyn ScenarioDefinition,
    assignments: &[S],
) -> Result<ParamSet, ScenarioError> {
    scenario
        .parameters()
        .apply(assignments)
        .map_err(|error| ScenarioError::Param {
            name: scenario.info().name,
            error,
        })
}

/// Check that `controller` is one of the scenario's (the CLI's message names the option).
pub fn check_controller(info: &ScenarioInfo, controller: &str) -> Result<(), ScenarioError> {
    if info.controllers.contains(&controller) {
        Ok(())
    } else {
        Err(ScenarioError::Controller {
            controller: controller.to_string(),
            known: info.controllers.join(", "),
        })
    }
}

/// `scenario show --json`.
pub fn describe(scenario: &dyn ScenarioDefinition) -> serde_json::Value {
    let info = scenario.info();
    serde_json::json!({
        "name": info.name,
        "description": info.description,
        "robot": info.robot,
        "controllers": info.controllers,
        "default_controller": info.controllers.first(),
        "parameters": scenario.parameters().to_json(),
        "primary_series": info.primary,
        "metrics": info.metrics,
    })
}

/// Read a parameter inside a scenario's run, naming the scenario in the error.
pub(crate) fn param<T>(
    name: &'static str,
    value: Result<T, ParamError>,
) -> Result<T, ScenarioError> {
    value.map_err(|error| ScenarioError::Param { name, error })
}
