#!/usr/bin/env bash
# systemd-analyze verify on the unit files, with ExecStart pointing at this build's binaries
# (verify checks that the executables exist). Usage: scripts/verify-units.sh [target-dir/profile]
set -euo pipefail
cd "$(dirname "$0")/.."
bin_dir="$(realpath "${1:-target/debug}")"
for b in armd armd-plant; do
  [ -x "$bin_dir/$b" ] || { echo "verify-units: $bin_dir/$b missing; run cargo build --workspace --bins" >&2; exit 1; }
done
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for unit in armd.service armd-plant.service; do
  sed -e "s#/usr/local/bin/#$bin_dir/#g" "systemd/$unit" > "$tmp/$unit"
done
# The units run as user armd; verify needs it to exist only for User= lookups it does not do.
systemd-analyze verify "$tmp/armd.service" "$tmp/armd-plant.service"
# The exposure score of each unit (0 = locked down, 10 = unprotected; issue 17 asks for 3.0 or
# better): --threshold is in tenths and makes the command fail above it.
for unit in armd.service armd-plant.service; do
  score="$(systemd-analyze security --offline=yes --threshold=30 "$tmp/$unit" 2>&1 | tail -1)" || {
    echo "verify-units: systemd/$unit is above the exposure threshold 3.0: $score" >&2
    exit 1
  }
  echo "verify-units: systemd/$unit ${score#→ }"
done
echo "verify-units: ok"
