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
diff "$work/stack/trials.csv" "$work/train/trials.csv" >"$work/diff" || { echo "FAIL: trials differ:"; head "$work/diff"; fail=1; }
for c in learner planner; do
  cmp "$work/stack/checkpoints/$c.ckpt" "$work/train/checkpoints/$c.ckpt" || { echo "FAIL: $c checkpoints differ"; fail=1; }
done
# the same with datagrams lost on every channel of the stack (each process drops every N-th message
# it publishes): the resend rules (docs/stack.md) must recover each loss without changing a bit
HRL_TEST_DROP="ROBOT_STATE=997,JOINT_COMMAND=1009,ACTOR_OUTPUT=101,LOWER_EVENT=7,SUBGOAL=5,TRIAL=11" \
  "$here/scripts/run-sim.sh" -s "$seed" -o "$work/lossy" --set run.max_trials="$trials" --no-report >"$work/lossy.out" 2>&1 \
  || { echo "FAIL: the stack run with lost messages failed"; tail -n 20 "$work/lossy.out"; fail=1; }
diff "$work/lossy/trials.csv" "$work/train/trials.csv" >"$work/diff2" || { echo "FAIL: trials differ with lost messages:"; head "$work/diff2"; fail=1; }
for c in learner planner; do
  cmp "$work/lossy/checkpoints/$c.ckpt" "$work/train/checkpoints/$c.ckpt" || { echo "FAIL: $c checkpoints differ with lost messages"; fail=1; }
done
resent=$(cat "$work/lossy/"{sim,learner,planner}.log 2>/dev/null | grep -c resent || true)
[ "$resent" -ge 1 ] || { echo "FAIL: messages were dropped but nothing was resent"; fail=1; }
# and a different seed must give different trials, or the comparison above proves nothing
"$here/build/bin/hrl-train" -q -s $((seed + 1)) -o "$work/other" --set run.max_trials="$trials"
if cmp -s "$work/train/trials.csv" "$work/other/trials.csv"; then echo "FAIL: seeds $seed and $((seed+1)) gave the same trials"; fail=1; fi
[ $fail -eq 0 ] && echo "stack == hrl-train over $trials trials (seed $seed), also with lost datagrams: trials.csv and both checkpoints identical"
[ $fail -eq 0 ] && echo "1 passed, 0 failed" || echo "0 passed, 1 failed"
exit $fail
