#!/usr/bin/env bash
# Soak (make soak; not CI): hrl-train for SOAK_TRIALS trials (default 10000), then the lockstep stack
# for SOAK_STACK_S seconds (default 600), each process's RSS and open descriptors sampled at the
# start and at the end; then each libFuzzer target for SOAK_FUZZ_S seconds (default 300, if built).
# Prints figures, asserts only what must hold: no process died, no descriptor leak.
# Inside scripts/netns-run.sh (make soak does it).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
BIN=$here/build/bin
trials=${SOAK_TRIALS:-10000}
stack_s=${SOAK_STACK_S:-600}
fuzz_s=${SOAK_FUZZ_S:-300}
seed=${SOAK_SEED:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
# a process may end between the check and the read: 0 then, never an error (set -e)
rss() { awk '/^VmRSS/{print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }
fds() { { ls "/proc/$1/fd" 2>/dev/null || true; } | wc -l; }

# ---- hrl-train: one process, every trial, no log (the log alone would be gigabytes) -------------
# run.successes=1000000 never stops early: all SOAK_TRIALS trials run (the paper stops at 10 stand-ups)
"$BIN/hrl-train" -q -s "$seed" -o "$work/train" --no-log --set run.max_trials="$trials" \
  --set run.successes=1000000 >"$work/train.out" 2>&1 &
tp=$!
sleep 2
r0=$(rss $tp); f0=$(fds $tp); t0=$(date +%s)
rl=$r0; fl=$f0; n=0
while kill -0 $tp 2>/dev/null; do
  r=$(rss $tp); f=$(fds $tp)
  if [ "${r:-0}" -gt 0 ] && [ "$f" -gt 0 ]; then rl=$r; fl=$f; fi
  n=$(($(wc -l <"$work/train/trials.csv" 2>/dev/null || echo 1) - 1))
  sleep 1
done
set +e; wait $tp; rc=$?; set -e
el=$(($(date +%s) - t0 + 2))
n=$(($(wc -l <"$work/train/trials.csv") - 1))
echo "soak hrl-train: $n trials in ${el} s (exit $rc); RSS ${r0} kB at 2 s -> ${rl} kB at the last sample (+$((rl - r0)) kB); fds $f0 -> $fl"
echo "  learner.ckpt $(stat -c %s "$work/train/checkpoints/learner.ckpt") bytes (grows with the INGnet units in use)"
[ $rc -eq 0 ] || { echo "FAIL: hrl-train exit $rc: $(tail -n 2 "$work/train.out")"; fail=1; }
[ "$fl" -le "$f0" ] || { echo "FAIL: hrl-train descriptors grew $f0 -> $fl"; fail=1; }

# ---- the lockstep stack for stack_s seconds -------------------------------------------------------
"$here/scripts/run-sim.sh" -s "$seed" -o "$work/stack" --set run.max_trials=1000000 --set run.successes=1000000 \
  --no-report --no-log >"$work/stack.out" 2>&1 &
rs=$!
sleep 5
declare -A p r1 f1
for n in sim servo learner planner; do p[$n]=$(pgrep -P $rs -x "hrl-$n" | head -n 1); done
line="soak stack start:"
for n in sim servo learner planner; do
  r1[$n]=$(rss "${p[$n]}"); f1[$n]=$(fds "${p[$n]}")
  line="$line $n ${r1[$n]} kB/${f1[$n]} fds"
done
echo "$line"
t0=$(date +%s)
while [ $(($(date +%s) - t0)) -lt "$stack_s" ] && kill -0 $rs 2>/dev/null; do sleep 2; done
line="soak stack end ($(($(date +%s) - t0 + 5)) s, $(($(wc -l <"$work/stack/trials.csv") - 1)) trials):"
for n in sim servo learner planner; do
  if kill -0 "${p[$n]}" 2>/dev/null; then
    r=$(rss "${p[$n]}"); f=$(fds "${p[$n]}")
    line="$line $n ${r} kB (+$((r - r1[$n]))) /${f} fds"
    [ "$f" -le "${f1[$n]}" ] || { echo "FAIL: hrl-$n descriptors grew ${f1[$n]} -> $f"; fail=1; }
  else
    line="$line $n DEAD"
    fail=1
  fi
done
echo "$line"
kill -TERM $rs 2>/dev/null || true
wait $rs 2>/dev/null || true

# ---- fuzzing, long --------------------------------------------------------------------------------
if [ "$fuzz_s" -gt 0 ] && [ -x "$here/build/fuzz/fuzz_nodes" ]; then
  "$here/tests/fuzz/run.sh" "$fuzz_s" fuzz_config fuzz_ckpt fuzz_nodes || fail=1
fi
[ $fail -eq 0 ] && echo "soak: passed" || echo "soak: FAILED"
exit $fail
