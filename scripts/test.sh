#!/usr/bin/env bash
# The project's test command (README). Builds the binaries the process tests start, runs every
# Rust test in the workspace, then the Python MCAP interop test.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --workspace --bins
cargo test --workspace
if python3 -c 'import mcap, mcap_ros2, pytest' 2>/dev/null; then
  python3 -m pytest -q tests/python tests/reference
else
  echo "scripts/test.sh: python packages mcap, mcap-ros2-support and pytest are missing; run: python3 -m pip install mcap mcap-ros2-support pytest" >&2
  exit 1
fi
