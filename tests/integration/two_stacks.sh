#!/usr/bin/env bash
# Two simulated stacks in one network (issue 17): two scripts/run-sim.sh at once in the same
# namespace, different seeds. Each must run to its trial limit and give the same trials and
# checkpoints as hrl-train with its seed, bit for bit: nothing of one stack may reach the other.
# (Before each stack had its own LCM URL, only JOINT_COMMAND carried the session: ROBOT_STATE,
# ACTOR_OUTPUT, TRIAL and SUBGOAL crossed over; one stack parted from hrl-train at trial 25, the
# other ran 0 trials.) Runs inside the private network (scripts/netns-run.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$here/build/bin}
trials=${TRIALS:-30}
work=$(mktemp -d)
pa= pb=
cleanup() { for p in $pa $pb; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
pass=0 fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }

run() { # run NAME SEED
  timeout 300 env BIN="$BIN" "$here/scripts/run-sim.sh" -s "$2" -o "$work/$1" --set run.max_trials="$trials" \
    --no-report --no-log >"$work/$1.out" 2>&1
}
set +e
run a 7 & pa=$!
run b 8 & pb=$!
wait $pa; ra=$?
wait $pb; rb=$?
set -e
pa= pb=
for x in a:7:$ra b:8:$rb; do
  IFS=: read -r n seed rc <<<"$x"
  "$BIN/hrl-train" -q -s "$seed" -o "$work/train-$n" --set run.max_trials="$trials" --no-log
  rows=0
  [ -f "$work/$n/trials.csv" ] && rows=$(($(wc -l <"$work/$n/trials.csv") - 1))
  if [ "$rc" -eq 0 ] && [ "$rows" -eq "$trials" ]; then
    ok "stack $n (seed $seed) ran to its limit: $rows trials"
  else
    bad "stack $n (seed $seed): exit $rc, $rows of $trials trials: $(grep -h "run-sim:" "$work/$n.out" | grep -v "LCM URL" | head -n 2 | tr '\n' ' ')"
  fi
  same=1
  if ! diff -q "$work/$n/trials.csv" "$work/train-$n/trials.csv" >/dev/null 2>&1; then
    same=0
    first=$(diff <(cut -d, -f1-4 "$work/$n/trials.csv" 2>/dev/null) <(cut -d, -f1-4 "$work/train-$n/trials.csv") | sed -n 's/^[<>] \([0-9]*\),.*/\1/p' | head -n 1 || true)
    bad "stack $n's trials differ from hrl-train's (first at trial ${first:-?})"
  fi
  for c in learner planner; do
    cmp -s "$work/$n/checkpoints/$c.ckpt" "$work/train-$n/checkpoints/$c.ckpt" || { same=0; bad "stack $n: $c.ckpt differs from hrl-train's"; }
  done
  [ $same = 1 ] && ok "stack $n == hrl-train (seed $seed): trials.csv and both checkpoints identical"
done
ua=$(cat "$work/a/lcm_url" 2>/dev/null || echo none) ub=$(cat "$work/b/lcm_url" 2>/dev/null || echo none)
echo "  URLs: $ua, $ub"
[ "$ua" != "$ub" ] && ok "each stack on its own LCM URL, recorded in its run folder" || bad "both stacks on $ua"
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
