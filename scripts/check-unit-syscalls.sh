#!/usr/bin/env bash
# Do the units' SystemCallFilter= sets admit every system call armd and armd-plant make?
#
# A filter that is too narrow kills the service with SIGSYS (or fails a call with EPERM) the
# first time it takes the missing path, in production, with an arm attached. This runs the
# README's main job (`armctl demo`: start, plant link, SCHED_FIFO set-up, memory locking, the
# CPU idle-latency request, a trajectory, recording, status readers, SIGTERM shutdown) with
# both processes under strace, and checks every system call they made against the allow list
# of their unit, expanded by `systemd-analyze syscall-filter` (groups nested in groups
# included, `~` deny lines subtracted).
#
# Usage: scripts/check-unit-syscalls.sh [target-dir/profile]   (default target/debug)
set -euo pipefail
cd "$(dirname "$0")/.."
bin_dir="$(realpath "${1:-target/debug}")"
for b in armd armd-plant armctl; do
  [ -x "$bin_dir/$b" ] || { echo "check-unit-syscalls: $bin_dir/$b missing; run cargo build --workspace --bins" >&2; exit 1; }
done
command -v strace >/dev/null || { echo "check-unit-syscalls: strace missing (apt-get install strace)" >&2; exit 1; }

tmp="$(mktemp -d)"
trap '[ -n "${KEEP:-}" ] || rm -rf "$tmp"' EXIT

# armctl demo starts the armd and armd-plant next to its own executable: put wrappers there
# that run the real binaries under strace.
mkdir -p "$tmp/bin" "$tmp/trace"
cp "$bin_dir/armctl" "$tmp/bin/armctl"
# strace blocks fatal signals while it runs a command (-I3), so the wrapper passes the demo's
# SIGTERM on to the traced binary itself: the shutdown path is traced too.
for b in armd armd-plant; do
  cat > "$tmp/bin/$b" <<WRAPPER
#!/usr/bin/env bash
strace -f -qq -o "$tmp/trace/$b.trace" "$bin_dir/$b" "\$@" &
tracer=\$!
trap 'pkill -TERM -P \$tracer' TERM INT
# wait returns early when the trap runs; the last wait gives strace's (= the binary's) status.
while kill -0 \$tracer 2>/dev/null; do wait \$tracer; done
wait \$tracer
WRAPPER
  chmod +x "$tmp/bin/$b"
done
# Under strace everything is several times slower; on a loaded machine the demo's 30 s wait
# for the daemon's first answer has run out once: one more try before failing.
demo_ok=""
for attempt in 1 2; do
  rm -rf "$tmp/trace"/* "$tmp/out"
  if "$tmp/bin/armctl" demo --instance "syscalls$$-$attempt" --out "$tmp/out" > "$tmp/demo.log" 2>&1; then
    demo_ok=1
    break
  fi
  echo "check-unit-syscalls: the demo failed under strace (attempt $attempt):" >&2
  tail -5 "$tmp/demo.log" >&2
done
[ -n "$demo_ok" ] || exit 1

# Every name in a group, recursively.
expand() {
  local tok
  for tok in "$@"; do
    case "$tok" in
      @*) expand $(systemd-analyze syscall-filter "$tok" | tail -n +2 | grep -v '^ *#' | tr -d ' ') ;;
      *) echo "$tok" ;;
    esac
  done
}

# The allow list of a unit: union of the allow lines minus the union of the `~` lines.
allowed_by() {
  local unit="$1" allow=() deny=() line
  while IFS= read -r line; do
    line="${line#SystemCallFilter=}"
    if [[ "$line" == "~"* ]]; then
      read -r -a words <<< "${line#\~}"; deny+=("${words[@]}")
    else
      read -r -a words <<< "$line"; allow+=("${words[@]}")
    fi
  done < <(grep '^SystemCallFilter=' "systemd/$unit")
  [ ${#allow[@]} -gt 0 ] || { echo "check-unit-syscalls: systemd/$unit has no SystemCallFilter= allow list" >&2; exit 1; }
  comm -23 <(expand "${allow[@]}" | sort -u) <(expand "${deny[@]+"${deny[@]}"}" | sort -u)
}

status=0
for pair in armd:armd.service armd-plant:armd-plant.service; do
  bin="${pair%%:*}" unit="${pair#*:}"
  trace="$tmp/trace/$bin.trace"
  [ -s "$trace" ] || { echo "check-unit-syscalls: no trace of $bin" >&2; exit 1; }
  # strace lines: "PID name(args) = ret", "PID <... name resumed>", "PID +++ exited", signals.
  sed -n 's/^[0-9]\+ \+\([a-z_0-9]\+\)(.*/\1/p; s/^[0-9]\+ \+<\.\.\. \([a-z_0-9]\+\) resumed>.*/\1/p' "$trace" \
    | sort -u > "$tmp/$bin.used"
  allowed_by "$unit" > "$tmp/$bin.allowed"
  # execve is the wrapper's exec of the binary (systemd makes it before the filter applies);
  # restart_syscall is the kernel's, after a stop by the tracer.
  missing="$(comm -23 "$tmp/$bin.used" "$tmp/$bin.allowed" | grep -vx -e execve -e restart_syscall || true)"
  used="$(wc -l < "$tmp/$bin.used")"
  if [ -n "$missing" ]; then
    echo "check-unit-syscalls: $bin made system calls that systemd/$unit does not allow: $(echo $missing)" >&2
    status=1
  else
    echo "check-unit-syscalls: $bin: all $used system calls made are allowed by systemd/$unit"
  fi
done
exit $status
