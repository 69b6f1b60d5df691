#!/usr/bin/env bash
# One forged datagram of each kind into a running lockstep stack (issue 17, items 1 and 5), on the
# stack's own URL: a ROBOT_STATE of the current trial at tick + 100, one of trial + 1 (tick 500),
# a TRIAL START of INT32_MAX, a state with theta_dot = 1e200, SUBGOALs with a posture of 1e200,
# one per trial from trial 3 on (build/tests/forge_once). Oracle: the stack keeps stepping to its
# trial limit and its trials and checkpoints equal hrl-train's, bit for bit: nothing forged was
# taken. (Before: the first state stopped the stack for good, silently.) Then a forged TRIAL END,
# which still stops a run: the planner must say so.
# Runs inside the private network (scripts/netns-run.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$here/build/bin}
FORGE=${FORGE:-$here/build/tests/forge_once}
trials=${TRIALS:-12}
seed=7
work=$(mktemp -d)
rs= fp=
cleanup() { for p in $rs $fp; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
[ -x "$FORGE" ] || { echo "FAIL: $FORGE missing (make unit-tests)"; exit 1; }

timeout 300 env BIN="$BIN" "$here/scripts/run-sim.sh" -s $seed -o "$work/run" --set run.max_trials=$trials \
  --no-report --no-log >"$work/run.out" 2>&1 &
rs=$!
for _ in $(seq 100); do [ -s "$work/run/lcm_url" ] && break; sleep 0.05; done
url=$(cat "$work/run/lcm_url" 2>/dev/null || echo "udpm://239.255.76.67:7667?ttl=0")
"$FORGE" --lcm "$url" --first 3 >"$work/forge.out" 2>&1 &
fp=$!
set +e
wait $rs; rc=$?
rs=
sleep 0.2
kill -TERM $fp 2>/dev/null
wait $fp; frc=$?
fp=
set -e
sed 's/^/  /' "$work/forge.out"
[ $frc -eq 0 ] && ok "every kind was sent" || bad "not every kind was sent (forge_once exit $frc)"
rows=0
[ -f "$work/run/trials.csv" ] && rows=$(($(wc -l <"$work/run/trials.csv") - 1))
[ $rc -eq 0 ] && [ $rows -eq $trials ] && ok "the stack ran to its limit: $rows trials" ||
  bad "run-sim exit $rc$([ $rc -eq 124 ] && echo ' (hung)'), $rows of $trials trials: $(grep -h "run-sim:\|warning" "$work/run.out" "$work/run/"*.log 2>/dev/null | grep -v "LCM URL" | head -n 2 | tr '\n' ' ')"
"$BIN/hrl-train" -q -s $seed -o "$work/train" --set run.max_trials=$trials --no-log
same=1
cmp -s "$work/run/trials.csv" "$work/train/trials.csv" || { same=0; bad "trials differ from hrl-train's"; }
for c in learner planner; do
  cmp -s "$work/run/checkpoints/$c.ckpt" "$work/train/checkpoints/$c.ckpt" || { same=0; bad "$c.ckpt differs from hrl-train's"; }
done
[ $same = 1 ] && ok "stack == hrl-train (seed $seed): trials.csv and both checkpoints identical"
echo "  rejected: $(grep -h "rejected" "$work/run/"{servo,sim,learner}.log 2>/dev/null | tr '\n' ' ')"
# A forged TRIAL END of the running trial is a residue (docs/security.md section 7): the learner and
# the servo end the trial, the planner waits for its event. The stack stops; it must not be silent:
# the planner says so within its 10 s of resends.
timeout 60 env BIN="$BIN" "$here/scripts/run-sim.sh" -s $seed -o "$work/end" --set run.max_trials=200 \
  --no-report --no-log >"$work/end.out" 2>&1 &
rs=$!
for _ in $(seq 100); do [ -s "$work/end/lcm_url" ] && break; sleep 0.05; done
"$FORGE" --lcm "$(cat "$work/end/lcm_url" 2>/dev/null)" --first 3 --end >"$work/forge-end.out" 2>&1 || true
sed 's/^/  /' "$work/forge-end.out"
for _ in $(seq 300); do grep -q "is the stack still stepping" "$work/end/planner.log" 2>/dev/null && break; sleep 0.1; done
w=$(grep -h "is the stack still stepping" "$work/end/planner.log" 2>/dev/null | head -n 1 || true)
[ -n "$w" ] && ok "after a forged END the planner says so: $w" || bad "a forged END stopped the stack silently"
kill -TERM $rs 2>/dev/null || true
wait $rs 2>/dev/null || true
rs=
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
