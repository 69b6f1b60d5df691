#!/usr/bin/env bash
# Runs every experiment of the paper (config/experiments/) as independent hrl-train processes, one
# per (experiment, seed), N at a time. Resumable: a run whose folder holds summary.ini is done and is
# skipped; a run is written into <seed>.part and renamed only when hrl-train exited 0.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SELF="$ROOT/scripts/paper.sh"
EXPDIR="$ROOT/config/experiments"

usage() {
    cat <<'EOF'
Usage: scripts/paper.sh [options]
Runs the paper's experiments with hrl-train, one process per (experiment, seed), into
OUT/<experiment>/s<seed>/ (trials.csv, summary.ini, config.ini, checkpoints/, train.log, and
log.lcm for the seeds of --log-seeds). Phase 1: every experiment learnt from scratch, the longest
runs first. Phase 2: 4-transfer, started from the checkpoints of the 3.1 runs that reached 10
successes (none: it is skipped and OUT/4-transfer/SKIPPED says why); without --phase each seed's
transfer starts as soon as its 3.1 run has finished, in phase 1. Runs already done (summary.ini)
are skipped. The total wall time goes to OUT/wall.log.

Experiments (config/experiments/):
  3.1-two-joint  3.1-free  3.1-paper  3.1-faithful  3.1-trace-norm  3.2-d25  3.2-d30  3.2-d50
  3.2-d25-free  3.2-d30-free  3.2-d50-free  3.3-plain  3.4-no-rsub  4-scratch  4-transfer

Options:
  -o, --out DIR        output folder (default: runs/paper)
  -j, --jobs N         runs at a time (default: the number of cores)
      --quick          smoke version: 2 seeds, 30 trials per run (into runs/paper-quick
                       unless -o is given); phase 2 transfers from every finished 3.1 run
      --seeds N        seeds 1..N (default 10, the paper's 10 runs)
      --trials N       at most N trials per run (default: each config's max_trials)
      --only LIST      comma-separated experiments (default: all)
      --log-seeds LIST comma-separated seeds that write log.lcm (default 1; "none" for none)
      --bin PATH       hrl-train (default: build/bin/hrl-train)
      --list           print the runs of --phase, one "EXPERIMENT SEED" a line, and exit
      --phase 1|2      with --list or --run-index (default: both, in order)
      --run-index K    run only the K-th line (1-based) of --list --phase P (a Slurm array task)
      --pack N         with --run-index: task K runs lines (K-1)*N+1 .. K*N of the list, one
                       after the other (default 1; ceil(runs / N) tasks cover the list)
      --run-one E S    run experiment E with seed S (what the parallel workers call)
  -h, --help           this text
Exit status: 0 when every run ended with exit 0 (or was done already), 1 otherwise.
EOF
}

die() { echo "paper.sh: $*" >&2; exit 1; }

ARGS_GIVEN="$*"
OUT="" JOBS=$(nproc 2>/dev/null || echo 2) SEEDS=10 TRIALS="" ONLY="" LOG_SEEDS=1 QUICK=0
BIN="$ROOT/build/bin/hrl-train" LIST=0 PHASE="" RUN_INDEX="" PACK=1 RUN_ONE=()
while [ $# -gt 0 ]; do
    case "$1" in
    -o|--out) OUT=${2:?-o needs a folder}; shift ;;
    -j|--jobs) JOBS=${2:?-j needs a number}; shift ;;
    --quick) QUICK=1 ;;
    --seeds) SEEDS=${2:?--seeds needs a number}; shift ;;
    --trials) TRIALS=${2:?--trials needs a number}; shift ;;
    --only) ONLY=${2:?--only needs a list}; shift ;;
    --log-seeds) LOG_SEEDS=${2:?--log-seeds needs a list}; shift ;;
    --bin) BIN=${2:?--bin needs a path}; shift ;;
    --list) LIST=1 ;;
    --phase) PHASE=${2:?--phase needs 1 or 2}; shift ;;
    --run-index) RUN_INDEX=${2:?--run-index needs a number}; shift ;;
    --pack) PACK=${2:?--pack needs a number}; shift ;;
    --run-one) RUN_ONE=("${2:?--run-one needs E S}" "${3:?--run-one needs E S}"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see -h)" ;;
    esac
    shift
done
num() { [[ "$2" =~ ^[1-9][0-9]*$ ]] || die "$1 $2: not a positive integer"; }
num -j "$JOBS"; num --seeds "$SEEDS"
[ -z "$TRIALS" ] || num --trials "$TRIALS"
[ -z "$RUN_INDEX" ] || num --run-index "$RUN_INDEX"
num --pack "$PACK"
[ -z "$PHASE" ] || [ "$PHASE" = 1 ] || [ "$PHASE" = 2 ] || die "--phase $PHASE: must be 1 or 2"
if [ "$QUICK" = 1 ]; then
    SEEDS=2
    [ -n "$TRIALS" ] || TRIALS=30
    [ -n "$OUT" ] || OUT="$ROOT/runs/paper-quick"
fi
[ -n "$OUT" ] || OUT="$ROOT/runs/paper"
[ -x "$BIN" ] || die "$BIN: not built (make bins)"

# name | config files (in order) | what it starts from
EXPERIMENTS="
3.1-two-joint|3.1-two-joint.ini|scratch
3.1-free|3.1-free.ini|scratch
3.1-paper|3.1-paper.ini|scratch
3.1-faithful|3.1-faithful.ini|scratch
3.1-trace-norm|3.1-two-joint.ini trace-normalised.ini|scratch
3.2-d25|3.2-one-joint-d25.ini ours.ini|scratch
3.2-d30|3.2-one-joint-d30.ini ours.ini|scratch
3.2-d50|3.2-one-joint-d50.ini ours.ini|scratch
3.2-d25-free|3.2-one-joint-d25.ini ours.ini free-choice.ini|scratch
3.2-d30-free|3.2-one-joint-d30.ini ours.ini free-choice.ini|scratch
3.2-d50-free|3.2-one-joint-d50.ini ours.ini free-choice.ini|scratch
3.3-plain|3.3-plain.ini ours-plain.ini|scratch
3.4-no-rsub|3.4-no-rsub.ini ours.ini|scratch
4-scratch|hardware-model.ini 4-hardware.ini|scratch
4-transfer|hardware-model.ini 4-hardware.ini|3.1-two-joint
"
exp_field() { # exp_field NAME FIELD(2|3)
    echo "$EXPERIMENTS" | awk -F'|' -v n="$1" -v f="$2" '$1 == n { print $f; found = 1 } END { exit !found }'
}
wanted() { [ -z "$ONLY" ] || [[ ",$ONLY," == *",$1,"* ]]; }
if [ -n "$ONLY" ]; then
    for e in ${ONLY//,/ }; do exp_field "$e" 2 >/dev/null || die "--only: no experiment '$e'"; done
fi

ini_get() { # ini_get FILE KEY: the value of KEY (any section), empty if absent
    awk -F' *= *' -v k="$2" '$1 == k { print $2; exit }' "$1" 2>/dev/null || true
}
# a source run reached the paper's success criterion (10 stand-ups); --quick takes any finished
# run, so that the smoke run goes through phase 2 too (the transfer's plumbing, not a result)
source_ok() {
    if [ "$QUICK" = 1 ]; then [ -f "$1/summary.ini" ]; return; fi
    [ -n "$(ini_get "$1/summary.ini" trials_to_10th_success)" ]
}

# Phase 1 starts the longest runs first, so that no long one is left alone at the end (the mean wall
# time of a run, longest first, from docs/results.md); an experiment not named here comes last.
LONGEST_FIRST="3.3-plain 3.1-free 3.2-d30-free 3.1-paper 3.4-no-rsub 3.2-d25-free 3.1-two-joint
3.2-d30 3.2-d25 3.2-d50-free 4-scratch 3.2-d50 4-transfer"
by_length() { # the EXPERIMENTS lines, longest first
    local n
    for n in $LONGEST_FIRST; do echo "$EXPERIMENTS" | awk -F'|' -v n="$n" '$1 == n'; done
    echo "$EXPERIMENTS" | awk -F'|' -v l=" $(echo $LONGEST_FIRST) " 'NF > 1 && index(l, " " $1 " ") == 0'
}

list_runs() { # list_runs PHASE
    local name files from s
    while IFS='|' read -r name files from; do
        [ -n "$name" ] && wanted "$name" || continue
        if [ "$from" = scratch ]; then
            [ "$1" = 1 ] || continue
            for s in $(seq 1 "$SEEDS"); do echo "$name $s"; done
        else
            [ "$1" = 2 ] || continue
            for s in $(seq 1 "$SEEDS"); do
                if source_ok "$OUT/$from/s$s"; then echo "$name $s"; fi
            done
        fi
    done < <(by_length)
}

# a run is complete when it used its trials or reached its successes (an exit 0 alone is not
# enough: a run stopped by a signal may end normally and write its summary early)
complete() {
    local t s mt ms
    t=$(ini_get "$1/summary.ini" trials); s=$(ini_get "$1/summary.ini" successes)
    mt=$(ini_get "$1/config.ini" max_trials); ms=$(ini_get "$1/config.ini" successes)
    [ -n "$t" ] && [ -n "$mt" ] && { [ "$t" -ge "$mt" ] || [ "$s" -ge "$ms" ]; } && return 0
    echo "paper.sh: $1: ended after $t of $mt trials with $s of $ms successes: not complete" >>"$1/train.log"
    return 1
}

run_one() { # run_one EXPERIMENT SEED
    local name=$1 seed=$2 files from dir part args=() f
    files=$(exp_field "$name" 2) || die "no experiment '$name'"
    from=$(exp_field "$name" 3)
    dir="$OUT/$name/s$seed"
    part="$dir.part"
    if [ -f "$dir/summary.ini" ]; then echo "skip $name seed $seed (done)"; return 0; fi
    rm -rf "$part"
    mkdir -p "$part"
    for f in $files; do args+=(-c "$EXPDIR/$f"); done
    args+=(-q -s "$seed" -o "$part")
    [[ ",$LOG_SEEDS," == *",$seed,"* ]] || args+=(--no-log)
    local limit=${TRIALS:-}
    if [ "$from" != scratch ]; then
        local src="$OUT/$from/s$seed"
        source_ok "$src" || die "$name seed $seed: $src did not reach 10 successes"
        local help
        help=$("$BIN" -h)
        if grep -q -- '--transfer' <<<"$help"; then
            # learned state from the checkpoint, parameters from the config, counters from 0
            args+=(--transfer "$src/checkpoints")
        elif grep -q -- '--new-run' <<<"$help"; then
            # counters from 0, but the learner's parameters are still the checkpoint's
            args+=(--resume "$src/checkpoints" --new-run)
            printf 'new_run = true\n' >"$part/RESUMED_WITH_CHECKPOINT_PARAMS"
        else
            # This hrl-train's --resume restores the checkpoint's learning parameters and run
            # counters too: the trial and success limits are moved past the source run's, and
            # the report says the hardware learning parameters were not applied.
            local t0 s0 cfg_max
            t0=$(ini_get "$src/summary.ini" trials)
            s0=$(ini_get "$src/summary.ini" successes)
            cfg_max=$(ini_get "$EXPDIR/4-hardware.ini" max_trials)
            limit=$((t0 + ${TRIALS:-$cfg_max}))
            args+=(--resume "$src/checkpoints" --set "run.successes=$((s0 + 10))")
            printf 'source_trials = %s\nsource_successes = %s\n' "$t0" "$s0" >"$part/RESUMED_WITH_CHECKPOINT_PARAMS"
        fi
        echo "$src" >"$part/SOURCE"
    fi
    [ -z "$limit" ] || args+=(--set "run.max_trials=$limit")
    # which program made the run (build/bin/ may be rebuilt while a long make paper runs)
    sha256sum "$BIN" | cut -c1-12 >"$part/BINARY"
    echo "start $name seed $seed"
    if "$BIN" "${args[@]}" 2>"$part/train.log" && complete "$part"; then
        rm -rf "$dir"
        mv "$part" "$dir"
        echo "done  $name seed $seed: $(ini_get "$dir/summary.ini" trials) trials, $(ini_get "$dir/summary.ini" successes) successes, $(ini_get "$dir/summary.ini" wall_s) s"
        # the transfers of this seed start now, not after the whole of phase 1 (the full run only)
        if [ "${PAPER_CHAIN:-0}" = 1 ]; then
            local e src_of
            while IFS='|' read -r e _ src_of; do
                [ -n "$e" ] && [ "$src_of" = "$name" ] && wanted "$e" && source_ok "$dir" || continue
                run_one "$e" "$seed" || return 1
            done <<<"$EXPERIMENTS"
        fi
    else
        echo "FAIL  $name seed $seed (see $part/train.log): $(tail -n 1 "$part/train.log")" >&2
        return 1
    fi
}

if [ ${#RUN_ONE[@]} -eq 0 ] && [ "$LIST" = 0 ] && [ -z "$RUN_INDEX" ]; then
    # every run of this invocation uses one copy of the program, whatever is rebuilt meanwhile
    mkdir -p "$OUT/.bin"
    snap="$OUT/.bin/hrl-train-$(sha256sum "$BIN" | cut -c1-12)"
    [ -x "$snap" ] || { cp "$BIN" "$snap.tmp" && mv "$snap.tmp" "$snap"; }
    BIN=$snap
fi
common=(-o "$OUT" --seeds "$SEEDS" --log-seeds "$LOG_SEEDS" --bin "$BIN")
[ -z "$TRIALS" ] || common+=(--trials "$TRIALS")
[ -z "$ONLY" ] || common+=(--only "$ONLY")
[ "$QUICK" = 0 ] || common+=(--quick)

if [ ${#RUN_ONE[@]} -eq 2 ]; then run_one "${RUN_ONE[@]}"; exit; fi
mkdir -p "$OUT"
if [ "$LIST" = 1 ]; then
    for p in ${PHASE:-1 2}; do list_runs "$p"; done
    exit 0
fi
if [ -n "$RUN_INDEX" ]; then
    # task K of --pack N: the list's lines (K-1)*N+1 .. K*N, one after the other; each is tried,
    # and the task fails when any of them did
    runs=$(list_runs "${PHASE:-1}" | sed -n "$(( (RUN_INDEX - 1) * PACK + 1 )),$(( RUN_INDEX * PACK ))p")
    if [ -z "$runs" ]; then
        n=$(list_runs "${PHASE:-1}" | wc -l)
        [ "$PACK" = 1 ] && die "--run-index $RUN_INDEX: phase ${PHASE:-1} has $n runs"
        die "--run-index $RUN_INDEX: phase ${PHASE:-1} has $n runs, $(( (n + PACK - 1) / PACK )) tasks of --pack $PACK"
    fi
    st=0
    while read -r e s; do run_one "$e" "$s" </dev/null || st=1; done <<<"$runs"
    exit $st
fi

# The workers run in their own process group (job control), so a stop ends exactly them: TERM,
# then KILL after 2 s (hrl-train finishes its run on TERM); killed runs stay .part, redone next time.
set -m
xpid=""
stop() {
    echo "paper.sh: stopped" >&2
    if [ -n "$xpid" ]; then
        kill -TERM -- "-$xpid" 2>/dev/null || true
        sleep 2
        kill -KILL -- "-$xpid" 2>/dev/null || true
    fi
    exit 130
}
trap stop INT TERM
fail=0
T0=$(date +%s.%N)
# without --phase, each worker of phase 1 goes on with the transfers of the seed it just finished
[ -n "$PHASE" ] || export PAPER_CHAIN=1
for p in ${PHASE:-1 2}; do
    t0=$(date +%s.%N)
    runs=$(list_runs "$p")
    n=$(printf '%s' "$runs" | grep -c . || true)
    echo "phase $p: $n runs, $JOBS at a time, into $OUT"
    if [ "$p" = 2 ] && wanted 4-transfer && [ "$n" = 0 ]; then
        mkdir -p "$OUT/4-transfer"
        echo "no 3.1 run reached 10 successes: nothing to transfer" >"$OUT/4-transfer/SKIPPED"
        echo "phase 2: skipped (no successful 3.1 run)"
    elif [ "$p" = 2 ]; then
        rm -f "$OUT/4-transfer/SKIPPED"
    fi
    if [ "$n" -gt 0 ]; then
        printf '%s\n' "$runs" >"$OUT/.runs-phase$p"
        xargs -a "$OUT/.runs-phase$p" -P "$JOBS" -L 1 "$SELF" "${common[@]}" --run-one &
        xpid=$!
        wait "$xpid" || fail=1
        xpid=""
    fi
    t1=$(date +%s.%N)
    printf '%s phase=%s runs=%s jobs=%s wall_s=%.1f host=%s cores=%s binary=%s\n' "$(date -u +%FT%TZ)" "$p" "$n" "$JOBS" \
        "$(echo "$t1 - $t0" | awk '{ print $1 - $3 }')" "$(hostname)" "$(nproc)" "${BIN##*/}" >>"$OUT/wall.log"
    echo "    args: ${ARGS_GIVEN:-(none)}" >>"$OUT/wall.log"
done
total=$(echo "$T0 $(date +%s.%N)" | awk '{ printf "%.1f", $2 - $1 }')
printf '%s total phases=%s jobs=%s total_s=%s (%.1f min) load=%s\n' "$(date -u +%FT%TZ)" "$(echo ${PHASE:-1 2} | tr ' ' ,)" "$JOBS" \
    "$total" "$(echo "$total" | awk '{ print $1 / 60 }')" "$(cut -d' ' -f1-3 /proc/loadavg)" >>"$OUT/wall.log"
echo "paper.sh: total $total s ($(echo "$total" | awk '{ printf "%.1f", $1 / 60 }') min), $JOBS at a time, into $OUT (wall.log)"
exit $fail
