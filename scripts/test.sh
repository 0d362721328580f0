#!/usr/bin/env bash
# The project's test command (README). Builds the binaries the process tests start, runs every
# Rust test in the workspace, then the Python MCAP interop tests.
#
# The Python tests run in a virtual environment of their own under target/python-venv, created
# and filled from PyPI on first use (mcap, mcap-ros2-support, pytest, and Pinocchio (`pin`) with
# numpy for the URDF check); later runs reuse it and
# need no network. `cargo clean` removes it with the build outputs.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --workspace --bins

# The process tests' IPC root on a RAM file system. Run as root, armd's processes use
# /run/armd-0/iceoryx2 (docs/runtime.md "The private IPC root"), whose shared memory is
# file-backed: where /run is a disk file system (ext4 on this project's VM) writeback and
# journal commits under a busy suite stalled a SCHED_FIFO loop for 133 ms (runtime_freerun
# drifted). A real-time host has /run on tmpfs; give the tests the same.
if [ "$(id -u)" = 0 ] && [ "$(stat -f -c %T /run)" != tmpfs ]; then
  mkdir -p /run/armd-0
  if [ "$(stat -f -c %T /run/armd-0)" != tmpfs ]; then
    # No size limit beyond tmpfs's default (half the RAM): protocol_large writes 2 GB of points
    # into one request's shared memory, which a 1 GB tmpfs ended with SIGBUS.
    mount -t tmpfs -o mode=0700 armd-ipc /run/armd-0
    echo "scripts/test.sh: /run is not tmpfs here; mounted a tmpfs on /run/armd-0 for the tests' IPC root" >&2
  fi
fi

cargo test --workspace

venv=target/python-venv
py="$venv/bin/python"
if ! "$py" -c 'import mcap, mcap_ros2, pytest, pinocchio, numpy' 2>/dev/null; then
  echo "scripts/test.sh: setting up the Python test environment in $venv (first use)" >&2
  rm -rf "$venv"
  if ! python3 -m venv "$venv"; then
    echo "scripts/test.sh: python3 -m venv failed; install the python3-venv package" >&2
    exit 1
  fi
  "$py" -m pip install -q --disable-pip-version-check mcap mcap-ros2-support pytest pin numpy
fi
"$py" -m pytest -q tests/python tests/reference
