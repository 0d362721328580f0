//! The daemon against a plant that does not follow its clock: a free-running plant (own 1 kHz
//! clock, late / duplicate / missing samples as the two clocks drift), and a stepped plant
//! dropping every second sample.

use std::time::Duration;

use armd_tests::{f64s, faults, spawn_daemon, spawn_plant, unique_instance, wait_status};

const GUARD: Duration = Duration::from_secs(20);
const Q0: [f64; 6] = [
    0.0,
    std::f64::consts::FRAC_PI_4,
    -std::f64::consts::PI,
    0.0,
    std::f64::consts::FRAC_PI_4,
    0.0,
];

fn max_error(q: &[f64]) -> f64 {
    q.iter()
        .zip(Q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn holds_against_a_free_running_plant() {
    let instance = unique_instance("freerun");
    let _plant = spawn_plant(&instance, &["--mode", "freerun"]);
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    let s = wait_status(&instance, GUARD, |s| {
        s["state"] == "running" && s["cycles"].as_u64().unwrap_or(0) > 2000
    })
    .expect("never ran 2000 cycles");
    println!("freerun: {}", s["timing"]);
    assert!(daemon.alive());
    assert!(faults(&s).iter().all(|f| f != "plant_lost"), "{s}");
    let e = max_error(&f64s(&s["q"]));
    assert!(e < 1e-3, "drifted {e:.3e} rad from the start pose");
}

#[test]
fn rides_through_dropped_samples_without_plant_lost() {
    let instance = unique_instance("drop");
    let dir = std::env::temp_dir().join("armd-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join(format!("{instance}.plant.toml"));
    std::fs::write(&cfg, "[faults]\ndrop_every = 2\n").unwrap();
    let _plant = spawn_plant(&instance, &["--config", cfg.to_str().unwrap()]);
    let _daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    let s = wait_status(&instance, GUARD, |s| {
        s["state"] == "running" && s["cycles"].as_u64().unwrap_or(0) > 1000
    })
    .expect("never ran 1000 cycles");
    let missing = s["timing"]["missing_samples"].as_u64().unwrap();
    println!(
        "drop_every = 2: {missing} missing samples in {} cycles",
        s["cycles"]
    );
    assert!(missing > 100, "dropped samples not counted as missing: {s}");
    assert!(faults(&s).is_empty(), "{s}");
    assert!(max_error(&f64s(&s["q"])) < 1e-3);
}
