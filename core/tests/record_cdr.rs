//! CDR encoding of recorded messages: byte layout against the XCDR1 rules, round trips of
//! every per-cycle topic, and clear errors on damaged messages.

use armd_core::control::{ControlDiagnostics, ControlMode, Region, DIAGNOSTIC_SLOTS};
use armd_core::record::cdr::{CdrError, CdrReader, CdrWriter};
use armd_core::record::{
    decode_into_record, decode_joint_state, CycleEncoder, CycleRecord, RecordEvent, RecordStatus,
    RecordingMetadata, Topic,
};

fn sample_record(cycle: u64) -> CycleRecord {
    let mut r = CycleRecord {
        cycle,
        t_ns: 1_000_000 * cycle + 1_234_567_890_123,
        dof: 6,
        ..Default::default()
    };
    for i in 0..6 {
        let x = cycle as f64 * 0.001 + i as f64;
        r.q[i] = x.sin();
        r.qd[i] = x.cos();
        r.tau_measured[i] = 10.0 * x;
        r.q_des[i] = x.sin() + 1e-3;
        r.qd_des[i] = -x;
        r.qdd_des[i] = 3.0 * x;
        r.tau_controller[i] = 100.0 - x;
        r.tau_command[i] = 90.0 - x;
    }
    r.state_seq = cycle + 7;
    r.ee_position = [0.1, -0.2, 0.3];
    r.ee_orientation = [0.5, 0.5, -0.5, 0.5];
    r.ee_position_des = [0.11, -0.21, 0.31];
    r.ee_orientation_des = [1.0, 0.0, 0.0, 0.0];
    r.wrench = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    r.diagnostics = ControlDiagnostics {
        mode: ControlMode::DampedLeastSquares,
        region: Region::Omega1,
        ms1: 1.0,
        ms2: 0.0,
        gamma: [0.4, -0.02, f64::NAN],
        lambda: 0.0125,
        task_error: 1e-4,
        joint_error: 2e-4,
        ..Default::default()
    };
    // Controller 1 (`tan2004` in `encoder()`) names two diagnostic slots; the rest stay 0.
    r.diagnostics.extra[0] = -0.75;
    r.diagnostics.extra[1] = f64::NAN;
    r.controller = 1;
    r.trajectory_id = 42;
    r.trajectory_progress = 0.25;
    r.trajectory_state = Some(armd_core::wire::TrajectoryState::Aborted);
    r.abort_reason = armd_core::wire::AbortReason::PathTolerance;
    r.wake_latency_ns = 45_000;
    r.compute_ns = 12_000;
    r.flags = CycleRecord::FLAG_DEADLINE_MISS
        | CycleRecord::FLAG_TORQUE_CLAMPED
        | CycleRecord::FLAG_CONTROLLER_RESET;
    // Odd cycles: a task reference and a task goal; even cycles: joint ones (the other half
    // NaN, as the loop writes them).
    let task = cycle % 2 == 1;
    for i in 0..6 {
        let x = cycle as f64 * 0.001 + i as f64;
        r.task_twist_des[i] = if task { 0.1 * x } else { f64::NAN };
        r.task_accel_des[i] = if task { -0.2 * x } else { f64::NAN };
        r.goal_q[i] = if task { f64::NAN } else { x.cos() - 1e-3 };
        r.goal_qd[i] = if task { f64::NAN } else { 1e-300 * x };
        r.goal_qdd[i] = if task { f64::NAN } else { -0.0 };
        r.goal_twist[i] = if task { x / 3.0 } else { f64::NAN };
        r.goal_accel[i] = if task { -x / 7.0 } else { f64::NAN };
    }
    if task {
        r.goal_kind = armd_core::record::GoalKind::Task;
        r.goal_position = [0.4, 0.05, -0.3];
        r.goal_orientation = [0.0, 0.6, 0.0, 0.8];
    } else {
        r.goal_kind = armd_core::record::GoalKind::Joint;
        r.goal_position = [f64::NAN; 3];
        r.goal_orientation = [f64::NAN; 4];
    }
    r
}

fn encoder() -> CycleEncoder {
    CycleEncoder::new(
        (1..=6).map(|i| format!("joint{i}")).collect(),
        vec!["hold".into(), "tan2004".into()],
    )
    .with_diagnostics(vec![vec![], vec!["w1_nm".into(), "z_norm".into()]])
}

/// The encoder of a controller table that names no diagnostic slots: `/controller` ends with
/// an empty `extra` (a 4-byte count after 2 bytes of padding).
fn encoder_without_diagnostics() -> CycleEncoder {
    CycleEncoder::new(
        (1..=6).map(|i| format!("joint{i}")).collect(),
        vec!["hold".into(), "tan2004".into()],
    )
}

#[test]
fn alignment_is_relative_to_the_end_of_the_encapsulation_header() {
    let mut buf = Vec::new();
    let mut w = CdrWriter::new(&mut buf);
    w.u8(7); // body offset 0
    w.f64(1.5); // aligned to body offset 8 -> buffer offset 12
    w.string("ab"); // u32 at body 16, "ab\0" at 20..23
    w.u32(9); // aligned to body 24
    assert_eq!(buf[..4], [0, 1, 0, 0]);
    assert_eq!(buf[4], 7);
    assert_eq!(&buf[5..12], &[0; 7]);
    assert_eq!(&buf[12..20], &1.5f64.to_le_bytes());
    assert_eq!(&buf[20..24], &3u32.to_le_bytes());
    assert_eq!(&buf[24..27], b"ab\0");
    assert_eq!(buf[27], 0);
    assert_eq!(&buf[28..32], &9u32.to_le_bytes());
    assert_eq!(buf.len(), 32);
}

#[test]
fn joint_state_layout_matches_ros2_cdr() {
    // sensor_msgs/JointState{stamp 3 s 5 ns, frame "", name ["a"], position [2.0], velocity [],
    // effort []} laid out by hand from the XCDR1 rules.
    let enc = CycleEncoder::new(vec!["a".into()], vec![]);
    let rec = CycleRecord {
        t_ns: 3_000_000_005,
        dof: 1,
        q: [2.0, 0., 0., 0., 0., 0., 0., 0.],
        ..Default::default()
    };
    let mut buf = Vec::new();
    enc.encode(Topic::JointStates, &rec, &mut buf);
    let mut want = vec![0u8, 1, 0, 0];
    want.extend(3i32.to_le_bytes()); // sec (body 0)
    want.extend(5u32.to_le_bytes()); // nanosec (body 4)
    want.extend(1u32.to_le_bytes()); // frame_id length incl. NUL (body 8)
    want.push(0); // "" (body 12)
    want.extend([0, 0, 0]); // pad to 16
    want.extend(1u32.to_le_bytes()); // name count (body 16)
    want.extend(2u32.to_le_bytes()); // "a\0" (body 20)
    want.extend(b"a\0"); // body 24..26
    want.extend([0, 0]); // pad to 28
    want.extend(1u32.to_le_bytes()); // position count (body 28)
    want.extend(2.0f64.to_le_bytes()); // body 32
                                       // velocity and effort carry one element each (dof = 1, zero in the record).
    want.extend(1u32.to_le_bytes()); // velocity count (body 40)
    want.extend([0, 0, 0, 0]); // pad body 44 -> 48
    want.extend(0.0f64.to_le_bytes()); // body 48
    want.extend(1u32.to_le_bytes()); // effort count (body 56)
    want.extend([0, 0, 0, 0]); // pad 60 -> 64
    want.extend(0.0f64.to_le_bytes());
    assert_eq!(buf, want);
    let msg = decode_joint_state(&buf).unwrap();
    assert_eq!(msg.t_ns, 3_000_000_005);
    assert_eq!(msg.name, vec!["a".to_string()]);
    assert_eq!(msg.position, vec![2.0]);
}

fn bits_equal(a: &CycleRecord, b: &CycleRecord) -> bool {
    // NaN-aware, bit-exact comparison through the Debug of the bit patterns.
    fn f(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }
    a.cycle == b.cycle
        && a.t_ns == b.t_ns
        && a.state_seq == b.state_seq
        && a.dof == b.dof
        && f(&a.q) == f(&b.q)
        && f(&a.qd) == f(&b.qd)
        && f(&a.tau_measured) == f(&b.tau_measured)
        && f(&a.q_des) == f(&b.q_des)
        && f(&a.qd_des) == f(&b.qd_des)
        && f(&a.qdd_des) == f(&b.qdd_des)
        && f(&a.tau_controller) == f(&b.tau_controller)
        && f(&a.tau_command) == f(&b.tau_command)
        && f(&a.ee_position) == f(&b.ee_position)
        && f(&a.ee_orientation) == f(&b.ee_orientation)
        && f(&a.ee_position_des) == f(&b.ee_position_des)
        && f(&a.ee_orientation_des) == f(&b.ee_orientation_des)
        && f(&a.wrench) == f(&b.wrench)
        && a.diagnostics.mode == b.diagnostics.mode
        && a.diagnostics.region == b.diagnostics.region
        && f(&[
            a.diagnostics.ms1,
            a.diagnostics.ms2,
            a.diagnostics.lambda,
            a.diagnostics.task_error,
            a.diagnostics.joint_error,
        ]) == f(&[
            b.diagnostics.ms1,
            b.diagnostics.ms2,
            b.diagnostics.lambda,
            b.diagnostics.task_error,
            b.diagnostics.joint_error,
        ])
        && f(&a.diagnostics.gamma) == f(&b.diagnostics.gamma)
        && f(&a.diagnostics.extra) == f(&b.diagnostics.extra)
        && a.controller == b.controller
        && a.trajectory_id == b.trajectory_id
        && a.trajectory_progress.to_bits() == b.trajectory_progress.to_bits()
        && a.trajectory_state == b.trajectory_state
        && a.abort_reason == b.abort_reason
        && a.wake_latency_ns == b.wake_latency_ns
        && a.compute_ns == b.compute_ns
        && a.flags == b.flags
        && f(&a.task_twist_des) == f(&b.task_twist_des)
        && f(&a.task_accel_des) == f(&b.task_accel_des)
        && a.goal_kind == b.goal_kind
        && f(&a.goal_q) == f(&b.goal_q)
        && f(&a.goal_qd) == f(&b.goal_qd)
        && f(&a.goal_qdd) == f(&b.goal_qdd)
        && f(&a.goal_position) == f(&b.goal_position)
        && f(&a.goal_orientation) == f(&b.goal_orientation)
        && f(&a.goal_twist) == f(&b.goal_twist)
        && f(&a.goal_accel) == f(&b.goal_accel)
}

#[test]
fn a_joint_desired_message_without_task_reference_and_goal_still_decodes() {
    // The /joint_desired layout before the task twist/accel and the goal were added.
    let mut buf = Vec::new();
    let mut w = CdrWriter::new(&mut buf);
    w.i32(3);
    w.u32(500);
    w.string("");
    w.string_seq(&["joint1", "joint2"]);
    w.f64_seq(&[0.1, 0.2]);
    w.f64_seq(&[0.3, 0.4]);
    w.f64_seq(&[0.5, 0.6]);
    let mut rec = CycleRecord {
        dof: 2,
        goal_kind: armd_core::record::GoalKind::Joint,
        ..Default::default()
    };
    decode_into_record(Topic::JointDesired, &buf, &mut rec).unwrap();
    assert_eq!(rec.t_ns, 3_000_000_500);
    assert_eq!(&rec.qdd_des[..2], &[0.5, 0.6]);
    assert_eq!(rec.goal_kind, armd_core::record::GoalKind::NotRecorded);
    assert!(rec
        .task_twist_des
        .iter()
        .chain(&rec.task_accel_des)
        .all(|v| v.is_nan()));
}

#[test]
fn a_controller_message_without_trajectory_state_still_decodes() {
    // The /controller layout before the trajectory state and abort reason were added: the
    // message of this build (with an empty `extra`) without its last eight bytes (state,
    // reason, 2 bytes of padding, the count of `extra`).
    let rec = sample_record(3);
    let mut buf = Vec::new();
    encoder_without_diagnostics().encode(Topic::Controller, &rec, &mut buf);
    let old = &buf[..buf.len() - 8];
    let mut back = CycleRecord {
        dof: 6,
        trajectory_state: Some(armd_core::wire::TrajectoryState::Executing),
        ..Default::default()
    };
    decode_into_record(Topic::Controller, old, &mut back).unwrap();
    assert_eq!(back.trajectory_id, 42);
    assert_eq!(back.trajectory_state, None);
    assert_eq!(back.abort_reason, armd_core::wire::AbortReason::None);
    let text = Topic::Controller.message_type().schema_text();
    for line in ["uint8 trajectory_state\n", "uint8 abort_reason\n"] {
        assert!(text.contains(line), "{line:?} missing from\n{text}");
    }
}

#[test]
fn a_controller_message_without_diagnostic_slots_still_decodes() {
    // The /controller layout before `extra` was added ended with the abort reason.
    let rec = sample_record(3);
    let mut buf = Vec::new();
    encoder_without_diagnostics().encode(Topic::Controller, &rec, &mut buf);
    assert_eq!(
        &buf[buf.len() - 4..],
        &0u32.to_le_bytes(),
        "an empty extra ends it"
    );
    let old = &buf[..buf.len() - 6];
    let mut back = CycleRecord {
        dof: 6,
        ..Default::default()
    };
    back.diagnostics.extra[0] = 9.0;
    decode_into_record(Topic::Controller, old, &mut back).unwrap();
    assert_eq!(
        back.abort_reason,
        armd_core::wire::AbortReason::PathTolerance
    );
    assert_eq!(back.diagnostics.extra, [0.0; DIAGNOSTIC_SLOTS]);
    assert!(Topic::Controller
        .message_type()
        .schema_text()
        .contains("float64[] extra\n"));
}

#[test]
fn the_controller_records_only_the_slots_its_controller_names() {
    let mut rec = sample_record(3);
    rec.diagnostics.extra[5] = 4.0; // not named by controller 1: not recorded
    let mut buf = Vec::new();
    encoder().encode(Topic::Controller, &rec, &mut buf);
    let mut back = CycleRecord {
        dof: 6,
        ..Default::default()
    };
    decode_into_record(Topic::Controller, &buf, &mut back).unwrap();
    assert_eq!(back.diagnostics.extra[0], -0.75);
    assert!(back.diagnostics.extra[1].is_nan());
    assert_eq!(back.diagnostics.extra[2..], [0.0; DIAGNOSTIC_SLOTS - 2]);
    // Controller 0 names none: its message carries an empty `extra`.
    rec.controller = 0;
    let mut short = Vec::new();
    encoder().encode(Topic::Controller, &rec, &mut short);
    assert_eq!(short.len(), buf.len() - 16);
    // A table naming more slots than a record holds records at most DIAGNOSTIC_SLOTS.
    let wide = encoder().with_diagnostics(vec![
        vec![],
        (0..=DIAGNOSTIC_SLOTS).map(|i| format!("s{i}")).collect(),
    ]);
    assert_eq!(wide.diagnostic_count(1), DIAGNOSTIC_SLOTS);
}

#[test]
fn the_goal_and_task_reference_fields_are_in_the_joint_desired_schema() {
    let text = Topic::JointDesired.message_type().schema_text();
    for line in [
        "float64[6] task_twist\n",
        "float64[6] task_accel\n",
        "uint8 goal_kind\n",
        "float64[] goal_position\n",
        "geometry_msgs/Pose goal_pose\n",
        "float64[6] goal_twist\n",
        "float64[6] goal_accel\n",
        "MSG: geometry_msgs/Quaternion\n",
    ] {
        assert!(text.contains(line), "{line:?} missing from\n{text}");
    }
}

#[test]
fn every_per_cycle_topic_round_trips_bit_exactly() {
    let enc = encoder();
    let mut buf = Vec::new();
    for cycle in [0u64, 1, 999, 123_456] {
        let rec = sample_record(cycle);
        let mut back = CycleRecord {
            cycle,
            ..Default::default()
        };
        for topic in Topic::PER_CYCLE {
            enc.encode(topic, &rec, &mut buf);
            decode_into_record(topic, &buf, &mut back).unwrap();
        }
        assert!(
            bits_equal(&rec, &back),
            "cycle {cycle}: {rec:?}\n!=\n{back:?}"
        );
    }
}

#[test]
fn events_status_and_metadata_round_trip() {
    let mut buf = Vec::new();
    let ev = RecordEvent::new(5_000_000, 5, "controller_switch", "hold -> tan2004");
    ev.encode(Default::default(), &mut buf);
    assert_eq!(RecordEvent::decode(&buf, Default::default()).unwrap(), ev);

    let st = RecordStatus {
        t_ns: 9,
        cycles: 10,
        state: "tracking".into(),
        controller: "joint".into(),
        faults: vec!["stale_state".into(), "fault_hold".into()],
        deadline_misses: 3,
        recorder_drops: 2,
        trajectory_id: 4,
        trajectory_progress: 0.5,
    };
    st.encode(Default::default(), &mut buf);
    assert_eq!(RecordStatus::decode(&buf, Default::default()).unwrap(), st);

    let md = RecordingMetadata {
        armd_version: "0.1.0".into(),
        git_revision: "abc".into(),
        robot: "puma560".into(),
        joint_names: vec!["j1".into(), "j2".into()],
        controllers: vec!["hold".into(), "joint".into()],
        config_toml: "[loop]\nperiod_ms = 1\n".into(),
        timing_mode: "fast".into(),
        period_ns: 1_000_000,
        instance: "arm0".into(),
        start_unix_ns: 1_700_000_000_000_000_000,
        file_index: 2,
        previous_recorder_error: None,
        loop_epoch_unix_ns: None,
        controller_diagnostics: Vec::new(),
    };
    assert_eq!(RecordingMetadata::from_map(&md.to_map()).unwrap(), md);
    assert!(!md.to_map().contains_key("controller_diagnostics"));
    // Diagnostic slot names, one group per controller of the table (the first names none).
    let named = RecordingMetadata {
        controller_diagnostics: vec![vec![], vec!["w1_nm".into(), "z_norm".into()]],
        ..md.clone()
    };
    assert_eq!(named.to_map()["controller_diagnostics"], ";w1_nm,z_norm");
    assert_eq!(RecordingMetadata::from_map(&named.to_map()).unwrap(), named);
    let mut m = md.to_map();
    m.remove("robot");
    assert_eq!(
        RecordingMetadata::from_map(&m).unwrap_err().to_string(),
        "recording metadata `armd` has no key `robot`"
    );
}

#[test]
fn damaged_messages_give_errors_that_name_the_field() {
    let enc = encoder_without_diagnostics();
    let rec = sample_record(3);
    let mut buf = Vec::new();
    enc.encode(Topic::Controller, &rec, &mut buf);
    let mut back = CycleRecord {
        dof: 6,
        ..Default::default()
    };
    // The message ends with the 8-byte progress, the trajectory state, the abort reason, 2
    // bytes of padding and the 4-byte count of an empty `extra`: cutting eleven bytes cuts
    // into the progress.
    let cut = &buf[..buf.len() - 11];
    let err = decode_into_record(Topic::Controller, cut, &mut back).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "/controller: CDR message ends at byte {} but trajectory_progress needs 8 bytes at offset {}",
            cut.len(),
            buf.len() - 16
        )
    );
    // An unknown trajectory state is named.
    let mut bad = buf.clone();
    let n = bad.len();
    bad[n - 8] = 9;
    assert_eq!(
        decode_into_record(Topic::Controller, &bad, &mut back)
            .unwrap_err()
            .to_string(),
        "/controller: unknown trajectory_state value 9"
    );
    // A count of `extra` beyond the message is named.
    let mut bad = buf.clone();
    let n = bad.len();
    bad[n - 4..].copy_from_slice(&2u32.to_le_bytes());
    assert_eq!(
        decode_into_record(Topic::Controller, &bad, &mut back)
            .unwrap_err()
            .to_string(),
        "/controller: CDR sequence extra claims 2 elements but only 0 bytes remain"
    );

    let err = CdrReader::new(&[0, 0, 0, 0]).err().unwrap();
    assert_eq!(
        err,
        CdrError::UnsupportedEncapsulation {
            found: [0, 0, 0, 0]
        }
    );

    // A joint count that disagrees with /joint_states is refused.
    let mut four = rec;
    four.dof = 4;
    enc.encode(Topic::JointCommand, &four, &mut buf);
    let err = decode_into_record(Topic::JointCommand, &buf, &mut back).unwrap_err();
    assert_eq!(
        err.to_string(),
        "/joint_command: effort has 4 joints but /joint_states has 6"
    );
}

#[test]
fn schema_texts_name_every_dependency_once() {
    for topic in Topic::ALL {
        let text = topic.message_type().schema_text();
        let sep = "=".repeat(80);
        for line in text.lines() {
            // Every non-primitive field type used must be defined after a separator.
            let ty = line.split_whitespace().next().unwrap_or("");
            if line.starts_with('#')
                || line.starts_with("MSG:")
                || line.starts_with('=')
                || line.is_empty()
            {
                continue;
            }
            let base = ty.trim_end_matches("[]");
            let base = base.split('[').next().unwrap();
            if base.contains('/') {
                assert!(
                    text.contains(&format!("{sep}\nMSG: {base}\n")),
                    "{}: {base} not defined",
                    topic.name()
                );
            }
        }
    }
}
