//! No configuration panics or aborts (issue 9, section 7): random values (NaN, infinities,
//! negative, huge, tiny, wrong types, wrong lengths) for every numeric key of the daemon's
//! configuration (and the sections it checks for other components) go through parsing and
//! [`DaemonConfig::check`]; the outcome must be an error or Ok, never a panic. A
//! configuration that passes must also be one that start-up can turn into durations, rings
//! and periods without overflow.

use std::time::Duration;

use armd_daemon::config::{range, DaemonConfig};
use armd_daemon::recorder::RecordingConfig;
use proptest::prelude::*;

/// `(section, key, per-joint or fixed-length array)`; section "" = top level.
const KEYS: &[(&str, &str, bool)] = &[
    ("loop", "period", false),
    ("loop", "plant_lost_after", false),
    ("loop", "fast_sample_timeout", false),
    ("loop", "recorder_ring", false),
    ("loop", "command_ring", false),
    ("rt", "cpu", false),
    ("rt", "priority", false),
    ("rt", "housekeeping_cpu", false),
    ("guard", "tau_max", true),
    ("guard", "tau_rate_max", true),
    ("guard", "wrench_stop_damping", true),
    ("guard.wrench_max", "force", false),
    ("guard.wrench_max", "moment", false),
    ("status", "rate", false),
    ("status", "watchdog_fraction", false),
    ("controllers.hold", "kp", true),
    ("controllers.hold", "kd", true),
    ("controllers.joint", "kp", true),
    ("controllers.joint", "kv", true),
    ("controllers.hybrid", "eps", true),
    ("controllers.hybrid", "mu", true),
    ("controllers.hybrid", "delta", true),
    ("controllers.hybrid", "lambda_max", true),
    ("controllers.hybrid", "gamma_min", true),
    ("controllers.hybrid", "sigma_min", false),
    ("controllers.hybrid", "w1", false),
    ("controllers.hybrid", "kp_x", true),
    ("controllers.hybrid", "kv_q", true),
    ("controllers.hybrid", "period", false),
    ("controllers.hybrid", "replan_velocity_fraction", false),
    ("controllers.hybrid", "ik_iterations", false),
    ("controllers.hybrid", "ik_tolerance", false),
    ("controllers.hybrid", "return_blend_time", false),
    ("recording", "chunk_interval_ms", false),
    ("recording", "chunk_bytes", false),
    ("recording", "zstd_level", false),
    ("recording", "rotate_bytes", false),
    ("recording", "rotate_seconds", false),
    ("recording", "status_interval_ms", false),
    ("recording", "poll_interval_ms", false),
    ("recording", "tf_rate_hz", false),
    ("trajectory", "max_points", false),
    ("trajectory", "start_tolerance", false),
    ("trajectory", "start_tolerance_m", false),
    ("trajectory", "approach_min_duration", false),
    ("trajectory", "approach_limit_fraction", false),
    ("trajectory", "quaternion_tolerance", false),
    ("trajectory.ik", "max_iterations", false),
    ("trajectory.ik", "damping", false),
    ("executor", "path_tolerance", false),
    ("executor", "goal_tolerance", false),
    ("executor", "goal_time", false),
    ("executor", "blend_time", false),
    ("executor", "min_ramp_time", false),
    ("executor", "stop_limit_fraction", false),
];

/// A TOML scalar: special floats, extremes, random numbers, or another type altogether.
fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "nan",
            "-nan",
            "inf",
            "-inf",
            "0",
            "-0.0",
            "1",
            "-1",
            "1e308",
            "-1e308",
            "1.7976931348623157e308",
            "5e-324",
            "1e-300",
            "0.5",
            "2",
            "5",
            "9223372036854775807",
            "-9223372036854775808",
            "4294967295",
            "4294967296",
            "65536",
            "65537",
            "1000",
            "1001",
            "0.0001",
            "0.1",
            "10",
        ])
        .prop_map(str::to_owned),
        any::<f64>().prop_map(|v| {
            // TOML floats: nan/inf spelled as words, the rest in exponent form.
            if v.is_nan() {
                "nan".to_owned()
            } else if v.is_infinite() {
                if v > 0.0 { "inf" } else { "-inf" }.to_owned()
            } else {
                format!("{v:e}")
            }
        }),
        any::<i64>().prop_map(|v| v.to_string()),
        (-5i64..5000).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "\"text\"",
            "true",
            "{ a = 1 }",
            "1979-05-27T07:32:00Z"
        ])
        .prop_map(str::to_owned),
    ]
}

/// A value for a key: a scalar, or (always for array keys, sometimes for the others) an
/// array of 0..=8 scalars.
fn value(array: bool) -> BoxedStrategy<String> {
    let arr = prop::collection::vec(scalar(), 0..=8).prop_map(|v| format!("[{}]", v.join(", ")));
    if array {
        prop_oneof![4 => arr, 1 => scalar()].boxed()
    } else {
        prop_oneof![6 => scalar(), 1 => arr].boxed()
    }
}

/// One to four random keys with random values, a random robot and mode.
fn config_text() -> impl Strategy<Value = String> {
    let entry = prop::sample::select(KEYS)
        .prop_flat_map(|(section, key, array)| value(array).prop_map(move |v| (section, key, v)));
    (
        prop::collection::vec(entry, 1..=4),
        prop::sample::select(vec!["puma560", "elbow2", "ddarm", "hyriso", "nope"]),
        prop::sample::select(vec!["realtime", "fast"]),
        prop::sample::select(vec!["hold", "joint", "hybrid", "x"]),
    )
        .prop_map(|(entries, robot, mode, controller)| {
            let mut text =
                format!("robot = \"{robot}\"\nmode = \"{mode}\"\ncontroller = \"{controller}\"\n");
            let mut seen = std::collections::BTreeSet::new();
            for (section, key, v) in entries {
                // A repeated table or key is a TOML error of its own; keep one of each.
                if seen.insert((section, key)) {
                    text.push_str(&format!("[{section}]\n{key} = {v}\n"));
                }
            }
            text
        })
}

/// What start-up computes from an accepted configuration, done here: none of it may panic
/// or overflow.
fn derived_values_are_representable(cfg: &DaemonConfig) {
    let c = &cfg.cycle;
    Duration::try_from_secs_f64(c.fast_sample_timeout).expect("fast_sample_timeout");
    assert!(c.recorder_ring <= range::RECORDER_RING.1 && c.command_ring <= range::COMMAND_RING.1);
    let period_ns = (c.period * 1e9).round();
    assert!((1e5..=1e8).contains(&period_ns), "{period_ns}");
    assert!((1e9 / cfg.status.rate) >= 1e6);
    assert!(c.plant_lost_after as f64 * c.period <= range::PLANT_LOST_MAX_S + 1e-12);
    let rec = RecordingConfig::from_section(cfg.extra.get("recording")).expect("checked");
    rec.rotate_seconds
        .checked_mul(1_000_000_000)
        .expect("rotate_seconds");
    rec.status_interval_ms
        .checked_mul(1_000_000)
        .expect("status_interval_ms");
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 4000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn no_configuration_panics(text in config_text()) {
        if let Ok(mut cfg) = DaemonConfig::from_toml(&text) {
            cfg.resolve_robot_defaults();
            if cfg.check().is_ok() {
                derived_values_are_representable(&cfg);
            }
        }
    }
}

#[test]
fn the_generator_reaches_accepted_and_refused_configurations() {
    // The property above is only worth something if both outcomes occur.
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut ok, mut refused, mut unparsed) = (0, 0, 0);
    for _ in 0..2000 {
        let text = config_text().new_tree(&mut runner).unwrap().current();
        match DaemonConfig::from_toml(&text) {
            Err(_) => unparsed += 1,
            Ok(cfg) => match cfg.check() {
                Ok(_) => ok += 1,
                Err(_) => refused += 1,
            },
        }
    }
    println!("accepted {ok}, refused {refused}, unparsed {unparsed} of 2000");
    assert!(
        ok > 20 && refused > 200 && unparsed > 20,
        "{ok} {refused} {unparsed}"
    );
}
