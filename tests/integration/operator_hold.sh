#!/usr/bin/env bash
# The operator's e-stop and stop held longer than the servo's 10 s watchdog (issue 17): hrl-ctl
# estop after the third trial, 12 s later clear and start; stop after the sixth, 12 s later resume.
# Between trials the stack waits for the operator as long as it takes: the run must go on to its
# trial limit and end normally. (Before: the servo's lockstep timeout fired on the aborted trial's
# last learner tick, which nobody answers, and the run died after 10 s.)
# Runs inside the private network (scripts/netns-run.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$here/build/bin}
trials=9
hold=${HOLD_S:-12}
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

BIN="$BIN" "$here/scripts/run-sim.sh" -s 3 -o "$work/run" --set run.max_trials=$trials --no-report --no-log \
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
[ $rc -eq 0 ] && ok "the run ended normally" ||
  bad "run-sim exit $rc: $(grep -h -i "warning\|error\|died" "$work/run/"*.log "$work/run.out" 2>/dev/null | head -n 3 | tr '\n' ' ')"
csv="$work/run/trials.csv"
if [ -f "$csv" ]; then
  others=$(awk -F, 'NR > 1 && $2 != "abort"' "$csv" | wc -l)
  [ "$others" -eq $trials ] && ok "on to the limit: $trials trials besides the aborts" || bad "$others trials besides the aborts, want $trials"
else
  bad "no trials.csv"
fi
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
