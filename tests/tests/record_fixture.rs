//! A recording made by an older build still decodes and re-runs bit-exactly.
//!
//! `tests/fixtures/replay-fast.mcap` was recorded by the release binaries of commit 415a691
//! (before the architecture refactor of issue 10) with `scripts/make-replay-fixture.py`: a
//! fast-mode PUMA 560 run of 551 cycles on `hold`, a joint-space trajectory (the daemon switched
//! to `joint` for it and back), a switch to `hybrid` and a task-space trajectory under it. It is
//! never re-made: it stands for every recording users already have.

use std::path::PathBuf;
use std::process::Command;

use armd_tests::bin;

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/replay-fast.mcap")
}

fn replay(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(bin("armctl"))
        .arg("replay")
        .arg(fixture())
        .args(args)
        .output()
        .expect("running armctl replay");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_pre_refactor_fixture_verifies_bit_exactly() {
    let (code, out, err) = replay(&["--verify"]);
    assert_eq!(code, 0, "{out}{err}");
    assert_eq!(
        out.trim(),
        "verify: OK, 551 cycles re-run bit-exact (0 stale-state cycles not stepped)",
        "{err}"
    );
    let (code, out, err) = replay(&["--verify", "--json"]);
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert_eq!(v["ok"], true, "{v}");
    assert_eq!(v["checked_cycles"], 551, "{v}");
    assert_eq!(v["first_cycle"], 0, "{v}");
    assert_eq!(v["timing_mode"], "fast", "{v}");
    assert_eq!(v["warnings"], serde_json::json!([]), "{v}");
}

#[test]
fn the_pre_refactor_fixture_summarises_as_recorded() {
    let (code, out, err) = replay(&["--summary", "--json"]);
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert_eq!(v["robot"], "puma560", "{v}");
    assert_eq!(v["cycles"], 551, "{v}");
    assert_eq!(v["drops"]["missing_cycles"], 0, "{v}");
    let switches: Vec<(u64, String, String)> = v["switches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["cycle"].as_u64().unwrap(),
                s["from"].as_str().unwrap().to_owned(),
                s["to"].as_str().unwrap().to_owned(),
            )
        })
        .collect();
    let expected = [
        (26, "hold", "joint"),
        (227, "joint", "hold"),
        (236, "hold", "hybrid"),
    ];
    assert_eq!(
        switches,
        expected.map(|(c, a, b)| (c, a.to_owned(), b.to_owned())),
        "{v}"
    );
    assert_eq!(v["trajectories"]["accepted"], 2, "{v}");
    assert_eq!(v["trajectories"]["finished"], 2, "{v}");
    assert_eq!(v["trajectories"]["aborted"], 0, "{v}");
}
