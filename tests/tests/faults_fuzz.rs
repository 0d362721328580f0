//! Fuzzing the control service with raw payloads (issue 17 §4): random request kinds, protocol
//! versions, spaces, joint counts, flag bytes, names, point counts (empty and one-point
//! slices included) and point values (NaN, ±inf, huge, non-increasing times), written
//! straight into the request's shared memory by a proptest-driven client, one after the other
//! against one daemon.
//!
//! The oracle is what any executable request must be, whatever the validator's details: a
//! request the daemon *accepts* must speak this protocol, be of a known kind, and — for a
//! trajectory — be in joint space with the robot's joint count (the generator never makes a
//! valid task-space pose), have at least one point (one is a valid trajectory: docs/protocol.md), strictly increasing finite times and
//! finite values everywhere the header says there are values. Then the daemon must still be
//! alive, never have panicked, report finite joint states and torques within the robot's limits,
//! and accept and run a clean trajectory to the end.
//!
//! Duration: `ARMD_FUZZ_SECONDS` (default 60: the figure CI runs; `scripts/faults.sh` runs it
//! longer). The seed is printed, and `ARMD_FUZZ_SEED` replays a run.

mod protocol_rig;

use std::time::{Duration, Instant};

use armctl::client::{ArmClient, Reply, RequestError};
use armd_core::model::RobotModel;
use armd_core::wire::{ControlPoint, ControlRequestHeader, RequestKind, PROTOCOL_VERSION};
use armd_core::MAX_DOF;
use armd_tests::{f64s, figure, status};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use protocol_rig::Rig;

/// One generated request: the header and its points.
#[derive(Clone, Debug)]
struct RawRequest {
    header: ControlRequestHeader,
    points: Vec<ControlPoint>,
}

/// A value a point field takes: mostly near the arm's pose, sometimes pathological.
fn field(base: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => (-0.05f64..0.05).prop_map(move |d| base + d),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MIN_POSITIVE), Just(-0.0)],
        1 => any::<f64>(),
    ]
}

/// Point times: mostly increasing from 0 in 50-500 ms steps; sometimes repeated, decreasing,
/// negative or not finite.
fn times(len: usize) -> impl Strategy<Value = Vec<f64>> {
    let increasing = proptest::collection::vec(0.05f64..0.5, len).prop_map(|steps| {
        let mut t = 0.0;
        steps
            .into_iter()
            .map(|s| {
                let now = t;
                t += s;
                now
            })
            .collect::<Vec<_>>()
    });
    prop_oneof![
        6 => increasing.boxed(),
        1 => proptest::collection::vec(field(0.0), len).boxed(),
        1 => Just(vec![0.0; len]).boxed(),
    ]
}

fn request(q: Vec<f64>) -> impl Strategy<Value = RawRequest> {
    // Kinds: every known one but StartRecording (a random directory name would have the
    // daemon create directories anywhere root may) and StopRecording, plus unknown values.
    let kind = prop_oneof![
        10 => Just(RequestKind::SubmitTrajectory as u32),
        1 => Just(RequestKind::Cancel as u32),
        1 => Just(RequestKind::Hold as u32),
        1 => Just(RequestKind::Resume as u32),
        1 => Just(RequestKind::SwitchController as u32),
        1 => Just(RequestKind::GetConfig as u32),
        1 => prop_oneof![Just(0u32), 9u32..1000, Just(u32::MAX)],
    ];
    let protocol = prop_oneof![
        12 => Just(PROTOCOL_VERSION),
        1 => any::<u32>(),
    ];
    let space = prop_oneof![8 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8), 1 => any::<u8>()];
    let dof = prop_oneof![8 => Just(6u32), 2 => 0u32..=(MAX_DOF as u32 + 2), 1 => any::<u32>()];
    let flag = prop_oneof![6 => Just(0u8), 3 => Just(1u8), 1 => any::<u8>()];
    let name = prop_oneof![
        4 => Just(String::new()),
        2 => prop_oneof![Just("joint".to_string()), Just("hold".to_string()), Just("hybrid".to_string())],
        1 => "[a-z_-]{1,40}",
        1 => proptest::collection::vec(any::<u8>(), 0..248).prop_map(|b| String::from_utf8_lossy(&b).into_owned()),
    ];
    let len = prop_oneof![1 => Just(0usize), 1 => Just(1usize), 8 => 2usize..12, 1 => 12usize..200];
    (
        kind,
        protocol,
        space,
        dof,
        flag.clone(),
        flag.clone(),
        flag,
        name,
        len,
    )
        .prop_flat_map(
            move |(kind, protocol, space, dof, has_first, has_second, reach, name, len)| {
                let q = q.clone();
                let point_values = proptest::collection::vec(
                    (
                        proptest::array::uniform::<_, { MAX_DOF }>(field(0.0)),
                        proptest::array::uniform::<_, { MAX_DOF }>(field(0.0)),
                        proptest::array::uniform::<_, { MAX_DOF }>(field(0.0)),
                    ),
                    len,
                );
                (times(len), point_values).prop_map(move |(t, values)| {
                    let mut header = ControlRequestHeader {
                        protocol,
                        kind,
                        dof,
                        space,
                        has_first,
                        has_second,
                        reach,
                        ..Default::default()
                    };
                    let bytes = name.as_bytes();
                    let n = bytes.len().min(header.name.len());
                    header.name[..n].copy_from_slice(&bytes[..n]);
                    let points = t
                        .iter()
                        .zip(values)
                        .map(|(&t, (d, first, second))| {
                            let mut values = [0.0; MAX_DOF];
                            for (j, v) in values.iter_mut().enumerate() {
                                // Positions: the arm's pose plus the generated offset (which may be
                                // NaN or huge); velocities and accelerations as generated.
                                *v = q.get(j).copied().unwrap_or(0.0) + d[j];
                            }
                            ControlPoint {
                                t,
                                values,
                                first,
                                second,
                            }
                        })
                        .collect();
                    RawRequest { header, points }
                })
            },
        )
}

/// Why an accepted request could not have been executable (None: it could have been).
fn accepted_but_invalid(r: &RawRequest, dof: usize) -> Option<String> {
    let h = &r.header;
    if h.protocol != PROTOCOL_VERSION {
        return Some(format!("protocol {} accepted", h.protocol));
    }
    let Some(kind) = RequestKind::from_u32(h.kind) else {
        return Some(format!("unknown kind {} accepted", h.kind));
    };
    if kind != RequestKind::SubmitTrajectory {
        return None;
    }
    if h.space != 0 || h.dof as usize != dof {
        return Some(format!(
            "space {} with {} joints accepted for a {dof}-joint arm",
            h.space, h.dof
        ));
    }
    if r.points.is_empty() {
        return Some("a trajectory without points accepted".into());
    }
    for (i, p) in r.points.iter().enumerate() {
        if !p.t.is_finite() || (i > 0 && p.t <= r.points[i - 1].t) {
            return Some(format!("point {i}: time {} accepted", p.t));
        }
        let mut used: Vec<f64> = p.values[..dof].to_vec();
        if h.has_first != 0 {
            used.extend_from_slice(&p.first[..dof]);
        }
        if h.has_second != 0 {
            used.extend_from_slice(&p.second[..dof]);
        }
        if let Some(v) = used.iter().find(|v| !v.is_finite()) {
            return Some(format!("point {i}: value {v} accepted"));
        }
    }
    None
}

#[test]
fn raw_control_payloads_never_reach_the_executor_invalid_nor_stop_the_daemon() {
    let seconds: f64 = std::env::var("ARMD_FUZZ_SECONDS")
        .ok()
        .map(|s| s.parse().expect("ARMD_FUZZ_SECONDS: a number of seconds"))
        .unwrap_or(60.0);
    let seed: u64 = std::env::var("ARMD_FUZZ_SEED")
        .ok()
        .map(|s| s.parse().expect("ARMD_FUZZ_SEED: an integer"))
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos() as u64
        });
    println!("fuzz seed {seed} (ARMD_FUZZ_SEED={seed} replays it), {seconds} s");

    let mut rig = Rig::start("fuzz");
    let q = rig.q();
    let dof = q.len();
    let mut client = ArmClient::connect(&rig.instance).expect("connect");
    client.set_timeout(Duration::from_secs(10));

    let mut seed_bytes = [0u8; 32];
    seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes),
    );
    let strategy = request(q.clone());
    let (mut sent, mut accepted, mut rejected, mut no_answer) = (0u64, 0u64, 0u64, 0u64);
    let mut codes = std::collections::BTreeMap::<u16, u64>::new();
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < seconds {
        let r = strategy
            .new_tree(&mut runner)
            .expect("generating a request")
            .current();
        let reply = client.submit_encoded(r.header, r.points.len(), |i| r.points[i]);
        sent += 1;
        match reply {
            Ok(Reply::Accepted { .. }) => {
                accepted += 1;
                if let Some(why) = accepted_but_invalid(&r, dof) {
                    panic!("request {sent} reached the executor although invalid: {why}\n{r:?}");
                }
            }
            Ok(Reply::Rejected { code, message, .. }) => {
                rejected += 1;
                *codes.entry(code).or_default() += 1;
                assert!(!message.is_empty(), "a rejection without a message: {r:?}");
            }
            // An answer the client can act on: the daemon did not answer in time (counted, and
            // the daemon must still be there afterwards).
            Err(RequestError::NoAnswer { .. }) => no_answer += 1,
            Err(e) => panic!("request {sent}: {e}\n{r:?}"),
        }
        assert!(
            rig.daemon.alive(),
            "armd died at request {sent}: {r:?}\n{}",
            rig.daemon.stderr_text()
        );
        // The status (an armctl process) now and then: the loop still runs.
        if sent % 200 == 0 {
            rig.assert_alive();
        }
    }
    figure(
        "fuzz",
        &format!(
            "{sent} raw requests in {:.0} s: {accepted} accepted (all executable), {rejected} rejected ({} distinct codes), {no_answer} unanswered within 10 s",
            start.elapsed().as_secs_f64(),
            codes.len()
        ),
    );
    println!("reject codes: {codes:?}");

    // After the storm: alive, no panic, a sane state, and a clean trajectory runs to the end.
    let log = rig.daemon.stderr_text();
    assert!(!log.contains("panicked"), "armd panicked:\n{log}");
    client.hold().expect("hold after the fuzz run");
    let s = status(&rig.instance).expect("status after the fuzz run");
    assert!(f64s(&s["q"]).iter().all(|v| v.is_finite()), "{s}");
    let limits = armd_core::model::puma560().limits().tau_max;
    for (t, l) in f64s(&s["tau"]).iter().zip(limits.iter()) {
        assert!(t.abs() <= *l, "torque {t} beyond the limit {l}: {s}");
    }
    client.resume().expect("resume after the fuzz run");
    let q = rig.q();
    let clean = rig.sweep("clean.csv", &q, 0.05, 1.0, 11);
    let (code, out) = rig.json(&["send", &clean, "--wait", "--json"]);
    assert_eq!(code, 0, "a clean trajectory after the fuzz run: {out:?}");
    rig.assert_alive();
    assert!(
        no_answer < sent,
        "the daemon answered none of {sent} requests"
    );
}
