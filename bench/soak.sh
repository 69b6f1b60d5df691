#!/usr/bin/env bash
# Soak (make soak; not CI): hrl-train for SOAK_TRIALS trials, the lockstep stack (run-sim.sh) for
# SOAK_STACK_TRIALS trials, each process's RSS and open descriptors sampled all along; then each
# libFuzzer target for SOAK_FUZZ_S seconds. Prints figures, asserts only what must hold: no process
# died, no descriptor leak. Inside scripts/netns-run.sh (make soak does it).
#
# env: SOAK_PARTS      which parts, default "train stack fuzz"
#      SOAK_TRIALS     hrl-train's trials (default 10000)
#      SOAK_STACK_TRIALS  the stack's trials (default 10000); SOAK_STACK_MAX_S stops it earlier
#                     (default 0: no limit; the figures then say how far it got)
#      SOAK_SAMPLE_S   seconds between samples (default 10)
#      SOAK_FUZZ_S     seconds per fuzz target (default 300, if built)
#      SOAK_SEED       seed (default 1);  SOAK_OUT  folder kept for the samples (default: a temp dir)
#      SOAK_SET        extra section.key=value settings for both runs, space-separated, e.g.
#                      "trial.time_base_s=0.5" (shorter trials: 10,000 of them in about an hour)
#      BIN             the programs (default build/bin)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
BIN=${BIN:-$here/build/bin}
parts=${SOAK_PARTS:-train stack fuzz}
trials=${SOAK_TRIALS:-10000}
stack_trials=${SOAK_STACK_TRIALS:-10000}
stack_max_s=${SOAK_STACK_MAX_S:-0}
every=${SOAK_SAMPLE_S:-10}
fuzz_s=${SOAK_FUZZ_S:-300}
seed=${SOAK_SEED:-1}
extra=()
for kv in ${SOAK_SET:-}; do extra+=(--set "$kv"); done
[ ${#extra[@]} -eq 0 ] || echo "soak: extra settings: ${SOAK_SET}"
if [ -n "${SOAK_OUT:-}" ]; then
  work=$SOAK_OUT
  mkdir -p "$work"
else
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
fi
has() { [[ " $parts " == *" $1 "* ]]; }
fail=0
# a process may end between the check and the read: 0 then, never an error (set -e)
rss() { awk '/^VmRSS/{print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }
fds() { { ls "/proc/$1/fd" 2>/dev/null || true; } | wc -l; }
ntrials() { local l; l=$(wc -l <"$1" 2>/dev/null || echo 1); echo $((l > 0 ? l - 1 : 0)); }
fsize() { stat -c %s "$1" 2>/dev/null || echo 0; }

# ---- hrl-train: one process, every trial, no log (the log alone would be gigabytes) -------------
if has train; then
  # run.successes=1000000 never stops early: all SOAK_TRIALS trials run (the paper stops at 10 stand-ups)
  "$BIN/hrl-train" -q -s "$seed" -o "$work/train" --no-log --set run.max_trials="$trials" \
    --set run.successes=1000000 "${extra[@]}" >"$work/train.out" 2>&1 &
  tp=$!
  sleep 2
  r0=$(rss $tp); f0=$(fds $tp); t0=$(date +%s)
  rl=$r0; fl=$f0
  while kill -0 $tp 2>/dev/null; do
    r=$(rss $tp); f=$(fds $tp)
    if [ "${r:-0}" -gt 0 ] && [ "$f" -gt 0 ]; then rl=$r; fl=$f; fi
    sleep 1
  done
  set +e; wait $tp; rc=$?; set -e
  el=$(($(date +%s) - t0 + 2))
  n=$(ntrials "$work/train/trials.csv")
  echo "soak hrl-train: $n trials in ${el} s (exit $rc); RSS ${r0} kB at 2 s -> ${rl} kB at the last sample (+$((rl - r0)) kB); fds $f0 -> $fl"
  echo "  learner.ckpt $(fsize "$work/train/checkpoints/learner.ckpt") bytes (grows with the INGnet units in use)"
  [ $rc -eq 0 ] || { echo "FAIL: hrl-train exit $rc: $(tail -n 2 "$work/train.out")"; fail=1; }
  [ "$fl" -le "$f0" ] || { echo "FAIL: hrl-train descriptors grew $f0 -> $fl"; fail=1; }
fi

# ---- the lockstep stack for stack_trials trials ---------------------------------------------------
# learner.ckpt with the module files its newest form names: the stack's learner writes its modules to
# files of their own (learn/node/ckpt.h), so the learned state on disk is learner.ckpt and the module
# files of the newest trial of each module (a module rewritten keeps its file of the trial before,
# named by learner.prev.ckpt, until the next)
learner_bytes() {
  local d=$1 n=0 f
  n=$(fsize "$d/learner.ckpt")
  od -An -c -j 36 -N 4 "$d/learner.ckpt" 2>/dev/null | grep -q 'H   R   L   K' || { echo "$n"; return; }
  for f in $(ls "$d" 2>/dev/null | sed -n 's/^learner-c\([0-9]*\)-t\([0-9]*\)-p[0-9]*-s\([0-9]*\)\.ckpt$/\1 \2 \3 &/p' | sort -k1,1n -k2,2nr -k3,3nr | awk '!seen[$1]++ { print $4 }'); do
    n=$((n + $(fsize "$d/$f")))
  done
  echo "$n"
}
# Samples go to stack-samples.csv: wall s, trials, learner.ckpt bytes (with its module files), then RSS kB and fds of each
# process. The learner's RSS follows its INGnet units (the pool's pages are touched as units are
# used, learner.ckpt grows with them); the other processes allocate nothing per trial.
if has stack; then
  procs=(sim servo learner planner)
  "$here/scripts/run-sim.sh" -s "$seed" -o "$work/stack" --set run.max_trials="$stack_trials" \
    --set run.successes=1000000 "${extra[@]}" --no-report --no-log >"$work/stack.out" 2>&1 &
  rs=$!
  declare -A p r1 f1 rmax fmax
  for _ in $(seq 100); do
    ok=1
    for n in "${procs[@]}"; do p[$n]=$(pgrep -P $rs -x "hrl-$n" | head -n 1 || true); [ -n "${p[$n]}" ] || ok=0; done
    [ $ok = 1 ] && [ "$(ntrials "$work/stack/trials.csv")" -ge 1 ] && break
    sleep 0.2
  done
  t0=$(date +%s)
  hdr="wall_s,trials,learner_ckpt_bytes"
  for n in "${procs[@]}"; do hdr="$hdr,${n}_rss_kb,${n}_fds"; done
  echo "$hdr" >"$work/stack-samples.csv"
  sample() { # one line of the CSV; also keeps the first and the largest values
    local line n r f
    line="$(($(date +%s) - t0)),$(ntrials "$work/stack/trials.csv"),$(learner_bytes "$work/stack/checkpoints")"
    for n in "${procs[@]}"; do
      r=$(rss "${p[$n]}"); f=$(fds "${p[$n]}")
      line="$line,$r,$f"
      [ "$r" -gt 0 ] || continue
      [ -n "${r1[$n]:-}" ] || { r1[$n]=$r; f1[$n]=$f; rmax[$n]=$r; fmax[$n]=$f; }
      [ "$r" -le "${rmax[$n]}" ] || rmax[$n]=$r
      [ "$f" -le "${fmax[$n]}" ] || fmax[$n]=$f
    done
    echo "$line" >>"$work/stack-samples.csv"
  }
  sample
  first=$(sed -n 2p "$work/stack-samples.csv")
  line="soak stack start (trial $(ntrials "$work/stack/trials.csv")):"
  for n in "${procs[@]}"; do line="$line $n ${r1[$n]:-?} kB/${f1[$n]:-?} fds"; done
  echo "$line"
  last_t=$(date +%s)
  while kill -0 $rs 2>/dev/null; do
    if [ "$stack_max_s" -gt 0 ] && [ $(($(date +%s) - t0)) -ge "$stack_max_s" ]; then break; fi
    sleep 1
    if [ $(($(date +%s) - last_t)) -ge "$every" ]; then
      last_t=$(date +%s)
      # the last sample taken while every process is alive is the run's end figure
      alive=1
      for n in "${procs[@]}"; do kill -0 "${p[$n]}" 2>/dev/null || alive=0; done
      [ $alive = 1 ] && sample
    fi
  done
  stopped_early=0
  if kill -0 $rs 2>/dev/null; then
    sample
    stopped_early=1
    kill -TERM $rs 2>/dev/null || true
  fi
  set +e; wait $rs; src=$?; set -e
  last=$(tail -n 1 "$work/stack-samples.csv")
  done_n=$(ntrials "$work/stack/trials.csv")
  el=$(($(date +%s) - t0))
  echo "soak stack: $done_n of $stack_trials trials in $el s (run-sim exit $src$([ $stopped_early = 1 ] && echo ", stopped at SOAK_STACK_MAX_S"))"
  IFS=, read -r -a a0 <<<"$first"
  IFS=, read -r -a a1 <<<"$last"
  echo "  first sample: ${a0[0]} s, trial ${a0[1]}, learner.ckpt ${a0[2]} bytes; last: ${a1[0]} s, trial ${a1[1]}, learner.ckpt ${a1[2]} bytes"
  i=3
  for n in "${procs[@]}"; do
    echo "  hrl-$n: RSS ${a0[$i]} -> ${a1[$i]} kB ($((a1[i] - a0[i])) kB; max ${rmax[$n]:-?}), fds ${a0[$((i + 1))]} -> ${a1[$((i + 1))]} (max ${fmax[$n]:-?})"
    [ "${a1[$((i + 1))]}" -le "${a0[$((i + 1))]}" ] || { echo "FAIL: hrl-$n descriptors grew"; fail=1; }
    [ "${a1[$i]}" -gt 0 ] || { echo "FAIL: hrl-$n was not alive at the last sample"; fail=1; }
    i=$((i + 2))
  done
  if [ $stopped_early = 0 ] && { [ $src -ne 0 ] || [ "$done_n" -ne "$stack_trials" ]; }; then
    echo "FAIL: the stack ended with exit $src after $done_n trials: $(grep -m1 'died\|error' "$work/stack.out" || true)"
    fail=1
  fi
  echo "  samples: $work/stack-samples.csv"
fi

# ---- fuzzing, long --------------------------------------------------------------------------------
if has fuzz && [ "$fuzz_s" -gt 0 ] && [ -x "$here/build/fuzz/fuzz_nodes" ]; then
  "$here/tests/fuzz/run.sh" "$fuzz_s" fuzz_config fuzz_ckpt fuzz_nodes || fail=1
fi
[ $fail -eq 0 ] && echo "soak: passed" || echo "soak: FAILED"
exit $fail
