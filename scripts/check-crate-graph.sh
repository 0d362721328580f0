#!/usr/bin/env bash
# The crate graph is core <- ipc <- {daemon, plant, client} with no edges among the three
# processes (docs/architecture.md). Exits 1 naming every forbidden edge.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
forbid() { # package, forbidden dependency...
  local pkg=$1; shift
  local tree
  tree=$(cargo tree -p "$pkg" -e normal --prefix none --locked)
  for dep in "$@"; do
    if grep -q "^$dep v" <<<"$tree"; then
      echo "check-crate-graph: $pkg depends on $dep" >&2
      status=1
    fi
  done
}
forbid armctl armd-daemon armd-plant
forbid armd-daemon armd-plant armctl
forbid armd-plant armd-daemon armctl
forbid armd-ipc armd-daemon armd-plant armctl
forbid armd-core armd-ipc armd-daemon armd-plant armctl
[ $status -eq 0 ] && echo "check-crate-graph: core <- ipc <- {armd, armd-plant, armctl}, no edges among the three"
exit $status
