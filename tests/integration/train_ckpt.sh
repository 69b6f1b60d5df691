#!/usr/bin/env bash
# hrl-train's checkpoint policy (issue 19): the pair is written at the end of every trial numbered a
# multiple of [run] checkpoint_every, at the run's end, and on SIGINT/SIGTERM at the end of the
# trial under way. Oracles: the pair left is always of one trial and loads; a run killed (-9) or
# stopped (TERM) and resumed ends with the same trials and final checkpoints as one run straight
# through. No LCM: hrl-train runs in one process.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$here/build/bin}
work=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done; rm -rf "$work"' EXIT
pass=0 fail=0
ok() { echo "ok - $1"; pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }
trial_of() { od -An -t d4 -j 20 -N 4 "$1" | tr -d ' '; } # the trial field of either checkpoint
pair() { echo "$(trial_of "$1/learner.ckpt")/$(trial_of "$1/planner.ckpt") prev $(trial_of "$1/learner.prev.ckpt")/$(trial_of "$1/planner.prev.ckpt")"; }
n=${TRIALS:-120}
train() { "$BIN/hrl-train" -q --no-log -s 3 --set run.max_trials="$n" "$@"; }
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
wait_lines() { # FILE N: until FILE has N lines (or the run ended)
    local i
    for i in $(seq 1 3000); do [ "$(lines "$1")" -ge "$2" ] && return 0; kill -0 "$3" 2>/dev/null || return 1; sleep 0.01; done
    return 1
}

# 1. every 3 trials and at the end: 8 trials leave trial 8 and, kept before it, trial 6 (not 7)
"$BIN/hrl-train" -q --no-log -s 3 --set run.max_trials=8 --set run.checkpoint_every=3 -o "$work/eight" >/dev/null 2>&1 || bad "8 trials: failed"
p=$(pair "$work/eight/checkpoints")
[ "$p" = "8/8 prev 6/6" ] && ok "checkpoint_every = 3, 8 trials: the last trial and the 6th kept ($p)" || bad "checkpoint_every = 3, 8 trials: learner/planner $p (want 8/8 prev 6/6)"

# the reference: straight through
train --set run.checkpoint_every=7 -o "$work/ref" >/dev/null 2>&1 || bad "reference run failed"
[ "$(trial_of "$work/ref/checkpoints/learner.ckpt")" = "$n" ] && ok "the run's end is checkpointed ($n trials, every 7)" || bad "reference: $(pair "$work/ref/checkpoints")"

# resumed from a run's checkpoints, trials from the pair's trial on and the final pair must be the ref's
same_as_ref() { # NAME DIR (the first run) DIR2 (the resumed one) from-trial
    local k=$4
    if cmp -s <(tail -n +$((k + 2)) "$work/ref/trials.csv") <(tail -n +2 "$3/trials.csv") &&
       cmp -s "$3/checkpoints/learner.ckpt" "$work/ref/checkpoints/learner.ckpt" &&
       cmp -s "$3/checkpoints/planner.ckpt" "$work/ref/checkpoints/planner.ckpt"; then
        ok "$1: resumed from trial $k, the trials after it and the final checkpoints are the uninterrupted run's"
    else
        bad "$1: resumed from trial $k: differs from the uninterrupted run"
    fi
}

# 2. kill -9 mid-run: the pair left is of one trial, a multiple of 7 (at most 6 ended trials lost;
# the pair of a trial is written just before its line in trials.csv)
"$BIN/hrl-train" -q --no-log -s 3 --set run.max_trials="$n" --set run.checkpoint_every=7 -o "$work/k9" >/dev/null 2>&1 &
v=$!; pids+=($v)
if wait_lines "$work/k9/trials.csv" 18 $v; then
    kill -KILL $v; wait $v 2>/dev/null || true
    ended=$(($(lines "$work/k9/trials.csv") - 1))
    lt=$(trial_of "$work/k9/checkpoints/learner.ckpt"); pt=$(trial_of "$work/k9/checkpoints/planner.ckpt")
    if [ "$lt" = "$pt" ] && [ $((lt % 7)) -eq 0 ] && [ "$lt" -le $((ended + 1)) ] && [ $((ended - lt)) -le 7 ]; then
        ok "kill -9 after $ended trials: the pair of trial $lt is left"
    else
        bad "kill -9 after $ended trials: $(pair "$work/k9/checkpoints")"
    fi
    train --set run.checkpoint_every=7 -o "$work/k9" --resume "$work/k9/checkpoints" >/dev/null 2>&1 || bad "resume after kill -9 failed"
    same_as_ref "kill -9" "$work/k9" "$work/k9" "$lt"
else
    bad "kill -9: the run ended before 17 trials"
fi

# 3. SIGTERM mid-trial: the trial under way ends, is checkpointed (checkpoint_every far away), exit 1
"$BIN/hrl-train" -q --no-log -s 3 --set run.max_trials="$n" --set run.checkpoint_every=100000 -o "$work/term" >/dev/null 2>"$work/term.err" &
v=$!; pids+=($v)
if wait_lines "$work/term/trials.csv" 7 $v; then
    kill -TERM $v; set +e; wait $v; rc=$?; set -e
    ended=$(($(lines "$work/term/trials.csv") - 1))
    lt=$(trial_of "$work/term/checkpoints/learner.ckpt"); pt=$(trial_of "$work/term/checkpoints/planner.ckpt")
    msg=$(tail -n 1 "$work/term.err")
    if [ $rc -ne 0 ] && [ "$lt" = "$ended" ] && [ "$pt" = "$ended" ] && grep -q "interrupted after $ended trials" <<<"$msg"; then
        ok "SIGTERM: exit $rc after the trial under way, checkpointed at trial $ended ($msg)"
    else
        bad "SIGTERM: exit $rc, $ended trials, checkpoints $(pair "$work/term/checkpoints"), '$msg'"
    fi
    train --set run.checkpoint_every=100000 -o "$work/term" --resume "$work/term/checkpoints" >/dev/null 2>&1 || bad "resume after SIGTERM failed"
    same_as_ref "SIGTERM" "$work/term" "$work/term" "$lt"
else
    bad "SIGTERM: the run ended before 6 trials"
fi
echo "train_ckpt.sh: $pass passed, $fail failed"
[ $fail -eq 0 ]
