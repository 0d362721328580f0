#!/usr/bin/env python3
"""Make the small recording that tests/tests/record_fixture.rs replays with `armctl replay --verify`.

Runs the release binaries as processes: a stepped armd-plant (each publication delayed by a
few milliseconds, so that a fast-mode run lasts long enough for armctl to act on it) and armd
in fast mode, recording, with the `hold` controller. While it runs: a joint-space trajectory
(the daemon switches to its tracking controller `joint` for it and back to `hold` at its end),
a switch to `hybrid`, and a task-space trajectory under `hybrid`. The recording is written to
tests/fixtures/replay-fast.mcap.

The fixture is kept as it was recorded: it shows that a recording made by an older build
still decodes and re-runs bit-exactly. Re-making it is only needed if the recording format
changes incompatibly (which it must not).

Usage: cargo build --release --bins && scripts/make-replay-fixture.py
"""

import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release")
OUT = os.path.join(ROOT, "tests", "fixtures", "replay-fast.mcap")
INSTANCE = f"fixture{os.getpid()}"


def armctl(*args):
    out = subprocess.run(
        [os.path.join(BIN, "armctl"), "--instance", INSTANCE, *args],
        capture_output=True,
        text=True,
    )
    return out.returncode, out.stdout, out.stderr


def status():
    code, out, _ = armctl("status", "--json", "--timeout", "0.5")
    return json.loads(out) if code == 0 else None


def wait_for(pred, what, timeout=30.0):
    start = time.time()
    while time.time() - start < timeout:
        s = status()
        if s is not None and pred(s):
            return s
        time.sleep(0.01)
    sys.exit(f"make-replay-fixture: timed out waiting for {what}")


def send(path):
    code, out, err = armctl("send", path, "--json")
    if code != 0:
        sys.exit(f"make-replay-fixture: send {path} failed ({code}): {out}{err}")
    return json.loads(out.splitlines()[0])["id"]


def smooth(duration, n=8):
    """(t, s) at n + 1 times: a quintic smoothstep from rest to rest over `duration` s."""
    out = []
    for i in range(n + 1):
        u = i / n
        out.append((duration * u, 10 * u**3 - 15 * u**4 + 6 * u**5))
    return out


def main():
    work = tempfile.mkdtemp(prefix="armd-fixture-")
    plant_cfg = os.path.join(work, "plant.toml")
    with open(plant_cfg, "w") as f:
        # 4 ms per fast-mode cycle; a long brake timeout so that waiting on armctl never
        # engages the brake.
        f.write("brake_after = 5.0\n[faults]\ndelay = 0.004\n")
    armd_cfg = os.path.join(work, "armd.toml")
    with open(armd_cfg, "w") as f:
        # A short blend after the switches keeps the recording short (the trajectory succeeds
        # once the blend is over).
        f.write("[loop]\nfast_sample_timeout = 5.0\n[executor]\nblend_time = 0.05\n")
    rec_dir = os.path.join(work, "rec")
    plant = subprocess.Popen(
        [os.path.join(BIN, "armd-plant"), "--instance", INSTANCE, "--config", plant_cfg],
        stderr=open(os.path.join(work, "plant.log"), "w"),
    )
    daemon = subprocess.Popen(
        [
            os.path.join(BIN, "armd"),
            "--instance", INSTANCE,
            "--config", armd_cfg,
            "--mode", "fast",
            "--controller", "hold",
            "--record", rec_dir,
            "--duration", "0.55",
        ],
        stderr=open(os.path.join(work, "armd.log"), "w"),
    )
    try:
        s = wait_for(lambda s: s["state"] == "running" and s["cycles"] > 20, "the daemon to run")
        q = s["q"]
        # Joint space: 0.05 rad on the first three joints in 0.2 s, from where the arm is.
        joint = os.path.join(work, "joint.csv")
        with open(joint, "w") as f:
            f.write("t,q1,q2,q3,q4,q5,q6\n")
            for t, k in smooth(0.2):
                p = [q[0] + 0.05 * k, q[1] - 0.05 * k, q[2] + 0.05 * k, q[3], q[4], q[5]]
                f.write(",".join(str(v) for v in [t, *p]) + "\n")
        first = send(joint)
        wait_for(
            lambda s: s["trajectory"]["id"] == first
            and s["trajectory"]["state"] != "executing"
            and s["controller"] == "hold",
            "the joint trajectory to end",
        )
        code, out, err = armctl("switch", "hybrid")
        if code != 0:
            sys.exit(f"make-replay-fixture: switch failed: {out}{err}")
        s = wait_for(lambda s: s["controller"] == "hybrid", "the switch to hybrid")
        # Task space: 1 cm along base x in 0.2 s, from the measured pose.
        code, out, err = armctl("model", "puma560", "--q", ",".join(repr(v) for v in s["q"]), "--json")
        if code != 0:
            sys.exit(f"make-replay-fixture: model failed: {err}")
        fk = json.loads(out)["fk"]
        x, y, z = fk[0][3], fk[1][3], fk[2][3]
        rot = [[fk[i][j] for j in range(3)] for i in range(3)]
        w = (max(0.0, 1 + rot[0][0] + rot[1][1] + rot[2][2])) ** 0.5 / 2
        qx = (max(0.0, 1 + rot[0][0] - rot[1][1] - rot[2][2])) ** 0.5 / 2
        qy = (max(0.0, 1 - rot[0][0] + rot[1][1] - rot[2][2])) ** 0.5 / 2
        qz = (max(0.0, 1 - rot[0][0] - rot[1][1] + rot[2][2])) ** 0.5 / 2
        qx = qx if rot[2][1] - rot[1][2] >= 0 else -qx
        qy = qy if rot[0][2] - rot[2][0] >= 0 else -qy
        qz = qz if rot[1][0] - rot[0][1] >= 0 else -qz
        task = os.path.join(work, "task.csv")
        with open(task, "w") as f:
            f.write("t,x,y,z,qw,qx,qy,qz\n")
            for t, k in smooth(0.2):
                f.write(",".join(str(v) for v in [t, x + 0.01 * k, y, z, w, qx, qy, qz]) + "\n")
        second = send(task)
        wait_for(
            lambda s: s["trajectory"]["id"] == second and s["trajectory"]["state"] != "executing",
            "the task trajectory to end",
        )
        if daemon.wait(timeout=60) != 0:
            sys.exit(f"make-replay-fixture: armd failed, see {work}/armd.log")
    finally:
        for p in (daemon, plant):
            if p.poll() is None:
                p.terminate()
                p.wait(timeout=10)
    files = sorted(glob.glob(os.path.join(rec_dir, "*.mcap")))
    if len(files) != 1:
        sys.exit(f"make-replay-fixture: expected one recording in {rec_dir}, found {files}")
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    shutil.copyfile(files[0], OUT)
    print(f"{OUT}: {os.path.getsize(OUT)} bytes")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()
