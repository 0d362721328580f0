#!/usr/bin/env bash
# Soak: armd-plant + armd in realtime with defaults and recording on, a client driving a looping
# joint trajectory with preemptions, hold/resume and controller switches, and cyclictest on the
# plant's CPU (CPU 0) and on the loop's CPU (CPU 1, one priority below the loop) at the same
# time, for MINUTES (default 60). Then it reports, as a figures
# block for docs/runtime.md ("Soak"): cycles, deadline misses, wake-up p99/p99.9/max, missing
# samples, plant_lost events (re-anchors), recorder drops, RSS of both processes at start (5 s),
# after the first minute and at the end, the recording's size, `armctl replay --verify`, the
# machine's own stalls (cyclictest wake-ups later than one period and later than the plant-loss
# threshold), and PASS/FAIL against the issue's criteria: RSS growth after the first minute
# under 1 MB (both processes), zero recorder drops, plant losses within the stalls over the
# threshold (CPU 0) and deadline misses within cyclictest's missed periods on the loop's own
# CPU, verify OK.
# Needs root (SCHED_FIFO, mlockall, /dev/cpu_dma_latency) and cyclictest (installed with
# apt-get install rt-tests when missing and running as root).
# Usage: scripts/soak.sh [MINUTES, default 60]   (fractions allowed: 0.5 = 30 s)
#        OUT=dir keeps the recording and logs there (default: a temporary directory, removed).
set -euo pipefail
cd "$(dirname "$0")/.."
MINUTES="${1:-60}"
SECS="$(python3 -c "import sys; print(max(10, round(float(sys.argv[1]) * 60)))" "$MINUTES")"
B=target/release
cargo build --release --quiet --bins -p armd-daemon -p armd-plant -p armctl
# The plant-loss threshold the daemon runs with (its defaults), in cycles of 1 ms.
PLANT_LOST_AFTER="$("$B/armd" --print-default-config | awk '$1 == "plant_lost_after" {print $3}')"
if ! command -v cyclictest >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "soak: cyclictest missing: apt-get install rt-tests" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq rt-tests >&2
  else
    echo "soak: cyclictest missing (apt-get install rt-tests)" >&2
    exit 1
  fi
fi
if [ -n "${OUT:-}" ]; then mkdir -p "$OUT"; tmp="$(realpath "$OUT")"; keep=1; else tmp="$(mktemp -d)"; keep=0; fi
PIDS=""
cleanup() {
  for p in $PIDS; do kill "$p" 2>/dev/null || true; done
  if [ "$keep" = 0 ]; then rm -rf "$tmp"; fi
}
trap cleanup EXIT
inst="soak$$"
C() { "$B/armctl" --instance "$inst" "$@"; }
rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status"; }

# The looping trajectory: joints 1 and 2 of the PUMA 560 0.3 rad out from Corke's qn and back
# in 3 s, at rest at both ends (it starts at qn; from anywhere else the validator plans an
# approach).
python3 - "$tmp/loop.csv" <<'PY'
import math, sys
q0 = [0.0, math.pi / 4, -math.pi, 0.0, math.pi / 4, 0.0]
with open(sys.argv[1], "w") as f:
    f.write("t," + ",".join(f"q{i+1}" for i in range(6)) + "\n")
    for k in range(31):
        t = k * 0.1
        s = 0.5 - 0.5 * math.cos(2 * math.pi * t / 3.0)   # 0 -> 1 -> 0, at rest at the ends
        q = list(q0)
        q[0] += 0.3 * s
        q[1] += 0.3 * s
        f.write(f"{t:.3f}," + ",".join(f"{v:.9f}" for v in q) + "\n")
PY

mkdir -p "$tmp/rec"
load_start="$(cut -d' ' -f1 /proc/loadavg)"
busy_start="$(pgrep -cx 'rustc|cc1.*|ld' || true)"
"$B/armd-plant" --instance "$inst" 2> "$tmp/plant.log" & PLANT=$!; PIDS="$PIDS $PLANT"
"$B/armd" --instance "$inst" --mode realtime --record "$tmp/rec" 2> "$tmp/armd.log" & ARMD=$!; PIDS="$PIDS $ARMD"
for _ in $(seq 1 100); do
  if C status --json 2>/dev/null | grep -q '"state":"running"'; then break; fi
  sleep 0.1
done
start_ns="$(date +%s%N)"
cyclictest -m -q -p 80 -a 0 -t 1 -i 1000 -D "${SECS}s" -h 100000 > "$tmp/cyclictest.txt" &
CT=$!; PIDS="$PIDS $CT"
# The loop's own CPU (1, the default rt.cpu) has stalls of its own, not those of CPU 0: a second
# cyclictest measures them, one priority below the loop (79 < 80) so that it never delays the
# loop; a loop cycle that delays it (tens of us) cannot turn into a missed 1 ms period.
cyclictest -m -q -p 79 -a 1 -t 1 -i 1000 -D "${SECS}s" -h 100000 > "$tmp/cyclictest_loop_cpu.txt" &
CTL=$!; PIDS="$PIDS $CTL"

elapsed() { echo $(( ($(date +%s%N) - start_ns) / 1000000000 )); }
sleep 5
rss_plant_start="$(rss_kb "$PLANT")"; rss_armd_start="$(rss_kb "$ARMD")"
rss_plant_1m=""; rss_armd_1m=""
client_errors=0; steps=0
# The client: one round is about 10 s; every command's failure is counted, never fatal.
ok() { if ! "$@" > /dev/null 2>> "$tmp/client.log"; then client_errors=$((client_errors + 1)); fi; steps=$((steps + 1)); }
round=0
while [ "$(elapsed)" -lt "$((SECS - 12))" ]; do
  round=$((round + 1))
  ok C send "$tmp/loop.csv" --wait --timeout 30         # a full loop (hold -> joint -> hold)
  ok C send "$tmp/loop.csv"; sleep 1.0                   # preempted after 1 s by ...
  ok C send "$tmp/loop.csv"; sleep 1.0                   # ... this one, then held
  ok C hold; sleep 0.5
  ok C resume; sleep 2.5
  case $((round % 3)) in                                 # controller switches while idle
    0) ok C switch joint ;;
    1) ok C switch hybrid ;;
    2) ok C switch hold ;;
  esac
  sleep 0.5
  ok C switch hold
  if [ -z "$rss_plant_1m" ] && [ "$(elapsed)" -ge 60 ]; then
    rss_plant_1m="$(rss_kb "$PLANT")"; rss_armd_1m="$(rss_kb "$ARMD")"
  fi
done
wait "$CT" "$CTL"
C status --json > "$tmp/status.json"
rss_plant_end="$(rss_kb "$PLANT")"; rss_armd_end="$(rss_kb "$ARMD")"
: "${rss_plant_1m:=$rss_plant_start}"; : "${rss_armd_1m:=$rss_armd_start}"
kill -TERM "$ARMD"; wait "$ARMD" || true
kill -TERM "$PLANT"; wait "$PLANT" || true
PIDS=""
load_end="$(cut -d' ' -f1 /proc/loadavg)"
busy_end="$(pgrep -cx 'rustc|cc1.*|ld' || true)"
rec="$(ls "$tmp"/rec/*.mcap | head -1)"
rec_bytes="$(stat -c %s "$rec")"
if "$B/armctl" replay "$rec" --verify > "$tmp/verify.txt" 2>&1; then verify=OK; else verify="FAILED ($(tail -1 "$tmp/verify.txt"))"; fi

python3 - "$tmp" "$SECS" "$PLANT_LOST_AFTER" "$rss_plant_start" "$rss_plant_1m" "$rss_plant_end" \
  "$rss_armd_start" "$rss_armd_1m" "$rss_armd_end" "$rec_bytes" "$verify" "$client_errors" "$steps" \
  "$load_start" "$load_end" "$busy_start" "$busy_end" <<'PY'
import json, sys, pathlib
tmp = pathlib.Path(sys.argv[1])
secs, lost_after = int(sys.argv[2]), int(sys.argv[3])
ps, p1, pe, as_, a1, ae = (int(v) for v in sys.argv[4:10])
rec_bytes, verify, errors, steps = int(sys.argv[10]), sys.argv[11], int(sys.argv[12]), int(sys.argv[13])
load0, load1, busy0, busy1 = sys.argv[14:18]
def histogram(name):
    """(latency us, count) pairs, max us and overflows of one cyclictest -h run."""
    hist, mx, over = [], 0, 0
    for line in (tmp / name).read_text().splitlines():
        if line.startswith("# Max Latencies:"):
            mx = int(line.split(":")[1].split()[0])
        elif line.startswith("# Histogram Overflows:"):
            over = int(line.split(":")[1].split()[0])
        elif line and not line.startswith("#"):
            us, n = line.split()[:2]
            if int(n):
                hist.append((int(us), int(n)))
    return hist, mx, over
def missed_periods(hist, mx, over):
    # Like armd, cyclictest skips the deadlines already past after a late wake-up.
    return sum(n * (us // 1000) for us, n in hist) + over * (mx // 1000)
hist, mx, over = histogram("cyclictest.txt")
ct_late = sum(n for us, n in hist if us > 1000) + over
ct_missed = missed_periods(hist, mx, over)
ct_stalls = sum(n for us, n in hist if us > lost_after * 1000) + over
lhist, lmx, lover = histogram("cyclictest_loop_cpu.txt")
lct_late = sum(n for us, n in lhist if us > 1000) + lover
lct_missed = missed_periods(lhist, lmx, lover)
# The loop misses a deadline when its cycle ENDS after it; cyclictest has no cycle. The loop's
# CPU's missed periods had each of its wake-ups been followed by a cycle of the loop's p99
# length (a reference for the counting difference, reported, not a criterion).
cycle_p99 = json.loads((tmp / "status.json").read_text())["timing"]["cycle_us"]["p99"]
lct_missed_with_cycle = sum(n * ((us + int(round(cycle_p99))) // 1000) for us, n in lhist) + lover * ((lmx + int(round(cycle_p99))) // 1000)
st = json.loads((tmp / "status.json").read_text())
t = st["timing"]
w = t["wake_latency_us"]
plant_lost = st["reanchors"]
grow_p, grow_a = pe - p1, ae - a1
checks = {
    "RSS growth after the first minute < 1 MB": grow_p < 1024 and grow_a < 1024,
    "zero recorder drops": t["recorder_drops"] == 0,
    "plant_lost within the stalls > threshold": plant_lost <= ct_stalls,
    "deadline misses within cyclictest's missed periods on the loop's CPU": t["deadline_misses"] <= lct_missed,
    "replay --verify OK": verify == "OK",
}
print(f"soak: {secs} s ({secs / 60:.1f} min), realtime, defaults, recording on; load {load0} -> {load1}, compilers running {busy0} -> {busy1}")
print(f"  cycles                 {st['cycles']}")
print(f"  deadline misses        {t['deadline_misses']}   (cyclictest at the same time, on the loop's CPU 1: {lct_missed} missed periods, {lct_late} wake-ups > 1 ms, max {lmx} us; on CPU 0: {ct_missed} missed periods, {ct_late} wake-ups > 1 ms)")
print(f"                         (the loop's CPU's missed periods with a cycle of the loop's p99 length, {cycle_p99:.0f} us, after each wake-up: {lct_missed_with_cycle})")
print(f"  wake-up latency, us    p99 {w['p99']:.0f}, p99.9 {w['p999']:.0f}, max {w['max']:.0f}")
print(f"  missing samples        {t['missing_samples']}  (skipped {t['skipped_samples']}, duplicate {t['duplicate_samples']})")
print(f"  plant_lost events      {plant_lost}   (cyclictest wake-ups > {lost_after} ms on the plant's CPU: {ct_stalls}; max {mx} us)")
print(f"  recorder drops         {t['recorder_drops']}")
print(f"  RSS armd, kB           {as_} at 5 s, {a1} at 1 min, {ae} at the end ({grow_a:+d} after the first minute)")
print(f"  RSS armd-plant, kB     {ps} at 5 s, {p1} at 1 min, {pe} at the end ({grow_p:+d} after the first minute)")
print(f"  recording              {rec_bytes / 1e6:.1f} MB ({rec_bytes / 1e9 * 3600 / secs:.2f} GB/h)")
print(f"  replay --verify        {verify}")
print(f"  client commands        {steps}, failed {errors}; faults at the end {st['faults']}, rt_active {st['rt_active']}")
for k, v in checks.items():
    print(f"  {'PASS' if v else 'FAIL'}  {k}")
sys.exit(0 if all(checks.values()) else 1)
PY
