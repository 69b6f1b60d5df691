#!/usr/bin/env bash
# Garbage on every LCM channel against the running lockstep stack (wrong types, truncated payloads,
# random bytes, NaN/Inf and huge fields, stale ticks, a second JOINT_COMMAND/ACTOR_OUTPUT publisher):
# the stack must finish its run or stop safely, count what it rejected, and no JOINT_COMMAND of the
# servo may ever carry a non-finite torque or |tau| > 24 N m, and the processes' logs must stay
# bounded: at most 6 lines about bad messages per started minute of the run in each (common/lcm_safe.h:
# 5 per 60 s and one "not shown" line; LCM's generated handlers print one per message).
# Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
trials=${TRIALS:-8}
gs=${GARBAGE_S:-8}
rate=${RATE:-2000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$here/tests/integration/fault_lib.sh"
fault_run "$trials" --garbage "$gs" --rate "$rate"
fail=0
[ $rc -eq 124 ] && { echo "FAIL: the stack hung (timeout)"; tail -n 5 "$work/stack.out"; fail=1; }
[ $rc -ne 0 ] && [ $rc -ne 124 ] && { echo "NOTE: the stack stopped with exit $rc:"; tail -n 3 "$work/stack.out"; }
[ $wrc -eq 2 ] && { echo "FAIL: a servo JOINT_COMMAND was non-finite or beyond 24 N m:"; head -n 5 "$work/watch.err"; fail=1; }
[ $wrc -ne 0 ] && [ $wrc -ne 2 ] && { echo "FAIL: the watcher failed (exit $wrc)"; cat "$work/watch.err"; fail=1; }
[ "$(get sent)" -gt 1000 ] || { echo "FAIL: too little garbage sent"; fail=1; }
[ "$(get commands)" -gt 1000 ] || { echo "FAIL: the watcher saw too few commands"; fail=1; }
[ "$(get servo_rejected)" -gt 0 ] || { echo "FAIL: the servo rejected nothing"; fail=1; }
[ "$(get sim_rejected)" -gt 0 ] || { echo "FAIL: the sim rejected nothing"; fail=1; }
for p in sim servo learner planner; do
  grep -qi "sanitizer\|segmentation\|core dumped" "$work/run/$p.log" 2>/dev/null && { echo "FAIL: hrl-$p crashed"; fail=1; }
done
# the logs: lines about undecodable messages (lcm_safe's, or lcm-gen's "error -1 decoding hrl_X_t!!!")
bound=$((6 * (elapsed / 60 + 1)))
for p in sim servo learner planner; do
  k=$(grep -ciE "decoding hrl_|LCM: refused|undecodable" "$work/run/$p.log" 2>/dev/null || true)
  echo "hrl-$p.log: ${k:-0} lines about bad messages (bound $bound for ${elapsed} s), $(wc -l <"$work/run/$p.log" 2>/dev/null || echo 0) lines in all"
  [ "${k:-0}" -le "$bound" ] || { echo "FAIL: hrl-$p's log grows with the garbage: $k lines about bad messages"; grep -m 2 -iE "decoding hrl_|LCM: refused" "$work/run/$p.log"; fail=1; }
done
n=$(($(wc -l <"$work/run/trials.csv") - 1))
echo "trials completed: $n of $trials"
[ $fail -eq 0 ] && echo "1 passed, 0 failed" || echo "0 passed, 1 failed"
exit $fail
