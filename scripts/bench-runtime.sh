#!/usr/bin/env bash
# Runtime figures for docs/runtime.md (a benchmark, not a test):
#  1. wake-up latency of cyclictest (baseline) and of armd's loop in realtime mode with the
#     plant running, same priority, same CPU, same session, one after the other;
#  2. armd's compute time per cycle (wake-up to command published) with the PUMA 560 `joint`
#     controller, from the same run;
#  3. fast-mode speed: 10 s of simulated time, PUMA 560, `joint` controller.
# Needs root (or CAP_SYS_NICE + CAP_IPC_LOCK) and cyclictest (apt-get install rt-tests).
# Usage: scripts/bench-runtime.sh [seconds per realtime run, default 30]
set -euo pipefail
cd "$(dirname "$0")/.."
DUR="${1:-30}"
PRIO=80
CPU=1
B=target/release
cargo build --release --quiet --bins -p armd-daemon -p armd-plant -p armctl
command -v cyclictest >/dev/null || { echo "bench-runtime: cyclictest missing (apt-get install rt-tests)" >&2; exit 1; }
tmp="$(mktemp -d)"
cleanup() { for p in ${PIDS:-}; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"; }
trap cleanup EXIT

echo "== cyclictest: SCHED_FIFO $PRIO, CPU $CPU, 1 ms, ${DUR} s" >&2
cyclictest -m -q -p "$PRIO" -a "$CPU" -t 1 -i 1000 -l "$((DUR * 1000))" -h 20000 > "$tmp/cyclictest.txt"

echo "== armd realtime + plant, joint controller, ${DUR} s" >&2
inst="bench$$"
"$B/armd-plant" --instance "$inst" 2> "$tmp/plant.log" & PIDS="$!"
sleep 0.3
"$B/armd" --instance "$inst" --mode realtime --controller joint 2> "$tmp/armd.log" & ARMD=$!; PIDS="$PIDS $ARMD"
sleep "$DUR"
"$B/armctl" --instance "$inst" status --json > "$tmp/status.json"
kill -TERM "$ARMD"; wait "$ARMD" || true

echo "== fast mode: 10 s simulated" >&2
inst2="benchf$$"
"$B/armd-plant" --instance "$inst2" 2> "$tmp/plantf.log" & PF=$!; PIDS="$PIDS $PF"
sleep 0.3
"$B/armd" --instance "$inst2" --mode fast --controller joint --duration 10 --summary > "$tmp/fast.json" 2> "$tmp/armdf.log"
kill -TERM "$PF" || true

python3 - "$tmp" <<'PY'
import json, sys, pathlib
tmp = pathlib.Path(sys.argv[1])
hist, mx = [], None
for line in (tmp / "cyclictest.txt").read_text().splitlines():
    if line.startswith("# Max Latencies:"):
        mx = int(line.split(":")[1].split()[0])
    elif line and not line.startswith("#"):
        us, n = line.split()[:2]
        hist.append((int(us), int(n)))
total = sum(n for _, n in hist)
def pct(p):
    acc = 0
    for us, n in hist:
        acc += n
        if acc >= p * total:
            return us
    return mx
ct = {"p50": pct(0.5), "p99": pct(0.99), "p999": pct(0.999), "max": mx, "samples": total}
st = json.loads((tmp / "status.json").read_text())
fast = json.loads((tmp / "fast.json").read_text().splitlines()[-1])
w, c, t = st["timing"]["wake_latency_us"], st["timing"]["compute_us"], st["timing"]
print("| wake-up latency, us | p50 | p99 | p99.9 | max | samples |")
print("|---|---|---|---|---|---|")
print(f"| cyclictest (FIFO 80, CPU 1) | {ct['p50']} | {ct['p99']} | {ct['p999']} | {ct['max']} | {ct['samples']} |")
print(f"| armd loop, realtime + plant | {w['p50']:.0f} | {w['p99']:.0f} | {w['p999']:.0f} | {w['max']:.0f} | {st['cycles']} |")
print()
print(f"armd p99 / cyclictest p99 = {w['p99'] / max(ct['p99'], 1):.2f}")
y = st["timing"]["cycle_us"]
print(f"compute per cycle (joint controller: checks, controller, guard, record), us: p50 {c['p50']:.1f}, p99 {c['p99']:.1f}, max {c['max']:.1f}")
print(f"whole cycle (wake-up to command published, with iceoryx2 receive/publish/notify), us: p50 {y['p50']:.1f}, p99 {y['p99']:.1f}, max {y['max']:.1f}")
print(f"deadline misses {t['deadline_misses']}, missing samples {t['missing_samples']}, skipped {t['skipped_samples']}, rt_active {st['rt_active']}")
print(f"fast mode: {fast['loop_time_s']:.1f} s simulated in {fast['wall_time_s']:.3f} s wall = {fast['real_time_factor']:.0f}x real time ({fast['cycles']} cycles)")
PY
