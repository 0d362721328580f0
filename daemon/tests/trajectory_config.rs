//! `[trajectory]` and `[executor]` settings are range-checked when the daemon starts (issue 9
//! §1/§7): a NaN `path_tolerance` used to switch the path check off, `max_points = 0` and
//! `start_tolerance = -1` were accepted. The daemon now refuses them before any thread runs,
//! with the key, the value and the range.

use std::sync::Arc;

use armd_core::model::{puma560, RobotModel};
use armd_daemon::config::trajectory::{trajectory_configs, TrajectoryConfigError};
use armd_daemon::daemon::{run_robot, RunOptions};
use armd_daemon::{DaemonArgs, DaemonConfig};
use clap::Parser;

const PERIOD: f64 = 1e-3;

fn configs(toml: &str) -> Result<(), TrajectoryConfigError> {
    let cfg = DaemonConfig::from_toml(toml).expect("parses as TOML");
    trajectory_configs(&cfg.extra, cfg.cycle.period).map(|_| ())
}

#[test]
fn the_embedded_defaults_pass() {
    let cfg = DaemonConfig::from_toml(armd_daemon::config::DEFAULT_CONFIG_TOML).unwrap();
    let (v, e) = trajectory_configs(&cfg.extra, cfg.cycle.period).unwrap();
    assert_eq!(v.min_segment_duration, PERIOD);
    assert_eq!(e.path_tolerance, 0.35);
}

#[test]
fn regression_nan_path_tolerance_is_refused_at_start() {
    let e = configs("[executor]\npath_tolerance = nan\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "config: executor.path_tolerance: must be in (0, 1] rad, got NaN"
    );
    assert!(matches!(e, TrajectoryConfigError::OutOfRange(_)));
}

#[test]
fn regression_max_points_zero_and_negative_start_tolerance_are_refused() {
    assert_eq!(
        configs("[trajectory]\nmax_points = 0\n")
            .unwrap_err()
            .to_string(),
        "config: trajectory.max_points: must be in [1, 10000000], got 0"
    );
    assert_eq!(
        configs("[trajectory]\nstart_tolerance = -1.0\n")
            .unwrap_err()
            .to_string(),
        "config: trajectory.start_tolerance: must be in [0, 0.1] rad, got -1"
    );
}

#[test]
fn a_minimum_segment_below_the_loop_period_is_refused() {
    // 2 ms loop: the default minimum (1 ms) is below one cycle.
    let e = configs("[loop]\nperiod = 0.002\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "config: trajectory.min_segment_duration: must be in [0.002, 1] s (from loop.period), got 0.001"
    );
    configs("[loop]\nperiod = 0.002\n[trajectory]\nmin_segment_duration = 0.002\n").unwrap();
}

#[test]
fn unknown_keys_and_wrong_types_are_refused_with_the_section() {
    let e = configs("[executor]\npath_tolerence = 0.3\n").unwrap_err();
    assert!(
        e.to_string().starts_with("config [executor]: ")
            && e.to_string().contains("path_tolerence"),
        "{e}"
    );
    let e = configs("[trajectory]\nmax_points = \"many\"\n").unwrap_err();
    assert!(e.to_string().starts_with("config [trajectory]: "), "{e}");
}

#[test]
fn the_daemon_refuses_before_starting_anything() {
    let mut cfg = DaemonConfig::from_toml("[executor]\npath_tolerance = nan\n").unwrap();
    cfg.instance = format!("trajcfg-{}", std::process::id());
    let args = DaemonArgs::parse_from(["armd"]);
    let model: Arc<dyn RobotModel<6>> = Arc::new(puma560());
    // No plant runs: had the daemon got as far as its loop, this would wait for one.
    let e = run_robot::<6>(model, &cfg, false, &args, RunOptions::default()).unwrap_err();
    assert_eq!(
        format!("{e:#}"),
        "config: executor.path_tolerance: must be in (0, 1] rad, got NaN"
    );
}
