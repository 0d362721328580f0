//! Fifty clients at once (issue 17 §4), realtime mode: 40 submit a trajectory every 10 ms
//! (each preempting the one before) while 10 storm the safety service with hold, resume and
//! cancel. Every request must get an answer (accepted, or rejected with a code and a message,
//! or `busy`) or a timeout the client can act on; the daemon must not panic, the loop must go
//! on, and a clean trajectory must run to the end afterwards.
//!
//! The loop's deadline misses over the storm are printed next to those of an idle window of
//! the same length on the same daemon just before (a baseline measured in the same run);
//! `scripts/faults.sh` compares them. They are never asserted here (wall-clock timing).

mod protocol_rig;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use armctl::client::{ArmClient, Reply, RequestError};
use armd_core::trajectory::{JointWaypoint, Waypoints};
use armd_tests::{figure, status};
use protocol_rig::Rig;

const SENDERS: usize = 40;
const SAFETY: usize = 10;
const WINDOW: Duration = Duration::from_secs(5);

#[derive(Default, Debug)]
struct Tally {
    accepted: u64,
    rejected: u64,
    busy: u64,
    no_answer: u64,
    slowest_answer: Duration,
    /// Rejections by code: count and one message.
    codes: BTreeMap<u16, (u64, String)>,
}

fn misses(instance: &str) -> u64 {
    status(instance).expect("status")["timing"]["deadline_misses"]
        .as_u64()
        .unwrap()
}

#[test]
fn fifty_clients_preempting_every_10_ms_and_safety_storms_all_get_answers() {
    let mut rig = Rig::start_realtime(
        "storm",
        "[control]\nmax_clients = 48\nmax_nodes = 64\nsafety_max_clients = 16\nsafety_max_nodes = 64\n",
    );
    let q = rig.q();
    let mut goal = q.clone();
    goal[0] += 0.02;
    let trajectory = Waypoints::Joint(vec![
        JointWaypoint::new(0.0, &q),
        JointWaypoint::new(1.0, &goal),
    ]);

    // Baseline: the same daemon, idle, for the same length of time.
    let m0 = misses(&rig.instance);
    std::thread::sleep(WINDOW);
    let m1 = misses(&rig.instance);

    let stop = Arc::new(AtomicBool::new(false));
    let instance = rig.instance.clone();
    let workers: Vec<_> = (0..SENDERS + SAFETY)
        .map(|i| {
            let (stop, instance, trajectory) = (stop.clone(), instance.clone(), trajectory.clone());
            std::thread::spawn(move || {
                let mut tally = Tally::default();
                let mut client = match ArmClient::connect(&instance) {
                    Ok(c) => c,
                    Err(e) => panic!("client {i}: {e}"),
                };
                client.set_timeout(Duration::from_secs(5));
                let mut n = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    let sent = Instant::now();
                    let reply = if i < SENDERS {
                        client.submit(&trajectory)
                    } else {
                        n += 1;
                        match n % 3 {
                            0 => client.hold(),
                            1 => client.resume(),
                            _ => client.cancel(),
                        }
                    };
                    tally.slowest_answer = tally.slowest_answer.max(sent.elapsed());
                    match reply {
                        Ok(Reply::Accepted { .. }) => tally.accepted += 1,
                        Ok(Reply::Rejected { code, message, .. }) => {
                            assert!(
                                !message.is_empty(),
                                "client {i}: a rejection without a message"
                            );
                            if message.contains("is busy") {
                                tally.busy += 1;
                            } else {
                                tally.rejected += 1;
                                tally.codes.entry(code).or_insert((0, message)).0 += 1;
                            }
                        }
                        Err(RequestError::NoAnswer { .. }) => tally.no_answer += 1,
                        Err(RequestError::Connect(e)) if e.to_string().contains("is busy") => {
                            tally.busy += 1
                        }
                        Err(e) => panic!("client {i}: {e}"),
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
                tally
            })
        })
        .collect();
    let m2 = misses(&rig.instance);
    std::thread::sleep(WINDOW);
    let m3 = misses(&rig.instance);
    stop.store(true, Ordering::Relaxed);
    let tallies: Vec<Tally> = workers
        .into_iter()
        .map(|w| w.join().expect("a client thread panicked"))
        .collect();

    let sum = |range: std::ops::Range<usize>| {
        let mut t = Tally::default();
        for x in &tallies[range] {
            t.accepted += x.accepted;
            t.rejected += x.rejected;
            t.busy += x.busy;
            t.no_answer += x.no_answer;
            t.slowest_answer = t.slowest_answer.max(x.slowest_answer);
            for (code, (n, message)) in &x.codes {
                t.codes.entry(*code).or_insert((0, message.clone())).0 += n;
            }
        }
        t
    };
    let (senders, safety) = (sum(0..SENDERS), sum(SENDERS..SENDERS + SAFETY));
    figure(
        "50 clients, preemption every 10 ms, hold/resume/cancel storm",
        &format!(
            "submissions: {} accepted, {} rejected, {} busy, {} unanswered, slowest answer {:.0} ms; safety: {} accepted, {} rejected, {} busy, {} unanswered, slowest {:.0} ms; deadline_misses idle={} storm={} over {} s each",
            senders.accepted,
            senders.rejected,
            senders.busy,
            senders.no_answer,
            senders.slowest_answer.as_secs_f64() * 1e3,
            safety.accepted,
            safety.rejected,
            safety.busy,
            safety.no_answer,
            safety.slowest_answer.as_secs_f64() * 1e3,
            m1 - m0,
            m3 - m2,
            WINDOW.as_secs()
        ),
    );
    println!("submission rejections by code: {:?}", senders.codes);
    assert!(
        senders.accepted > 0,
        "no submission was accepted: {senders:?}"
    );
    assert!(
        safety.accepted > 0,
        "no safety command was accepted: {safety:?}"
    );

    rig.assert_alive();
    let log = rig.daemon.stderr_text();
    assert!(!log.contains("panicked"), "armd panicked:\n{log}");
    // After the storm: hold is answered, and a clean trajectory runs to the end.
    let (code, out) = rig.json(&["hold", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    let (code, out) = rig.json(&["resume", "--json"]);
    assert_eq!(code, 0, "{out:?}");
    let q = rig.q();
    let clean = rig.sweep("clean.csv", &q, 0.02, 1.0, 11);
    let (code, out) = rig.json(&["send", &clean, "--wait", "--json"]);
    assert_eq!(code, 0, "a clean trajectory after the storm: {out:?}");
}
