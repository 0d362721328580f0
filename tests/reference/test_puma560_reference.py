"""CI-optional: regenerate the roboticstoolbox-python PUMA 560 reference and compare it with
the committed fixture (puma560_rtb.json). Skipped when roboticstoolbox is not installed.

    pip install roboticstoolbox-python pytest && pytest tests/reference
"""
import json
import pathlib
import subprocess
import sys

import pytest

pytest.importorskip("roboticstoolbox")
np = pytest.importorskip("numpy")

HERE = pathlib.Path(__file__).parent


def flat(v):
    return np.asarray(v, dtype=float).ravel()


def test_fixture_matches_regenerated_reference():
    out = subprocess.run(
        [sys.executable, str(HERE / "gen_puma560_reference.py")],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    fresh = json.loads(out)
    committed = json.loads((HERE / "puma560_rtb.json").read_text())
    for key in ["qn", "gravload_qn", "inertia_qn", "inertia_qn_rigid"]:
        np.testing.assert_allclose(flat(fresh[key]), flat(committed[key]), atol=1e-9)
    assert len(fresh["states"]) == len(committed["states"])
    for a, b in zip(fresh["states"], committed["states"]):
        for key in a:
            np.testing.assert_allclose(flat(a[key]), flat(b[key]), atol=1e-9, err_msg=key)
