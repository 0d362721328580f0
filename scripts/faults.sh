#!/usr/bin/env bash
# The standing fault suite (issue 17 §4): each case with its pass criterion and its figure, as
# a Markdown table (docs/reliability.md holds the last one). Every case is a process test in
# tests/tests/ whose assertions are the functional criteria (no panic, an answer or an
# actionable timeout for every client, nothing invalid executed, files readable, the arm
# held); the figures are the `FIGURE` lines the tests print. The one timing criterion — the
# loop's deadline misses under the client storm against an idle window of the same daemon in
# the same run — is judged here, never in a test.
#
# Usage: scripts/faults.sh [FUZZ_SECONDS]   (default 300; CI runs the fuzz case for 60 s as
#        part of scripts/test.sh). Run it on an otherwise idle machine: it measures.
set -uo pipefail
cd "$(dirname "$0")/.."
fuzz_seconds="${1:-300}"
export CARGO_TERM_COLOR=never

cargo build --workspace --bins --quiet || exit 1
cargo test -p armd-tests --no-run --quiet 2>/dev/null || cargo test -p armd-tests --no-run || exit 1

# label | test file | test name | criterion
cases=(
  "plant SIGKILL, a new plant|runtime_peer_loss|plant_sigkill_raises_plant_lost_then_a_new_plant_is_reanchored_without_a_torque_jump|plant_lost within 25 cycles, fault hold; re-anchored with a torque step < 1 N m"
  "plant SIGSTOP + SIGCONT|faults_signals|a_stopped_plant_raises_plant_lost_and_is_reanchored_bumplessly_when_continued|plant_lost; re-anchored on return, torque step < 1 N m, arm still; recording finished and readable"
  "daemon SIGSTOP + SIGCONT|faults_signals|a_stopped_daemon_makes_the_plant_brake_and_both_continue_where_they_were|plant brakes, releases on return; sag within the viscous brake's bound, < 1 mrad after; recording finished"
  "daemon SIGKILL (recording) + restart|faults_signals|a_killed_recording_daemon_leaves_a_readable_file_and_restarts_on_the_same_instance|plant brakes; the unfinished file reads without decode errors; a new daemon runs on the same instance"
  "plant brake after daemon loss|runtime_peer_loss|daemon_sigkill_makes_the_plant_brake|brake within 25 periods; released by a new daemon"
  "a second daemon|runtime_peer_loss|a_second_daemon_on_the_same_instance_refuses_to_start|refused naming the running pid; the first runs on, no fault"
  "disk full mid-recording|record_disk_full|regression_full_disk_stopped_recording_silently_recorder_error_until_restart|recorder_error raised; the cut file readable; the next file says why"
  "a second plant|runtime_plant_admission|regression_a_second_plant_with_another_start_pose_refuses_to_start|refused in one line; the loop never sees it, the arm still"
  "a wrong-robot plant|runtime_plant_admission|a_plant_for_another_robot_than_the_daemon_refuses_naming_both|refused in one line naming both robots"
  "50 clients, preemption every 10 ms, safety storms|faults_storm|fifty_clients_preempting_every_10_ms_and_safety_storms_all_get_answers|every request answered or timed out; a clean trajectory after; deadline misses <= 2 x idle + 10"
  "status readers at capacity|protocol_capacity|regression_status_watchers_in_every_subscriber_slot_do_not_lock_out_hold|one more reader: busy naming the key; commands still answered"
  "oversized request|protocol_large|regression_ten_million_point_request_is_rejected_before_decoding|refused on its length, before decoding"
  "hold during a 10^6-point validation|protocol_large|regression_hold_is_answered_and_applied_while_a_million_point_trajectory_validates|hold answered and applied while it validates"
  "malformed requests|protocol_e2e|rejections_carry_code_point_joint_and_exact_message|code, point, joint and the exact message"
  "fuzz: raw control payloads (${fuzz_seconds} s)|faults_fuzz|raw_control_payloads_never_reach_the_executor_invalid_nor_stop_the_daemon|no panic; nothing invalid accepted; a clean trajectory after"
)

log_dir="$(mktemp -d)"
echo "fault suite: $(date -u +%FT%TZ), $(nproc) CPUs, load $(cut -d' ' -f1-3 /proc/loadavg); logs in $log_dir"
echo
echo "| case | criterion | result | figure |"
echo "|---|---|---|---|"
failed=0
for c in "${cases[@]}"; do
  IFS='|' read -r label file name criterion <<< "$c"
  log="$log_dir/$file.$name.log"
  ARMD_FUZZ_SECONDS="$fuzz_seconds" cargo test -q -p armd-tests --test "$file" -- --exact "$name" \
    --nocapture --test-threads 1 > "$log" 2>&1
  rc=$?
  figure="$(sed -n 's/^.*FIGURE [^:]*: //p' "$log" | sed 's/|/\\|/g' | awk 'NR > 1 { printf " / " } { printf "%s", $0 }')"
  result=pass
  [ $rc -eq 0 ] || result="FAIL (exit $rc)"
  if [ "$file" = faults_storm ] && [ $rc -eq 0 ]; then
    idle="$(sed -n 's/.*deadline_misses idle=\([0-9]*\) .*/\1/p' "$log")"
    storm="$(sed -n 's/.*deadline_misses idle=[0-9]* storm=\([0-9]*\) .*/\1/p' "$log")"
    if [ -z "$idle" ] || [ -z "$storm" ] || [ "$storm" -gt $((2 * idle + 10)) ]; then
      result="FAIL (deadline misses ${storm:-?} > 2 x ${idle:-?} + 10)"
    fi
  fi
  [ "$result" = pass ] || failed=$((failed + 1))
  echo "| $label | $criterion | $result | ${figure:-—} |"
done
echo
if [ $failed -gt 0 ]; then
  echo "fault suite: $failed case(s) failed; logs in $log_dir" >&2
  exit 1
fi
echo "fault suite: every case passed"
rm -rf "$log_dir"
