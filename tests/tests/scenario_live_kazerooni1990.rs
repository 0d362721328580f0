//! Kazerooni 1990 live (issue 15 §6), as processes: `armctl scenario run kazerooni1990-wall
//! --live --fast --set h0=...` starts `armd-plant --robot ddarm` with the scenario's wall and
//! `armd --robot ddarm --controller compliance` (fast mode), sends the commanded path and
//! rebuilds the offline metrics from the recording. Against the offline run of the same
//! setup: H0 = 0.0003 (bound satisfied) is stable with the same steady force and online
//! margin to 1e-6 relative (fast mode integrates the plant as offline; only the executor's
//! quintic Hermite stands between the sent knots and the offline r(t), and it reproduces the
//! quintic path); H0 = 0.0015 (bound violated, accepted with `bound = "warn"`) bounces, as
//! offline (11.4 losses/s), and is judged not stable. The runs are sequential.

use std::process::{Command, Stdio};

use armd_tests::{bin, run_live_scenario, unique_instance};
use serde_json::Value;

fn offline(h0: &str) -> Value {
    let run = Command::new(bin("armctl"))
        .args([
            "scenario",
            "run",
            "kazerooni1990-wall",
            "--json",
            "--set",
            &format!("h0={h0}"),
        ])
        .stdin(Stdio::null())
        .output()
        .expect("running armctl scenario run");
    assert_eq!(run.status.code(), Some(0));
    serde_json::from_slice(&run.stdout).unwrap()
}

fn live(h0: &str) -> Value {
    let instance = unique_instance("k90live");
    let out = std::env::temp_dir()
        .join("armd-tests")
        .join(format!("{instance}-kazerooni1990"));
    run_live_scenario(
        &instance,
        "kazerooni1990-wall",
        &["--fast", "--set", &format!("h0={h0}")],
        &out,
    )
}

fn num(m: &Value, key: &str) -> f64 {
    m[key].as_f64().unwrap_or_else(|| panic!("{key}: {m}"))
}

#[test]
fn the_three_gains_live_reproduce_the_offline_outcomes() {
    for (h0, stable, satisfied) in [("0.0003", true, true), ("0.0015", false, false)] {
        let l = live(h0);
        let o = offline(h0);
        println!(
            "h0 {h0}: live stable {} losses/s {} steady {} N margin {}; offline stable {} losses/s {} steady {} N margin {}",
            l["stable"], l["contact_losses_per_s"], l["steady_force_n"], l["margin_min"],
            o["stable"], o["contact_losses_per_s"], o["steady_force_n"], o["margin_min"]
        );
        assert_eq!(l["completed"], true, "{l}");
        assert_eq!(l["stable"], stable, "{l}");
        assert_eq!(o["stable"], stable, "{o}");
        assert_eq!(l["bound_satisfied"], satisfied, "{l}");
        assert_eq!(l["bound_inf_sigma_min"], o["bound_inf_sigma_min"], "{l}");
        if stable {
            for key in ["steady_force_n", "margin_min", "force_p2p_ratio_last_s"] {
                let (a, b) = (num(&l, key), num(&o, key));
                assert!(
                    (a - b).abs() <= 1e-6 * b.abs(),
                    "{key}: live {a} vs offline {b}"
                );
            }
        } else {
            assert!(num(&l, "contact_losses_per_s") > 5.0, "{l}");
            assert!(num(&o, "contact_losses_per_s") > 5.0, "{o}");
        }
    }
}
