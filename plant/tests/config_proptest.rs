//! No plant configuration panics or aborts (issue 9, section 7): random values (NaN,
//! infinities, negative, huge, tiny, wrong types, wrong lengths) for every numeric key of
//! `armd-plant`'s configuration go through parsing and [`PlantConfig::validate`]; the outcome
//! is an error or Ok, never a panic, and an accepted configuration builds the simulated plant.

use armd_core::model::robot_by_name;
use armd_plant::{BuildPlant, PlantConfig};
use proptest::prelude::*;

/// `(section, key, array)`; section "" = top level.
const KEYS: &[(&str, &str, bool)] = &[
    ("", "period", false),
    ("", "substep", false),
    ("", "brake_after", false),
    ("", "fast_brake_after", false),
    ("", "brake_damping", true),
    ("", "q0", true),
    ("environment", "wrench", true),
    ("environment", "wrench_profile", true),
    ("environment.wall", "point", true),
    ("environment.wall", "normal", true),
    ("environment.wall", "stiffness", false),
    ("environment.wall", "damping", false),
    ("faults", "noise_q", false),
    ("faults", "noise_qd", false),
    ("faults", "noise_seed", false),
    ("faults", "noise_force", false),
    ("faults", "noise_moment", false),
    ("faults", "delay", false),
    ("faults", "drop_every", false),
    ("faults", "stop_publishing_after", false),
    ("faults", "exit_after", false),
];

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(vec![
            "nan",
            "inf",
            "-inf",
            "0",
            "-0.0",
            "1",
            "-1",
            "1e308",
            "-1e308",
            "5e-324",
            "1e-300",
            "0.5",
            "0.001",
            "0.00025",
            "0.02",
            "5",
            "200",
            "9223372036854775807",
            "-9223372036854775808",
            "18446744073709551615",
        ])
        .prop_map(str::to_owned),
        any::<f64>().prop_map(|v| {
            if v.is_nan() {
                "nan".to_owned()
            } else if v.is_infinite() {
                if v > 0.0 { "inf" } else { "-inf" }.to_owned()
            } else {
                format!("{v:e}")
            }
        }),
        any::<i64>().prop_map(|v| v.to_string()),
        prop::sample::select(vec!["\"text\"", "true", "{ a = 1 }"]).prop_map(str::to_owned),
    ]
}

fn array_of(inner: BoxedStrategy<String>) -> BoxedStrategy<String> {
    prop::collection::vec(inner, 0..=8)
        .prop_map(|v| format!("[{}]", v.join(", ")))
        .boxed()
}

fn value(key: &str, array: bool) -> BoxedStrategy<String> {
    if key == "wrench_profile" {
        // Rows of seven numbers (sometimes not).
        return array_of(array_of(scalar().boxed()));
    }
    if array {
        prop_oneof![4 => array_of(scalar().boxed()), 1 => scalar()].boxed()
    } else {
        prop_oneof![6 => scalar(), 1 => array_of(scalar().boxed())].boxed()
    }
}

fn config_text() -> impl Strategy<Value = String> {
    let entry = prop::sample::select(KEYS).prop_flat_map(|(section, key, array)| {
        value(key, array).prop_map(move |v| (section, key, v))
    });
    (
        prop::collection::vec(entry, 1..=4),
        prop::sample::select(vec!["puma560", "elbow2", "ddarm", "hyriso", "nope"]),
    )
        .prop_map(|(entries, robot)| {
            let mut top = format!("robot = \"{robot}\"\n");
            let mut sections = std::collections::BTreeMap::<&str, String>::new();
            let mut seen = std::collections::BTreeSet::new();
            for (section, key, v) in entries {
                if !seen.insert((section, key)) {
                    continue;
                }
                let line = format!("{key} = {v}\n");
                if section.is_empty() {
                    top.push_str(&line);
                } else {
                    sections.entry(section).or_default().push_str(&line);
                }
            }
            // A wall needs its point and normal.
            if let Some(w) = sections.get_mut("environment.wall") {
                if !w.contains("point =") {
                    w.push_str("point = [0.5, 0, 0]\n");
                }
                if !w.contains("normal =") {
                    w.push_str("normal = [-1, 0, 0]\n");
                }
            }
            for (s, body) in sections {
                top.push_str(&format!("[{s}]\n{body}"));
            }
            top
        })
}

fn build(cfg: &PlantConfig) {
    assert!(cfg.substeps() >= 1 && cfg.substeps() <= 100);
    assert!(cfg.brake_after_periods() >= 1);
    robot_by_name(&cfg.robot)
        .expect("validated robot")
        .into_visit(BuildPlant { cfg })
        .expect("validated q0");
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 4000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn no_plant_configuration_panics(text in config_text()) {
        if let Ok(cfg) = PlantConfig::from_toml(&text) {
            if cfg.validate().is_ok() {
                build(&cfg);
            }
        }
    }
}

#[test]
fn the_generator_reaches_accepted_and_refused_configurations() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut ok, mut refused, mut unparsed) = (0, 0, 0);
    for _ in 0..2000 {
        let text = config_text().new_tree(&mut runner).unwrap().current();
        match PlantConfig::from_toml(&text) {
            Err(_) => unparsed += 1,
            Ok(cfg) => match cfg.validate() {
                Ok(()) => ok += 1,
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
