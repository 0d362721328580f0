//! The viewer topics of a recording (issue 18 §2), written by the real recorder thread:
//! `/robot_description` (the URDF) and `/tf_static` once per file on latched channels, `/tf`
//! at `[recording] tf_rate_hz` from the recorded q, whose chain composes to the model's forward
//! kinematics; `armctl replay` reads such files as before.

use armd_core::model::{puma560, robot_urdf, AnyRobot, JVec, RobotModel};
use armd_core::record::cdr::CdrReader;
use armd_core::record::qos::offered_qos_profiles;
use armd_core::record::{CycleRecord, RecordingMetadata};
use armd_daemon::recorder::{CreateNew, Recorder, RecorderSetup, RecordingConfig};
use armd_tests::{armctl_json, fresh_dir, mcap_files};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::collections::BTreeMap;
use std::path::Path;

const EPOCH_UNIX_NS: u64 = 1_766_000_000_123_456_789;

fn metadata() -> RecordingMetadata {
    RecordingMetadata {
        armd_version: "0.1.0".into(),
        git_revision: "test".into(),
        robot: "puma560".into(),
        joint_names: (1..=6).map(|i| format!("joint{i}")).collect(),
        controllers: vec!["hold".into()],
        config_toml: String::new(),
        timing_mode: "fast".into(),
        period_ns: 1_000_000,
        instance: "viewer-test".into(),
        start_unix_ns: 0,
        file_index: 0,
        previous_recorder_error: None,
        controller_diagnostics: Vec::new(),
        loop_epoch_unix_ns: None,
    }
}

fn q_of(c: u64) -> [f64; 6] {
    let t = c as f64 / 1000.0;
    std::array::from_fn(|i| (t + i as f64).sin())
}

fn record(c: u64) -> CycleRecord {
    let mut r = CycleRecord {
        cycle: c,
        t_ns: c * 1_000_000,
        state_seq: c,
        dof: 6,
        ..Default::default()
    };
    r.q[..6].copy_from_slice(&q_of(c));
    r
}

/// Records `cycles` cycles through the recorder thread into `dir`; returns the files.
fn record_to(dir: &Path, cycles: u64, config: RecordingConfig) -> Vec<String> {
    let (mut producer, consumer) = rtrb::RingBuffer::new(4096);
    let loop_epoch = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(EPOCH_UNIX_NS));
    let recorder = Recorder::spawn(RecorderSetup {
        config: RecordingConfig {
            dir: Some(dir.to_owned()),
            ..config
        },
        metadata: metadata(),
        consumer,
        drops: Default::default(),
        files: Box::new(CreateNew),
        cpu: -1,
        faults: Default::default(),
        loop_epoch,
    })
    .unwrap();
    for c in 0..cycles {
        let mut r = record(c);
        while let Err(rtrb::PushError::Full(back)) = producer.push(r) {
            r = back;
            std::thread::yield_now();
        }
    }
    recorder.shutdown();
    mcap_files(dir)
}

/// One decoded `geometry_msgs/TransformStamped`.
struct Tf {
    stamp_ns: u64,
    parent: String,
    child: String,
    transform: Isometry3<f64>,
}

fn decode_tf(data: &[u8]) -> Vec<Tf> {
    let mut r = CdrReader::new(data).unwrap();
    let n = r.u32("transforms").unwrap();
    (0..n)
        .map(|_| {
            let sec = r.i32("sec").unwrap();
            let nanosec = r.u32("nanosec").unwrap();
            let parent = r.string("frame_id").unwrap();
            let child = r.string("child_frame_id").unwrap();
            let mut v = [0.0; 7];
            for x in &mut v {
                *x = r.f64("transform").unwrap();
            }
            Tf {
                stamp_ns: armd_core::record::ns_from_stamp(sec, nanosec),
                parent,
                child,
                transform: Isometry3::from_parts(
                    Translation3::new(v[0], v[1], v[2]),
                    UnitQuaternion::new_unchecked(Quaternion::new(v[6], v[3], v[4], v[5])),
                ),
            }
        })
        .collect()
}

/// Per topic of one file: (sequence, log_time, data) of every message, and the channel
/// metadata.
type Messages = BTreeMap<String, Vec<(u32, u64, Vec<u8>)>>;

fn messages(path: &str) -> (Messages, BTreeMap<String, BTreeMap<String, String>>) {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Messages::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        out.entry(m.channel.topic.clone()).or_default().push((
            m.sequence,
            m.log_time,
            m.data.to_vec(),
        ));
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let channels = summary
        .channels
        .values()
        .map(|c| (c.topic.clone(), c.metadata.clone()))
        .collect();
    (out, channels)
}

#[test]
fn description_and_static_frames_once_tf_at_100_hz_composing_to_the_fk() {
    let dir = fresh_dir("armd-viewer", "default");
    let files = record_to(&dir, 2000, RecordingConfig::default());
    assert_eq!(files.len(), 1);
    let (msgs, channels) = messages(&files[0]);
    // Latched once-per-file topics, volatile /tf.
    for (topic, latched) in [
        ("/robot_description", true),
        ("/tf_static", true),
        ("/tf", false),
    ] {
        assert_eq!(
            channels[topic].get("offered_qos_profiles"),
            Some(&offered_qos_profiles(latched)),
            "{topic}"
        );
    }
    let desc = &msgs["/robot_description"];
    assert_eq!(desc.len(), 1);
    let urdf = CdrReader::new(&desc[0].2).unwrap().string("data").unwrap();
    assert_eq!(urdf, robot_urdf(&AnyRobot::Serial6(puma560())));

    let statics = &msgs["/tf_static"];
    assert_eq!(statics.len(), 1);
    let statics = decode_tf(&statics[0].2);
    let names: Vec<_> = statics
        .iter()
        .map(|t| (t.parent.as_str(), t.child.as_str()))
        .collect();
    assert_eq!(names, [("world", "base_link"), ("link6", "tool0")]);
    assert_eq!(statics[0].stamp_ns, EPOCH_UNIX_NS);

    // 100 Hz at 1 kHz: cycles 0, 10, 20, ..., stamped like every topic.
    let tf = &msgs["/tf"];
    assert_eq!(
        tf.iter().map(|m| m.0).collect::<Vec<_>>(),
        (0..2000).step_by(10).collect::<Vec<u32>>()
    );
    let model = puma560();
    for (seq, log_time, data) in tf {
        let c = u64::from(*seq);
        assert_eq!(*log_time, EPOCH_UNIX_NS + c * 1_000_000);
        let frames = decode_tf(data);
        let chain: Vec<_> = frames
            .iter()
            .map(|t| (t.parent.clone(), t.child.clone()))
            .collect();
        let expected: Vec<_> = (0..6)
            .map(|i| {
                let parent = if i == 0 {
                    "base_link".to_owned()
                } else {
                    format!("link{i}")
                };
                (parent, format!("link{}", i + 1))
            })
            .collect();
        assert_eq!(chain, expected);
        assert!(frames.iter().all(|t| t.stamp_ns == *log_time));
        let mut pose = statics[0].transform;
        for t in &frames {
            pose *= t.transform;
        }
        pose *= statics[1].transform;
        let fk = model.fk(&JVec::<6>::from(q_of(c)));
        assert!(
            (pose.translation.vector - fk.translation.vector).norm() < 1e-9,
            "cycle {c}"
        );
        assert!(pose.rotation.angle_to(&fk.rotation) < 1e-9, "cycle {c}");
    }

    // armctl replay reads the file as before: every cycle, nothing undecodable.
    let (code, json, all) = armctl_json(&["replay", "--summary", "--json", &files[0]]);
    assert_eq!(code, 0, "{all}");
    assert_eq!(json[0]["cycles"], 2000, "{all}");
    assert_eq!(json[0]["drops"]["missing_cycles"], 0, "{all}");
    assert_eq!(json[0]["files"][0]["decode_errors"], 0, "{all}");
    assert_eq!(json[0]["files"][0]["incomplete_cycles"], 0, "{all}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tf_rate_is_configurable_and_zero_writes_no_tf() {
    let dir = fresh_dir("armd-viewer", "rate250");
    let files = record_to(
        &dir,
        1000,
        RecordingConfig {
            tf_rate_hz: 250,
            ..Default::default()
        },
    );
    let (msgs, _) = messages(&files[0]);
    assert_eq!(
        msgs["/tf"].iter().map(|m| m.0).collect::<Vec<_>>(),
        (0..1000).step_by(4).collect::<Vec<u32>>()
    );
    std::fs::remove_dir_all(&dir).unwrap();

    let dir = fresh_dir("armd-viewer", "off");
    let files = record_to(
        &dir,
        1000,
        RecordingConfig {
            tf_rate_hz: 0,
            ..Default::default()
        },
    );
    let (msgs, channels) = messages(&files[0]);
    assert!(!channels.contains_key("/tf"));
    assert!(!msgs.contains_key("/tf"));
    assert_eq!(msgs["/robot_description"].len(), 1);
    assert_eq!(msgs["/tf_static"].len(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_file_of_a_rotation_has_its_description_and_static_frames() {
    let dir = fresh_dir("armd-viewer", "rotated");
    let files = record_to(
        &dir,
        2500,
        RecordingConfig {
            rotate_seconds: 1,
            ..Default::default()
        },
    );
    assert_eq!(files.len(), 3, "{files:?}");
    let mut cycles = 0;
    for f in &files {
        let (msgs, _) = messages(f);
        assert_eq!(msgs["/robot_description"].len(), 1, "{f}");
        assert_eq!(msgs["/tf_static"].len(), 1, "{f}");
        // Stamped when the file begins: at its first cycle (the first file) or at the last
        // cycle of the file before (a rotation happens after that cycle is written).
        let first = msgs["/joint_states"][0].1;
        let at = msgs["/tf_static"][0].1;
        assert!(
            at <= first && first - at <= 1_000_000,
            "{f}: {at} vs {first}"
        );
        // Each file is self-contained: its /tf grid starts at its own first cycle.
        let js = &msgs["/joint_states"];
        let (start, end) = (js[0].0, js[js.len() - 1].0 + 1);
        assert_eq!(
            msgs["/tf"].iter().map(|m| m.0).collect::<Vec<_>>(),
            (start..end).step_by(10).collect::<Vec<u32>>(),
            "{f}"
        );
        cycles += js.len();
    }
    assert_eq!(cycles, 2500);
    std::fs::remove_dir_all(&dir).unwrap();
}
