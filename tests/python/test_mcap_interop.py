"""Interop: recordings written by armd's recorder decode with the standard Python tools.

Uses the `mcap` and `mcap-ros2-support` packages (pip install mcap mcap-ros2-support pytest),
the same readers Foxglove's ecosystem uses: the ros2msg schemas must parse and the CDR must
decode to the values the recorder was given, with one message per cycle on the per-cycle topics.

The recording is written by `cargo run -p armd-daemon --example record_synthetic` through the
real recorder thread (ring -> thread -> MCAP writer). Set ARMD_INTEROP_RECORDING to a recording
made by a running armd to check that file too.
"""

import glob
import math
import os
import subprocess
import tempfile

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CYCLES = 2000
PER_CYCLE = [
    "/joint_states",
    "/joint_desired",
    "/joint_command",
    "/ee_pose",
    "/ee_pose_desired",
    "/wrench",
    "/controller",
    "/timing",
]


@pytest.fixture(scope="module")
def synthetic_recording():
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            ["cargo", "run", "-q", "-p", "armd-daemon", "--example", "record_synthetic", "--", d, str(CYCLES)],
            cwd=REPO,
            check=True,
            capture_output=True,
            text=True,
        )
        path = out.stdout.strip().splitlines()[-1]
        assert os.path.exists(path), out.stdout + out.stderr
        yield path


def decoded(path, topics):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out = {t: [] for t in topics}
        for schema, channel, message, msg in reader.iter_decoded_messages(topics=topics):
            assert schema.encoding == "ros2msg"
            assert channel.message_encoding == "cdr"
            out[channel.topic].append((message.sequence, message.log_time, msg))
        return out


def loop_epoch(path):
    """The Unix time of loop time 0 from the `armd` metadata record."""
    with open(path, "rb") as f:
        for md in make_reader(f).iter_metadata():
            if md.name == "armd":
                return int(md.metadata["loop_epoch_unix_ns"])
    raise AssertionError("no armd metadata")


def test_joint_states_and_controller_decode_with_one_message_per_cycle(synthetic_recording):
    msgs = decoded(synthetic_recording, ["/joint_states", "/controller", "/timing"])
    epoch = loop_epoch(synthetic_recording)
    # Stamps are Unix time (this recording was made after 2025), the loop time is in /timing.
    assert epoch > 1_735_689_600 * 1_000_000_000
    js = msgs["/joint_states"]
    ctl = msgs["/controller"]
    assert [s for s, _, _ in js] == list(range(CYCLES))
    assert [s for s, _, _ in ctl] == list(range(CYCLES))
    for seq, log_time, m in js:
        t = seq / 1000.0
        assert log_time == epoch + seq * 1_000_000
        assert m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec == log_time
        assert m.name == [f"joint{i}" for i in range(1, 7)]
        assert m.position == [math.sin(t + i) for i in range(6)]
        assert m.velocity == [math.cos(t + i) for i in range(6)]
        assert m.effort == [10.0 * i + t for i in range(6)]
    for seq, _, m in ctl:
        joint = seq >= CYCLES // 2
        assert m.controller == ("joint" if joint else "hold")
        assert m.controller_index == (1 if joint else 0)
        assert m.mode == (1 if joint else 0)
        assert list(m.gamma)[:2] == [0.4, 0.2]
        assert math.isnan(m.task_error)
        assert len(m.tau_requested) == 6
    assert [m.cycle for _, _, m in msgs["/timing"]] == list(range(CYCLES))
    for _, log_time, m in msgs["/timing"]:
        assert m.loop_time_ns == m.cycle * 1_000_000
        assert log_time == epoch + m.loop_time_ns


def test_every_per_cycle_topic_has_every_cycle_and_metadata_is_present(synthetic_recording):
    msgs = decoded(synthetic_recording, PER_CYCLE)
    for topic in PER_CYCLE:
        assert len(msgs[topic]) == CYCLES, topic
    # The task reference and goal fields of /joint_desired decode with their declared shapes.
    jd = msgs["/joint_desired"][0][2]
    assert len(jd.task_twist) == 6 and len(jd.task_accel) == 6
    assert jd.goal_kind in (0, 1, 2)
    assert len(jd.goal_position) == 6 and len(jd.goal_acceleration) == 6
    assert len(jd.goal_twist) == 6 and len(jd.goal_accel) == 6
    assert hasattr(jd.goal_pose.orientation, "w")
    pose = msgs["/ee_pose"][0][2]
    assert pose.header.frame_id == "world"
    assert (pose.pose.orientation.w, pose.pose.orientation.x) == (1.0, 0.0)
    with open(synthetic_recording, "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        summary = reader.get_summary()
        profile = reader.get_header().profile
    assert meta["armd"]["robot"] == "puma560"
    # The ros2 profile's channel metadata: every topic offers one reliable profile, volatile
    # (streams) or transient local (the once-per-file /robot_description and /tf_static).
    assert profile == "ros2"
    for channel in summary.channels.values():
        qos = channel.metadata["offered_qos_profiles"]
        durability = 1 if channel.topic in ("/robot_description", "/tf_static") else 2
        assert qos.startswith(f"- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n"), channel.topic
    assert meta["armd"]["controllers"] == "hold,joint"
    assert summary is not None and summary.statistics.message_count >= CYCLES * len(PER_CYCLE)


def test_events_record_the_controller_switch(synthetic_recording):
    events = [m for _, _, m in decoded(synthetic_recording, ["/events"])["/events"]]
    kinds = [e.kind for e in events]
    assert kinds == ["recording_started", "controller_switch", "recording_stopped"]
    assert events[1].cycle == CYCLES // 2
    assert events[1].detail == "hold -> joint"


@pytest.mark.skipif(not os.environ.get("ARMD_INTEROP_RECORDING"), reason="ARMD_INTEROP_RECORDING not set")
def test_a_recording_from_a_running_daemon_decodes():
    paths = sorted(glob.glob(os.environ["ARMD_INTEROP_RECORDING"]))
    assert paths
    for path in paths:
        msgs = decoded(path, ["/joint_states", "/controller"])
        seqs = [s for s, _, _ in msgs["/joint_states"]]
        assert seqs and seqs == list(range(seqs[0], seqs[0] + len(seqs)))
        assert [s for s, _, _ in msgs["/controller"]] == seqs
