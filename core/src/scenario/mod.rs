//! Offline scenarios: the Tan, Xi & Wang (2004) experiments reproduced on the PUMA 560, run
//! with the plant model and a controller in one process (deterministic, no I/O), with
//! metrics and a per-cycle trace for plots.

mod definition;
mod metrics;
pub mod path;
mod runner;

pub use definition::{scenario, tool_down, Scenario, ScenarioError, INTERIOR_Q2, SCENARIO_NAMES};
pub use metrics::{ScenarioMetrics, TimeInRegion};
pub use path::{error_norms, quintic, ScenarioPath, Segment, MAX_SEGMENTS};
pub use runner::{
    run_scenario, run_with, summarize, RunConfig, ScenarioController, ScenarioRun, TraceSample,
};
