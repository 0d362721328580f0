#!/usr/bin/env bash
# Fast-mode speed and where the time per simulated period goes (a benchmark, not a test;
# docs/runtime.md "Fast mode"): RUNS runs (default 3) of `armd --mode fast --duration 10
# --summary` against `armd-plant` (PUMA 560, its defaults) for `hold` and `hybrid`, each with
# `perf stat` on both processes when perf is installed (CPU time, system calls and context
# switches per simulated period), then the plant's integration alone
# (`plant/examples/integrate_speed.rs`: one 1 ms period, RK4, 4 substeps). Wall time is only
# meaningful on an idle machine: the output states the load average.
# SUBSTEP=s sets the plant's RK4 substep (default 0.00025 s = 4 per period; 0.001 = 1: less
# integration work, different numerics, the digests say so).
# Usage: [SUBSTEP=s] scripts/bench-fast.sh [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS="${1:-3}"
B=target/release
cargo build --release --quiet --bins -p armd-daemon -p armd-plant --examples
tmp="$(mktemp -d)"
PIDS=""
cleanup() { for p in $PIDS; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"; }
trap cleanup EXIT
# The plant's defaults: while a fast-mode daemon drives it, its brake waits fast_brake_after
# (1 s), so a stall of the machine does not change the run.
: > "$tmp/plant.toml"
if [ -n "${SUBSTEP:-}" ]; then echo "substep = $SUBSTEP" > "$tmp/plant.toml"; fi
perf_ok=0
if command -v perf >/dev/null && perf stat -e raw_syscalls:sys_enter -- true >/dev/null 2>&1; then perf_ok=1; fi
echo "bench-fast: load $(cut -d' ' -f1-3 /proc/loadavg), compilers running $(pgrep -cx 'rustc|cc1.*|ld' || true), plant substep ${SUBSTEP:-0.00025 (default)} s"
for c in hold hybrid; do
  for i in $(seq 1 "$RUNS"); do
    inst="benchfast$$$i$c"
    "$B/armd-plant" --instance "$inst" --config "$tmp/plant.toml" 2> "$tmp/plant.log" & P=$!; PIDS="$P"
    sleep 0.3
    if [ "$perf_ok" = 1 ]; then
      perf stat -x, -e task-clock,context-switches,raw_syscalls:sys_enter -p "$P" -o "$tmp/plant.perf" & PS=$!
      sleep 0.1
      perf stat -x, -e task-clock,context-switches,raw_syscalls:sys_enter -o "$tmp/armd.perf" -- \
        "$B/armd" --instance "$inst" --mode fast --controller "$c" --duration 10 --summary > "$tmp/summary.json" 2> "$tmp/armd.log"
      kill -INT "$PS"; wait "$PS" 2>/dev/null || true
    else
      "$B/armd" --instance "$inst" --mode fast --controller "$c" --duration 10 --summary > "$tmp/summary.json" 2> "$tmp/armd.log"
      : > "$tmp/armd.perf"; : > "$tmp/plant.perf"
    fi
    kill "$P"; wait "$P" 2>/dev/null || true; PIDS=""
    python3 - "$c" "$tmp" <<'PY'
import json, sys, pathlib
c, tmp = sys.argv[1], pathlib.Path(sys.argv[2])
d = json.loads((tmp / "summary.json").read_text().splitlines()[-1])
def rd(p):
    r = {}
    for l in p.read_text().splitlines():
        f = l.strip().split(",")
        if len(f) > 3 and f[0][:1].isdigit():
            r[f[2]] = float(f[0])
    return r
a, p, n = rd(tmp / "armd.perf"), rd(tmp / "plant.perf"), d["cycles"]
line = (f"{c}: {d['wall_time_s']:.3f} s wall = {d['real_time_factor']:.1f}x real time, digest {d['state_digest']}"
        f" (missing samples {d['missing_samples']}); {d['wall_time_s'] * 1e6 / n:.1f} us per period, of which the daemon's"
        f" cycle p50 {d['cycle_us']['p50']:.0f} us (controller {d['compute_us']['p50']:.0f} us; 1 us bins, upper edges),"
        f" the rest the wait for the plant's answer")
if a and p:
    line += (f"; per simulated period: armd {a['task-clock'] * 1e3 / n:.1f} us CPU, {a['raw_syscalls:sys_enter'] / n:.1f} system calls, "
             f"{a['context-switches'] / n:.2f} context switches; plant {p['task-clock'] * 1e3 / n:.1f} us CPU, "
             f"{p['raw_syscalls:sys_enter'] / n:.1f} system calls, {p['context-switches'] / n:.2f} context switches")
print(line)
PY
  done
done
echo "plant integration alone: $("$B/examples/integrate_speed")"
