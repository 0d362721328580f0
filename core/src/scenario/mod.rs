//! Offline scenarios: experiments of the papers reproduced with the plant model and a
//! controller in one process (deterministic, no I/O), with metrics, a per-cycle trace and
//! plots.
//!
//! - `catalog.rs`: the [`ScenarioDefinition`] trait every scenario implements (parameter
//!   table, primary series, metrics, run) and the [`SCENARIOS`] list;
//! - `params.rs`: typed parameters parsed from `KEY=VALUE`; `sweep.rs`: sweeps over them;
//! - `closed_loop.rs`: the generic closed loop (any joint count, any controller);
//! - `figure.rs`: plots as data; `path.rs`: quintic reference paths;
//! - `tan2004.rs`, `definition.rs`, `runner.rs`, `metrics.rs`: the Tan, Xi & Wang (2004)
//!   experiments on the PUMA 560.

mod catalog;
mod closed_loop;
mod definition;
pub mod figure;
pub mod hyriso;
pub mod hyriso_run;
pub mod kazerooni1990;
pub mod kazerooni1990_run;
mod metrics;
pub mod params;
pub mod path;
mod runner;
pub mod sharifi2015;
pub mod sharifi2015_run;
pub mod soltanpour2009;
pub mod soltanpour2009_run;
pub mod sweep;
pub mod tan2004;

pub use catalog::{
    check_controller, describe, find_scenario, scenario_params, MetricSpec, MetricsRecord,
    RunRequest, ScenarioDefinition, ScenarioInfo, ScenarioReport, SeriesSpec, SCENARIOS,
};
pub use closed_loop::{
    guard_torque, run_closed_loop, velocity_divergence, Cycle, LoopEnd, LoopHooks, LoopSettings,
};
pub use definition::{scenario, tool_down, Scenario, ScenarioError, INTERIOR_Q2, SCENARIO_NAMES};
pub use figure::{Figure, FigurePanel, FigureSeries};
pub use metrics::{ScenarioMetrics, TimeInRegion};
pub use params::{ParamError, ParamKind, ParamSet, ParamSpec, ParamTable, ParamValue, Range};
pub use path::{error_norms, quintic, ScenarioPath, Segment, MAX_SEGMENTS};
pub use runner::{
    run_scenario, run_with, summarize, RunConfig, ScenarioController, ScenarioRun, TraceSample,
};
