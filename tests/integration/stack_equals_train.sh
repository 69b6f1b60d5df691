#!/usr/bin/env bash
# The lockstep invariant: for one config and seed, the multi-process stack over LCM and hrl-train
# give the same trials bit for bit (results, durations, performance indices, sub-goal sequences:
# trials.csv holds them with 17 significant digits) and the same final checkpoint bytes.
# Runs inside the private network (make test wraps it in scripts/netns-run.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
trials=${TRIALS:-25}
seed=${SEED:-7}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$here/scripts/run-sim.sh" -s "$seed" -o "$work/stack" --set run.max_trials="$trials" --no-report >"$work/stack.out" 2>&1 \
  || { echo "FAIL: the stack run failed"; tail -n 20 "$work/stack.out"; exit 1; }
"$here/build/bin/hrl-train" -q -s "$seed" -o "$work/train" --set run.max_trials="$trials"
n=$(($(wc -l <"$work/train/trials.csv") - 1))
[ "$n" -eq "$trials" ] || { echo "FAIL: hrl-train ran $n trials, want $trials"; exit 1; }
fail=0
# same_as RUN TRAIN WHAT: RUN's trials.csv and both checkpoints byte-identical to TRAIN's
same_as() {
  diff "$1/trials.csv" "$2/trials.csv" >"$1.diff" || { echo "FAIL: trials differ$3:"; head "$1.diff"; fail=1; }
  for c in learner planner; do
    cmp "$1/checkpoints/$c.ckpt" "$2/checkpoints/$c.ckpt" || { echo "FAIL: $c checkpoints differ$3"; fail=1; }
  done
}
same_as "$work/stack" "$work/train" ""
# the same with datagrams lost on every channel of the stack (each process drops every N-th message
# it publishes): the resend rules (docs/stack.md) must recover each loss without changing a bit
HRL_TEST_DROP="ROBOT_STATE=997,JOINT_COMMAND=1009,ACTOR_OUTPUT=101,LOWER_EVENT=7,SUBGOAL=5,TRIAL=11" \
  "$here/scripts/run-sim.sh" -s "$seed" -o "$work/lossy" --set run.max_trials="$trials" --no-report >"$work/lossy.out" 2>&1 \
  || { echo "FAIL: the stack run with lost messages failed"; tail -n 20 "$work/lossy.out"; fail=1; }
same_as "$work/lossy" "$work/train" " with lost messages"
resent=$(cat "$work/lossy/"{sim,learner,planner}.log 2>/dev/null | grep -c resent || true)
[ "$resent" -ge 1 ] || { echo "FAIL: messages were dropped but nothing was resent"; fail=1; }
# and with the knee limited to 10 deg, below the sub-goals' 25 and 50, so that the servo keeps
# switching between zero torque (knee past the limit) and driving (back inside): a learner tick with
# a zero command must wait for the learner's output like any other (in lockstep the plant waits), or
# the plant steps on, that output arrives stale and is dropped, and the ticks back inside run on the
# output before it (control/servo.c; this is how the stack used to part from hrl-train)
lim=(--set servo.knee_max_deg=10)
"$here/scripts/run-sim.sh" -s "$seed" -o "$work/limits" --set run.max_trials="$trials" "${lim[@]}" --no-report >"$work/limits.out" 2>&1 \
  || { echo "FAIL: the stack run with the knee limit failed"; tail -n 20 "$work/limits.out"; fail=1; }
"$here/build/bin/hrl-train" -q -s "$seed" -o "$work/train-limits" --set run.max_trials="$trials" "${lim[@]}" --log-every 1
same_as "$work/limits" "$work/train-limits" " with the knee limit"
# the case must have happened, or this part tests nothing: learner ticks answered with zero torque
# and followed by a driven tick before the next learner tick
zeros=$("$here/build/bin/hrl-report" -i "$work/train-limits/log.lcm" -o "$work/rep-limits" --every 1 --no-plots >/dev/null 2>&1 &&
  awk -F, 'NR > 1 { if ($2 % 10 == 0) z = ($4 == 1); else if (z && $4 == 0) { n++; z = 0 } } END { print n + 0 }' \
    "$work/rep-limits/JOINT_COMMAND.csv")
[ "${zeros:-0}" -ge 20 ] || { echo "FAIL: only ${zeros:-0} zero-torque learner ticks followed by a driven tick"; fail=1; }
# and a different seed must give different trials, or the comparison above proves nothing
"$here/build/bin/hrl-train" -q -s $((seed + 1)) -o "$work/other" --set run.max_trials="$trials"
if cmp -s "$work/train/trials.csv" "$work/other/trials.csv"; then echo "FAIL: seeds $seed and $((seed+1)) gave the same trials"; fail=1; fi
[ $fail -eq 0 ] && echo "stack == hrl-train over $trials trials (seed $seed), also with lost datagrams and with a knee limit that zeros $zeros learner ticks before a driven one: trials.csv and both checkpoints identical"
[ $fail -eq 0 ] && echo "1 passed, 0 failed" || echo "0 passed, 1 failed"
exit $fail
