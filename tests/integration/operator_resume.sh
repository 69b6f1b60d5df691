#!/usr/bin/env bash
# The operator's e-stop and stop in a simulated run, and going on after them: hrl-ctl estop after the
# third trial, 2.5 s later clear and start; stop after the seventh, 2.5 s later resume. The run must
# go on to its trial limit and end normally, with the two stopped trials recorded as aborts and the
# trial numbers only growing. (Until the fifth session the planner's resend after 2 s of silence
# repeated the answer before the e-stop, an older trial's START: the sim and the learner went back
# to that trial and hrl-servo timed out waiting for the new one's first output.)
# HOLD_S (2.5) is how long each is held, TRIALS (12) the run's limit: operator_hold.sh holds them
# past the servo's 10 s watchdog.
# Runs inside the private network (make test wraps it in scripts/netns-run.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$here/build/bin}
trials=${TRIALS:-12}
hold=${HOLD_S:-2.5}
work=$(mktemp -d)
rs=
cleanup() { [ -n "$rs" ] && kill "$rs" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
rows() { [ -f "$work/run/trials.csv" ] && echo $(($(wc -l <"$work/run/trials.csv") - 1)) || echo 0; }
wait_rows() { # N: until trials.csv has N trials, the run has ended, or 60 s have passed
  local t=0
  while [ "$(rows)" -lt "$1" ] && kill -0 "$rs" 2>/dev/null && [ $t -lt 600 ]; do sleep 0.1; t=$((t + 1)); done
  [ "$(rows)" -ge "$1" ]
}
# hrl-ctl talks on the stack's own LCM URL (run-sim.sh records it in the run folder)
ctl() {
  local u
  u=$(cat "$work/run/lcm_url" 2>/dev/null || true)
  LCM_DEFAULT_URL=${u:-${LCM_DEFAULT_URL:-}} "$BIN/hrl-ctl" "$@" >/dev/null
}

BIN="$BIN" "$here/scripts/run-sim.sh" -s 3 -o "$work/run" --set run.max_trials=$trials --no-report \
  >"$work/run.out" 2>&1 &
rs=$!
if wait_rows 3; then
  ctl estop; sleep "$hold"
  kill -0 "$rs" 2>/dev/null && ok "the stack waited ${hold} s under the e-stop" || bad "the stack ended during the e-stop: $(tail -n 2 "$work/run.out" | tr '\n' ' ')"
  ctl clear; sleep 0.3; ctl start
else
  bad "the run did not finish 3 trials"
fi
if wait_rows 7; then
  ctl stop; sleep "$hold"
  kill -0 "$rs" 2>/dev/null && ok "the stack waited ${hold} s stopped" || bad "the stack ended during the stop: $(tail -n 2 "$work/run.out" | tr '\n' ' ')"
  ctl resume
else
  bad "no trial after the e-stop's clear and start (run: $(tail -n 3 "$work/run.out" | tr '\n' ' '))"
fi
set +e
timeout 120 tail --pid=$rs -f /dev/null
kill -0 $rs 2>/dev/null && { bad "the run did not end within 120 s: stopped"; kill $rs; }
wait $rs; rc=$?
set -e
rs=
[ $rc -eq 0 ] && ok "the run ended normally after an e-stop and a stop" ||
  bad "run-sim exit $rc: $(grep -h -i "warning\|error\|died" "$work/run/"*.log "$work/run.out" 2>/dev/null | head -n 3 | tr '\n' ' ')"
csv="$work/run/trials.csv"
if [ -f "$csv" ]; then
  aborts=$(awk -F, 'NR > 1 && $2 == "abort"' "$csv" | wc -l)
  others=$(awk -F, 'NR > 1 && $2 != "abort"' "$csv" | wc -l)
  [ "$aborts" -eq 2 ] && ok "the e-stopped and the stopped trial are recorded as aborts" || bad "$aborts aborted trials, want 2"
  [ "$others" -eq $trials ] && ok "then on to the limit: $trials trials besides the aborts" || bad "$others trials besides the aborts, want $trials"
  awk -F, 'NR > 2 && $1 <= p { bad = 1 } NR > 1 { p = $1 } END { exit bad }' "$csv" &&
    ok "trial numbers only grow" || bad "a trial number repeats or goes back: $(cut -d, -f1 "$csv" | tr '\n' ' ')"
else
  bad "no trials.csv"
fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
