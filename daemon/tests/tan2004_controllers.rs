//! The daemon's controller table offers the Tan, Xi & Wang (2004) controllers, configured
//! from `[controllers.hybrid]`, and rejects a bad section by name.

use armd_core::control::registry::build_table;
use armd_daemon::config::DaemonConfig;

#[test]
fn table_has_hybrid_task_and_dls_after_hold_and_joint() {
    let cfg = DaemonConfig::from_toml("").unwrap();
    let table = build_table::<6>(&cfg.controllers, &cfg.robot).unwrap();
    let names: Vec<&str> = table.names().collect();
    assert_eq!(
        names,
        ["hold", "joint", "hybrid", "task", "dls", "sharifi2015"]
    );
}

#[test]
fn hybrid_section_overrides_the_papers_values_and_is_validated() {
    let cfg = DaemonConfig::from_toml("[controllers.hybrid]\nmu = [0.05, 0.05, 0.02]\n").unwrap();
    assert!(build_table::<6>(&cfg.controllers, &cfg.robot).is_ok());

    let cfg = DaemonConfig::from_toml("[controllers.hybrid]\nmu = [0.05, 0.05]\n").unwrap();
    let err = build_table::<6>(&cfg.controllers, &cfg.robot)
        .err()
        .expect("short array rejected")
        .to_string();
    assert!(err.starts_with("[controllers.hybrid]:"), "{err}");

    let cfg = DaemonConfig::from_toml("[controllers.hybrid]\ndelta = [0.04, 0.2, 0.04]\n").unwrap();
    let err = build_table::<6>(&cfg.controllers, &cfg.robot)
        .err()
        .expect("bad thresholds rejected")
        .to_string();
    assert_eq!(
        err,
        "[controllers.hybrid]: tan2004 thresholds for condition 1: need 0 < mu (0.08) < mu + delta (0.28) <= eps (0.15)"
    );

    let cfg = DaemonConfig::from_toml("[controllers.hybrid]\nepsilon = 1\n").unwrap();
    let err = build_table::<6>(&cfg.controllers, &cfg.robot)
        .err()
        .expect("unknown key rejected")
        .to_string();
    assert!(err.contains("epsilon"), "{err}");
}
