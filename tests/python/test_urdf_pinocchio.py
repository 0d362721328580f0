"""The URDF of every serial robot, read by an independent library (Pinocchio), agrees with armd's
own model (`armctl model --rigid --json`): the tool0 pose and the mass matrix at random states
inside the joint limits, to 1e-9 (issue 18 section 1). The URDF's inertias are the rigid body's
(URDF has no armature), hence `--rigid`.

hyriso is not compared here: its URDF is the augmented rigid chain (12 joints for 6
configuration variables), whose joint values are functions of the configuration.
"""
import json
import os
import subprocess

import numpy as np
import pinocchio as pin
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TARGET = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
ARMCTL = os.path.join(TARGET, "debug", "armctl")
STATES = 25
TOL = 1e-9


def armctl(*args):
    return subprocess.run([ARMCTL, *args], check=True, capture_output=True, text=True).stdout


@pytest.mark.parametrize("robot", ["puma560", "elbow2", "ddarm"])
def test_urdf_kinematics_and_mass_matrix_match_the_model(robot):
    model = pin.buildModelFromXML(armctl("urdf", robot))
    data = model.createData()
    reference = json.loads(armctl("model", robot, "--rigid", "--json", "--q=" + ",".join(["0"] * model.nq)))
    assert model.nq == reference["dof"]
    assert [model.names[i] for i in range(1, model.njoints)] == [f"joint{i}" for i in range(1, model.nq + 1)]
    tool = model.getFrameId("tool0")
    rng = np.random.default_rng(18)
    for _ in range(STATES):
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        ref = json.loads(armctl("model", robot, "--rigid", "--json", "--q=" + ",".join(repr(float(v)) for v in q)))
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pose = data.oMf[tool].homogeneous
        np.testing.assert_allclose(pose, np.array(ref["fk"]), rtol=0, atol=TOL, err_msg=f"{robot} tool0 at q={q}")
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle
        np.testing.assert_allclose(m, np.array(ref["mass_matrix"]), rtol=0, atol=TOL, err_msg=f"{robot} M at q={q}")


def test_urdf_carries_the_joint_limits():
    model = pin.buildModelFromXML(armctl("urdf", "puma560"))
    # Corke's PUMA 560 limits (rad), as in core::model::puma560.
    np.testing.assert_allclose(model.upperPositionLimit[0], np.deg2rad(160), atol=1e-12)
    assert (model.velocityLimit > 0).all() and (model.effortLimit > 0).all()
