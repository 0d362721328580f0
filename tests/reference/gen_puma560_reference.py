#!/usr/bin/env python3
"""Print reference values of the PUMA 560 from roboticstoolbox-python as JSON.

The output is committed as tests/reference/puma560_rtb.json and checked by
core/tests/model_puma560.rs. Regenerate with

    pip install roboticstoolbox-python
    python3 tests/reference/gen_puma560_reference.py > tests/reference/puma560_rtb.json

Conventions (same as armd's): rtb's Link.friction(qd) = -|G| (B |G| qd + Tc[0 or 1]) is
the friction torque acting on the joint, and rtb's rne returns
M(q) qdd + C(q, qd) qd + g(q) - friction(qd), with the armature Jm G^2 in M. The sign of G
does not enter (only |G| and G^2 do).
"""
import copy
import json

import numpy as np
import roboticstoolbox as rtb


def lst(a):
    return np.asarray(a, dtype=float).tolist()


def main():
    robot = rtb.models.DH.Puma560()
    nofric = robot.nofriction(coulomb=True, viscous=True)
    rigid = copy.deepcopy(nofric)
    for link in rigid.links:
        link.Jm = 0.0
    rng = np.random.default_rng(560)
    states = []
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        qd = rng.uniform(-2.0, 2.0, 6)
        qdd = rng.uniform(-3.0, 3.0, 6)
        states.append(
            {
                "q": lst(q),
                "qd": lst(qd),
                "qdd": lst(qdd),
                "rne": lst(robot.rne(q, qd, qdd)),
                "rne_nofriction": lst(nofric.rne(q, qd, qdd)),
                "rne_rigid": lst(rigid.rne(q, qd, qdd)),
                "gravload": lst(robot.gravload(q)),
                "inertia": lst(robot.inertia(q)),
                "coriolis_qd": lst(robot.coriolis(q, qd) @ qd),
                "friction": lst(robot.friction(qd)),
                "jacob0": lst(robot.jacob0(q)),
                "fkine": lst(robot.fkine(q).A),
            }
        )
    out = {
        "source": f"roboticstoolbox-python {rtb.__version__}, models.DH.Puma560()",
        "qn": lst(robot.qn),
        "gravload_qn": lst(robot.gravload(robot.qn)),
        "inertia_qn": lst(robot.inertia(robot.qn)),
        "inertia_qn_rigid": lst(rigid.inertia(robot.qn)),
        "states": states,
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
