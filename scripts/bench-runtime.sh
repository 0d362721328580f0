#!/usr/bin/env bash
# Wake-up latency and deadline misses of armd's loop against cyclictest, measured CONCURRENTLY
# (a benchmark, not a test; docs/runtime.md "Figures" and the README quote its summary line).
#
# Each pair is two runs of DURATION seconds. In the first the loop runs on CPU 1 and the plant
# (step thread), armd's housekeeping threads and cyclictest on CPU 0; in the second the CPUs
# are swapped. In each run armd-plant + armd (realtime, defaults otherwise: SCHED_FIFO 80 loop,
# SCHED_FIFO 70 plant, mlockall, cpu_dma_latency 0) and `cyclictest -m -p 80 -t 1 -i 1000` on
# the other CPU start together and run for the same DURATION. Per run it compares
#   * wake-up latency p99: armd's loop (status `timing.wake_latency_us.p99`) / cyclictest's;
#   * deadline misses: armd's (periods without a cycle) against cyclictest's periods missed,
#     sum of floor(latency / 1 ms) over its samples (cyclictest, like armd, skips the deadlines
#     already past after a late wake-up), and cyclictest's wake-ups later than one period;
#   * plant losses (armd re-anchors) against cyclictest's wake-ups later than the plant-loss
#     threshold (loop.plant_lost_after periods) on the plant's CPU.
# The VM stalls each CPU on its own, so a second cyclictest runs on the LOOP's CPU, one
# priority below the loop (79: it never delays the loop, and the loop delays it by at most one
# cycle, tens of us), and armd's deadline misses are also compared with that CPU's missed
# periods: the same CPU over the same seconds (as scripts/soak.sh does).
# It prints one line per run on stderr and ONE summary line on stdout: medians over all runs
# and the spread (min-max) of the ratios.
#
# Needs root (or CAP_SYS_NICE + CAP_IPC_LOCK and the udev rule) and cyclictest: it installs
# rt-tests with apt-get when cyclictest is missing and it runs as root. Only meaningful on an
# otherwise idle machine: the summary line states the load average and whether a compiler ran.
# Usage: scripts/bench-runtime.sh [PAIRS, default 5] [DURATION s, default 30]
#        CONTROLLER=joint scripts/bench-runtime.sh ...   (default: hold, the daemon's default)
set -euo pipefail
cd "$(dirname "$0")/.."
PAIRS="${1:-5}"
DUR="${2:-30}"
CONTROLLER="${CONTROLLER:-hold}"
PLANT_LOST_AFTER="${PLANT_LOST_AFTER:-20}"
B=target/release
cargo build --release --quiet --bins -p armd-daemon -p armd-plant -p armctl
if ! command -v cyclictest >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "bench-runtime: cyclictest missing: apt-get install rt-tests" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq rt-tests >&2
  else
    echo "bench-runtime: cyclictest missing (apt-get install rt-tests)" >&2
    exit 1
  fi
fi
tmp="$(mktemp -d)"
PIDS=""
cleanup() { for p in $PIDS; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"; }
trap cleanup EXIT
load_start="$(cut -d' ' -f1 /proc/loadavg)"
busy_start="$(pgrep -cx 'rustc|cc1.*|ld' || true)"

run=0
for pair in $(seq 1 "$PAIRS"); do
  for loop_cpu in 1 0; do
    other=$((1 - loop_cpu))
    run=$((run + 1))
    d="$tmp/run$run"
    mkdir -p "$d"
    inst="bench$$r$run"
    printf 'instance = "%s"\n[rt]\ncpu = %d\n' "$inst" "$other" > "$d/plant.toml"
    printf 'instance = "%s"\ncontroller = "%s"\n[loop]\nplant_lost_after = %d\n[rt]\ncpu = %d\nhousekeeping_cpu = %d\n' \
      "$inst" "$CONTROLLER" "$PLANT_LOST_AFTER" "$loop_cpu" "$other" > "$d/armd.toml"
    "$B/armd-plant" --config "$d/plant.toml" 2> "$d/plant.log" & PLANT=$!; PIDS="$PIDS $PLANT"
    "$B/armd" --config "$d/armd.toml" --mode realtime 2> "$d/armd.log" & ARMD=$!; PIDS="$PIDS $ARMD"
    # Wait until the loop runs on the plant's states, then measure both for DUR seconds.
    for _ in $(seq 1 100); do
      if "$B/armctl" --instance "$inst" status --json 2>/dev/null | grep -q '"state":"running"'; then break; fi
      sleep 0.1
    done
    cyclictest -m -q -p 80 -a "$other" -t 1 -i 1000 -D "${DUR}s" -h 100000 > "$d/cyclictest.txt" &
    CT=$!; PIDS="$PIDS $CT"
    cyclictest -m -q -p 79 -a "$loop_cpu" -t 1 -i 1000 -D "${DUR}s" -h 100000 > "$d/cyclictest_loop_cpu.txt" &
    CTL=$!; PIDS="$PIDS $CTL"
    "$B/armctl" --instance "$inst" status --json > "$d/status0.json"
    wait "$CT"; wait "$CTL"
    "$B/armctl" --instance "$inst" status --json > "$d/status.json"
    kill -TERM "$ARMD"; wait "$ARMD" || true
    kill -TERM "$PLANT"; wait "$PLANT" || true
    PIDS=""
    echo "$loop_cpu" > "$d/loop_cpu"
  done
done
load_end="$(cut -d' ' -f1 /proc/loadavg)"
busy_end="$(pgrep -cx 'rustc|cc1.*|ld' || true)"

python3 - "$tmp" "$run" "$DUR" "$PLANT_LOST_AFTER" "$CONTROLLER" "$load_start" "$load_end" \
  "$busy_start" "$busy_end" <<'PY'
import json, statistics, sys, pathlib
tmp, runs, dur, lost_after, controller = pathlib.Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3], int(sys.argv[4]), sys.argv[5]
load0, load1, busy0, busy1 = sys.argv[6:10]

def cyclictest(path):
    hist, mx, overflows = [], 0, 0
    for line in path.read_text().splitlines():
        if line.startswith("# Max Latencies:"):
            mx = int(line.split(":")[1].split()[0])
        elif line.startswith("# Histogram Overflows:"):
            overflows = int(line.split(":")[1].split()[0])
        elif line and not line.startswith("#"):
            us, n = line.split()[:2]
            if int(n):
                hist.append((int(us), int(n)))
    total = sum(n for _, n in hist) + overflows
    def pct(p):
        acc = 0
        for us, n in hist:
            acc += n
            if acc >= p * total:
                return us
        return mx
    late = sum(n for us, n in hist if us > 1000) + overflows
    missed = sum(n * (us // 1000) for us, n in hist) + overflows * (mx // 1000)
    stalls = sum(n for us, n in hist if us > lost_after * 1000) + overflows
    return {"p50": pct(0.5), "p99": pct(0.99), "p999": pct(0.999), "max": mx, "samples": total,
            "late": late, "missed": missed, "stalls": stalls}

rows = []
for i in range(1, runs + 1):
    d = tmp / f"run{i}"
    ct = cyclictest(d / "cyclictest.txt")
    ctl = cyclictest(d / "cyclictest_loop_cpu.txt")
    st, st0 = json.loads((d / "status.json").read_text()), json.loads((d / "status0.json").read_text())
    t, t0 = st["timing"], st0["timing"]
    w = t["wake_latency_us"]
    r = {"loop_cpu": int((d / "loop_cpu").read_text()), "ct": ct, "ctl": ctl, "armd_p99": w["p99"], "armd_p50": w["p50"],
         "armd_p999": w["p999"], "armd_max": w["max"],
         "misses": t["deadline_misses"] - t0["deadline_misses"],
         "missing": t["missing_samples"] - t0["missing_samples"],
         "reanchors": st["reanchors"] - st0["reanchors"], "rt": st["rt_active"], "faults": st["faults"]}
    r["ratio"] = r["armd_p99"] / max(ct["p99"], 1)
    rows.append(r)
    print(f"run {i}: loop CPU {r['loop_cpu']}, cyclictest CPU {1 - r['loop_cpu']}: wake us p50/p99/p99.9/max "
          f"armd {r['armd_p50']:.0f}/{r['armd_p99']:.0f}/{r['armd_p999']:.0f}/{r['armd_max']:.0f}, "
          f"cyclictest {ct['p50']}/{ct['p99']}/{ct['p999']}/{ct['max']} ({ct['samples']} samples); "
          f"p99 ratio {r['ratio']:.2f}; deadline misses armd {r['misses']}, cyclictest missed periods "
          f"{ct['missed']} (late wake-ups {ct['late']}), on the loop's CPU {ctl['missed']} (p99 {ctl['p99']}, "
          f"max {ctl['max']}); missing samples {r['missing']}; plant_lost "
          f"(re-anchors) {r['reanchors']}, cyclictest > {lost_after} ms {ct['stalls']}; rt_active "
          f"{r['rt']}, faults {r['faults']}", file=sys.stderr)

med = statistics.median
ratios = [r["ratio"] for r in rows]
def split(cpu):
    v = [r["ratio"] for r in rows if r["loop_cpu"] == cpu]
    return f"{med(v):.2f}" if v else "-"
mr = [r["misses"] / max(r["ct"]["missed"], 1) for r in rows]
ml = [r["misses"] / max(r["ctl"]["missed"], 1) for r in rows]
print(f"bench-runtime: {runs} runs of {dur} s ({runs // 2} pairs, loop on CPU 1 then 0, cyclictest on the other, "
      f"concurrently; controller {controller}): wake p99 armd/cyclictest median {med(ratios):.2f} "
      f"(spread {min(ratios):.2f}-{max(ratios):.2f}; loop on CPU 1 {split(1)}, CPU 0 {split(0)}); "
      f"p99 us median armd {med(r['armd_p99'] for r in rows):.0f}, cyclictest {med(r['ct']['p99'] for r in rows)}; "
      f"deadline misses per run median armd {med(r['misses'] for r in rows)}, cyclictest missed periods "
      f"{med(r['ct']['missed'] for r in rows)} (ratio median {med(mr):.2f}, spread {min(mr):.2f}-{max(mr):.2f}; "
      f"cyclictest late wake-ups {med(r['ct']['late'] for r in rows)}); against the loop's own CPU's missed periods "
      f"(cyclictest at priority 79 beside the loop) median {med(r['ctl']['missed'] for r in rows)}, ratio median "
      f"{med(ml):.2f} (spread {min(ml):.2f}-{max(ml):.2f}, total {sum(r['misses'] for r in rows)} vs "
      f"{sum(r['ctl']['missed'] for r in rows)}); plant_lost total {sum(r['reanchors'] for r in rows)} "
      f"vs cyclictest wake-ups > {lost_after} ms total {sum(r['ct']['stalls'] for r in rows)}; "
      f"missing samples total {sum(r['missing'] for r in rows)}; rt_active {all(r['rt'] for r in rows)}; "
      f"load {load0} -> {load1}, compilers running {busy0} -> {busy1}")
PY
