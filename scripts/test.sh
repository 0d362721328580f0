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
