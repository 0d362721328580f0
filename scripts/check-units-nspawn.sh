#!/usr/bin/env bash
# The README's "Running as a service" section, end to end, under a real systemd: a Debian
# bookworm tree (debootstrap, cached in $ROOTFS_CACHE) booted with systemd-nspawn, the binaries,
# configuration and units installed as the README says, then checks of what the units promise:
# both services active under their sandboxing, the exposure score, the operator's `armctl
# status`, an outsider refused, recordings 0640, a clean stop and restart.
#
# Not part of CI (it downloads a Debian tree and boots a container: minutes, and a host that
# can run systemd-nspawn); run by hand, as root:
#   scripts/check-units-nspawn.sh [target-dir/profile]   (default target/debug)
# Needs: debootstrap, systemd-container (apt-get install debootstrap systemd-container).
set -euo pipefail
cd "$(dirname "$0")/.."
bin_dir="$(realpath "${1:-target/debug}")"
cache="${ROOTFS_CACHE:-/var/cache/armd-nspawn/bookworm}"
[ "$(id -u)" = 0 ] || { echo "check-units-nspawn: must run as root" >&2; exit 1; }
for t in debootstrap systemd-nspawn nsenter; do
  command -v "$t" >/dev/null || { echo "check-units-nspawn: $t missing (apt-get install debootstrap systemd-container)" >&2; exit 1; }
done
for b in armd armd-plant armctl; do
  [ -x "$bin_dir/$b" ] || { echo "check-units-nspawn: $bin_dir/$b missing; run cargo build --workspace --bins" >&2; exit 1; }
done

if [ ! -x "$cache/bin/bash" ]; then
  echo "check-units-nspawn: building a Debian tree in $cache (once)"
  mkdir -p "$cache"
  debootstrap --variant=minbase --include=systemd,systemd-sysv,dbus,procps \
    bookworm "$cache" http://deb.debian.org/debian > /dev/null
fi
root="$(mktemp -d /var/tmp/armd-nspawn.XXXXXX)"
machine="armd-units-$$"
nspawn_pid=""
cleanup() {
  if [ -n "$nspawn_pid" ] && kill -0 "$nspawn_pid" 2>/dev/null; then
    kill -TERM "$nspawn_pid" 2>/dev/null || true
    wait "$nspawn_pid" 2>/dev/null || true
  fi
  [ -n "${KEEP:-}" ] || rm -rf "$root"
}
trap cleanup EXIT
cp -a "$cache/." "$root/"

# The README's install steps, in the tree.
install -m 755 "$bin_dir"/{armd,armd-plant,armctl} "$root/usr/local/bin/"
chroot "$root" useradd --system --no-create-home --shell /usr/sbin/nologin armd
install -d "$root/etc/armd"
install -m 644 systemd/armd.toml systemd/plant.toml "$root/etc/armd/"
install -m 644 systemd/armd.service systemd/armd-plant.service "$root/etc/systemd/system/"
chroot "$root" systemctl enable armd-plant.service armd.service > /dev/null 2>&1
# An operator in group armd and a local user outside it.
chroot "$root" useradd -m -G armd operator1
chroot "$root" useradd -m outsider1

log="$root.console.log"
systemd-nspawn -D "$root" -b --register=no --keep-unit -M "$machine" \
  --capability=CAP_SYS_NICE,CAP_IPC_LOCK > "$log" 2>&1 &
nspawn_pid=$!
init=""
for _ in $(seq 100); do
  init="$(pgrep -P "$nspawn_pid" | head -1 || true)"
  [ -n "$init" ] && nsenter -t "$init" -a systemctl is-system-running --wait > /dev/null 2>&1 && break
  sleep 0.3
done
[ -n "$init" ] || { echo "check-units-nspawn: the container did not boot; console in $log" >&2; exit 1; }
in_ct() { nsenter -t "$init" -a "$@"; }

failed=0
check() { # check LABEL COMMAND...: prints ok/FAIL and the command's output on failure
  local label="$1"; shift
  local out
  if out="$("$@" 2>&1)"; then
    echo "ok   $label"
  else
    echo "FAIL $label"; echo "$out" | sed 's/^/     /'
    failed=$((failed + 1))
  fi
}

wait_running() {
  for _ in $(seq 100); do
    in_ct runuser -u armd -- armctl status --json --timeout 0.5 2>/dev/null | grep -q '"state":"running"' && return 0
    sleep 0.2
  done
  return 1
}

check "armd-plant.service active" in_ct systemctl is-active armd-plant.service
check "armd.service active" in_ct systemctl is-active armd.service
check "the loop runs (status as the service user)" wait_running
check "exposure score of armd.service <= 3.0" in_ct systemd-analyze security --threshold=30 armd.service
check "exposure score of armd-plant.service <= 3.0" in_ct systemd-analyze security --threshold=30 armd-plant.service
check "root's armctl status (the README's last command)" in_ct armctl status
check "an operator in group armd: armctl status" in_ct runuser -u operator1 -- armctl status
outsider_refused() { ! in_ct runuser -u outsider1 -- armctl status --timeout 1; }
check "a user outside group armd is refused" outsider_refused
recording_mode() {
  in_ct runuser -u armd -- armctl record start --dir /var/lib/armd/recordings > /dev/null || return 1
  sleep 1
  in_ct runuser -u armd -- armctl record stop > /dev/null || return 1
  local f
  f="$(in_ct find /var/lib/armd/recordings -name '*.mcap' | head -1)"
  [ -n "$f" ] || { echo "no recording in /var/lib/armd/recordings"; return 1; }
  local mode
  mode="$(in_ct stat -c %a "$f")"
  [ "$mode" = 640 ] || { echo "$f has mode $mode, not 640"; return 1; }
}
check "a recording is written 0640 under /var/lib/armd" recording_mode
stop_start() {
  in_ct systemctl stop armd.service || return 1
  in_ct systemctl is-active armd.service && return 1
  in_ct journalctl -u armd.service -o cat | grep -q "termination requested: holding and stopping" || return 1
  in_ct systemctl start armd.service || return 1
  wait_running
}
check "systemctl stop holds and exits; start runs again" stop_start
no_sigsys() { ! in_ct journalctl -o cat | grep -i -e "SIGSYS" -e "bad system call"; }
check "no process killed by the system-call filter" no_sigsys

echo
if [ $failed -gt 0 ]; then
  echo "check-units-nspawn: $failed check(s) failed (console: $log; KEEP=1 keeps the tree)" >&2
  exit 1
fi
echo "check-units-nspawn: every check passed"
rm -f "$log"
