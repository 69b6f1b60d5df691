#!/usr/bin/env bash
# Mismatched torque limits (issue 17): with the servo's [servo] tau_limit above the sim's, the sim
# refused every command at the limit and the servo sent it again for every resent state: the
# stack hung with no error. Now (1) run-sim.sh refuses to start, naming both values; (2) processes
# started by hand: hrl-sim ends with exit 1 and one line naming the torque and its limit at the
# first such command, and the servo's watchdog ends it too. Oracle: the stack never hangs silently.
# Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$here/build/bin}
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }

echo "1. run-sim.sh with the limits crossed"
for set in "servo.tau_limit=30" "sim.tau_limit=10"; do
  set +e
  timeout 60 env BIN="$BIN" "$here/scripts/run-sim.sh" -s 1 -o "$work/run-${set%%.*}" --set "$set" \
    --set run.max_trials=20 --no-report --no-log >"$work/out-${set%%.*}" 2>&1
  rc=$?
  set -e
  msg=$(grep -h "tau_limit" "$work/out-${set%%.*}" | head -n 1 || true)
  if [ $rc -ne 0 ] && [ $rc -ne 124 ] && grep -q "servo\] tau_limit = [0-9.]* .*sim\] tau_limit = [0-9.]*" <<<"$msg"; then
    ok "--set $set: refused (exit $rc): $msg"
  else
    bad "--set $set: exit $rc$([ $rc -eq 124 ] && echo ' (hung)'), no message naming both limits: $(tail -n 2 "$work/out-${set%%.*}" | tr '\n' ' ')"
  fi
done

echo "2. the processes by hand: hrl-sim's limit 10 N m, the servo's 24"
d=$work/bare
mkdir -p "$d"
"$BIN/hrl-sim" --set sim.tau_limit=10 >"$d/sim.log" 2>&1 & sim=$!
"$BIN/hrl-servo" --mode lockstep --set servo.stall_timeout_s=3 >"$d/servo.log" 2>&1 & servo=$!
"$BIN/hrl-learner" -s 1 -o "$d" >"$d/learner.log" 2>&1 & learner=$!
"$BIN/hrl-planner" -s 1 -o "$d" --set run.max_trials=20 >"$d/planner.log" 2>&1 & planner=$!
pids+=($sim $servo $learner $planner)
for _ in $(seq 300); do kill -0 $sim 2>/dev/null || break; sleep 0.1; done
if kill -0 $sim 2>/dev/null; then
  bad "hrl-sim still running after 30 s: $(tail -n 1 "$d/sim.log")"
else
  set +e; wait $sim; src=$?; set -e
  line=$(grep "tau_limit" "$d/sim.log" | tail -n 1 || true)
  [ $src -eq 1 ] && grep -q "torque -\{0,1\}[0-9.]* N m .*tau_limit = 10 N m" <<<"$line" &&
    ok "hrl-sim ended with exit 1: $line" || bad "hrl-sim exit $src: $(tail -n 2 "$d/sim.log" | tr '\n' ' ')"
fi
for _ in $(seq 100); do kill -0 $servo 2>/dev/null || break; sleep 0.1; done
if kill -0 $servo 2>/dev/null; then
  bad "hrl-servo still running 10 s after the sim ended"
else
  set +e; wait $servo; vrc=$?; set -e
  [ $vrc -eq 1 ] && ok "hrl-servo's watchdog ended it: $(grep 'stopped stepping' "$d/servo.log" | head -n 1)" ||
    bad "hrl-servo exit $vrc: $(tail -n 1 "$d/servo.log")"
fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
