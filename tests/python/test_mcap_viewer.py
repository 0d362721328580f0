"""The viewer topics of a recording (issue 18 section 2), decoded with `mcap-ros2-support`:
/robot_description is the robot's URDF (`armctl urdf`), /tf_static and /tf use its frame names,
and the transform world -> tool0 composed from the /tf_static + /tf chain at a recorded cycle is
the pose `armctl model ROBOT --q ... --json` reports as `fk` at that cycle's recorded q (from
/joint_states), to 1e-9. Every link frame of the chain also agrees with Pinocchio's forward
kinematics of the recorded URDF (an independent reading of /robot_description).

The recording is written by `cargo run -p armd-daemon --example record_synthetic` (robot
puma560) through the real recorder thread, with the default `[recording] tf_rate_hz` (100 Hz).
"""

import json
import os
import re
import subprocess
import tempfile

import numpy as np
import pinocchio as pin
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TARGET = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
ARMCTL = os.path.join(TARGET, "debug", "armctl")
CYCLES = 1000
TOL = 1e-9


def armctl(*args):
    return subprocess.run([ARMCTL, *args], check=True, capture_output=True, text=True).stdout


@pytest.fixture(scope="module")
def viewer_topics():
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            ["cargo", "run", "-q", "-p", "armd-daemon", "--example", "record_synthetic", "--", d, str(CYCLES)],
            cwd=REPO,
            check=True,
            capture_output=True,
            text=True,
        )
        path = out.stdout.strip().splitlines()[-1]
        topics = ["/robot_description", "/tf_static", "/tf", "/joint_states", "/controller"]
        msgs = {t: [] for t in topics}
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for schema, channel, message, msg in reader.iter_decoded_messages(topics=topics):
                msgs[channel.topic].append((message.sequence, message.log_time, schema.name, msg))
        yield msgs


def matrix(t):
    """The 4x4 homogeneous matrix of a geometry_msgs/Transform."""
    q = t.rotation
    r = pin.Quaternion(q.w, q.x, q.y, q.z).toRotationMatrix()
    m = np.eye(4)
    m[:3, :3] = r
    m[:3, 3] = [t.translation.x, t.translation.y, t.translation.z]
    return m


def test_robot_description_is_the_urdf_and_static_frames_are_world_base_and_tool(viewer_topics):
    desc = viewer_topics["/robot_description"]
    assert len(desc) == 1
    assert desc[0][2] == "std_msgs/msg/String"
    assert desc[0][3].data == armctl("urdf", "puma560")
    statics = viewer_topics["/tf_static"]
    assert len(statics) == 1
    assert statics[0][2] == "tf2_msgs/msg/TFMessage"
    pairs = [(t.header.frame_id, t.child_frame_id) for t in statics[0][3].transforms]
    assert pairs == [("world", "base_link"), ("link6", "tool0")]


def test_tf_chain_at_a_recorded_q_is_the_models_fk(viewer_topics):
    tf = viewer_topics["/tf"]
    # 100 Hz at 1 kHz: one message every 10th cycle, stamped like the cycle's /joint_states.
    assert [s for s, _, _, _ in tf] == list(range(0, CYCLES, 10))
    joint_states = {s: (t, m) for s, t, _, m in viewer_topics["/joint_states"]}
    statics = {t.child_frame_id: matrix(t.transform) for t in viewer_topics["/tf_static"][0][3].transforms}
    urdf = viewer_topics["/robot_description"][0][3].data
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    for seq, log_time, _, msg in tf[::9]:
        stamp, js = joint_states[seq]
        assert log_time == stamp
        assert all(t.header.stamp.sec * 10**9 + t.header.stamp.nanosec == stamp for t in msg.transforms)
        names = [(t.header.frame_id, t.child_frame_id) for t in msg.transforms]
        assert names == [("base_link", "link1")] + [(f"link{i}", f"link{i + 1}") for i in range(1, 6)]
        q = list(js.position)
        pin.framesForwardKinematics(model, data, np.array(q))
        pose = statics["base_link"]
        for i, t in enumerate(msg.transforms):
            pose = pose @ matrix(t.transform)
            link = data.oMf[model.getFrameId(f"link{i + 1}")]
            np.testing.assert_allclose(pose, link.homogeneous, rtol=0, atol=TOL, err_msg=f"link{i + 1} at cycle {seq}")
        pose = pose @ statics["tool0"]
        ref = json.loads(armctl("model", "puma560", "--json", "--q=" + ",".join(repr(float(v)) for v in q)))
        np.testing.assert_allclose(pose, np.array(ref["fk"]), rtol=0, atol=TOL, err_msg=f"tool0 at cycle {seq}")


def test_the_foxglove_layout_reads_topics_and_fields_the_recording_has(viewer_topics):
    """docs/foxglove-layout.json: the 3D panel draws /robot_description in the TF tree from
    world, and every plotted message path names a recorded topic and a field its decoded
    message has (an index within the robot's 6 joints / 3 gamma values)."""
    with open(os.path.join(REPO, "docs", "foxglove-layout.json")) as f:
        layout = json.load(f)
    panels = layout["configById"]
    three_d = panels["3D!arm"]
    assert three_d["followTf"] == "world"
    urdf = [l for l in three_d["layers"].values() if l["layerId"] == "foxglove.Urdf"]
    assert [(l["sourceType"], l["topic"]) for l in urdf] == [("topic", "/robot_description")]

    def leaves(node):
        if isinstance(node, str):
            return [node]
        return leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    plotted = 0
    for panel_id, config in panels.items():
        if not panel_id.startswith("Plot!"):
            continue
        for path in config["paths"]:
            m = re.fullmatch(r"(/\w+)\.(\w+)(?:\[(\d+)\])?", path["value"])
            assert m, path["value"]
            topic, field, index = m.groups()
            msg = viewer_topics[topic][0][3]
            value = getattr(msg, field)
            if index is not None:
                assert int(index) < len(value), path["value"]
            else:
                assert isinstance(value, (int, float)), path["value"]
            plotted += 1
    assert plotted == 6 + 6 + 4 + 3
