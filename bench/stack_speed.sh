#!/usr/bin/env bash
# Speed of learning runs, both ways, in the same benchmark run: hrl-train (one process, one core)
# against the multi-process lockstep stack over LCM (private network), on the same config, seed and
# number of trials. Prints real-time factors, the stack's messages per second, and the wall time to
# the 10th success when a run gets there. Figures only. STACK_BENCH_TRIALS (default 60) sets the size.
# Then the time to the 10th success both ways: Section 3.1 (config/experiments/3.1-two-joint.ini),
# seed STACK_BENCH_T10_SEED (default 2: 540 trials), up to 1000 trials; STACK_BENCH_T10=0 skips it
# (the stack takes 2-3 min here).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
n=${STACK_BENCH_TRIALS:-60}
seed=${STACK_BENCH_SEED:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
get() { sed -n "s/^$2 = //p" "$1"; }

t0=$(date +%s.%N)
"$here/build/bin/hrl-train" -q -s "$seed" -o "$work/train" --set run.max_trials="$n"
t1=$(date +%s.%N)
"$here/scripts/run-sim.sh" -s "$seed" -o "$work/stack" --set run.max_trials="$n" --no-report >"$work/stack.out" 2>&1
t2=$(date +%s.%N)

sim_t=$(get "$work/train/summary.ini" simulated_s)
sim_s=$(get "$work/stack/summary.ini" simulated_s)
wall_t=$(awk -v a="$t0" -v b="$t1" 'BEGIN{print b-a}')
wall_s=$(get "$work/stack/summary.ini" wall_s)
msgs=$(get "$work/train/summary.ini" messages)
echo "stack speed over $n trials (seed $seed), $(nproc) cores:"
awk -v st="$sim_t" -v wt="$wall_t" -v ss="$sim_s" -v ws="$wall_s" -v m="$msgs" 'BEGIN{
  printf "  hrl-train          : %8.1f s simulated in %7.2f s wall  real-time factor %7.1f\n", st, wt, st/wt
  printf "  lockstep LCM stack : %8.1f s simulated in %7.2f s wall  real-time factor %7.1f\n", ss, ws, ss/ws
  printf "  stack messages/s   : %8.0f  (%d messages between processes; lcm-logger also receives each)\n", m/ws, m
  printf "  ratio hrl-train / stack speed: %.1f\n", (st/wt)/(ss/ws) }'
for w in train stack; do
  t10=$(get "$work/$w/summary.ini" trials_to_10th_success)
  if [ -n "$t10" ]; then echo "  $w: 10th success at trial $t10"; else echo "  $w: no 10th success within $n trials"; fi
done

# ---- the stack's scheduling and transport, side by side (issue 19) ----------------------------
# pinned (run-sim.sh's default: the lockstep chain on one CPU, the logger on the other) against no
# pinning, and LCM's mpudpm provider against udpm, each over the same trials
if [ "${STACK_BENCH_VARIANTS:-1}" = 1 ]; then
  unpin=()
  for p in sim servo learner planner logger; do unpin+=(--set "rt.${p}_cpu=-1"); done
  s=$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')
  mp="mpudpm://239.255.$(((s >> 8) & 255)).$((s & 255)):$((20000 + s % 40000))?ttl=0"
  echo "the stack over $n trials, each way (the trials must be hrl-train's):"
  for v in pinned unpinned mpudpm; do
    extra=() url=()
    [ $v = unpinned ] && extra=("${unpin[@]}")
    [ $v = mpudpm ] && url=(env "LCM_URL=$mp")
    "${url[@]}" "$here/scripts/run-sim.sh" -s "$seed" -o "$work/v-$v" --set run.max_trials="$n" "${extra[@]}" --no-report \
      >"$work/v-$v.out" 2>&1 || { echo "  $v: run-sim failed: $(tail -n 1 "$work/v-$v.out")"; continue; }
    same=differ; cmp -s "$work/train/trials.csv" "$work/v-$v/trials.csv" && same=identical
    awk -v v="$v" -v ss="$(get "$work/v-$v/summary.ini" simulated_s)" -v ws="$(get "$work/v-$v/summary.ini" wall_s)" -v same="$same" \
      'BEGIN { printf "  %-9s: %7.1f s simulated in %7.2f s wall  real-time factor %6.1f  trials %s\n", v, ss, ws, ss / ws, same }'
  done
  echo "  (load average $(cut -d' ' -f1-3 /proc/loadavg))"
fi

# ---- the time to the 10th success, both ways --------------------------------------------------
[ "${STACK_BENCH_T10:-1}" = 1 ] || exit 0
s10=${STACK_BENCH_T10_SEED:-2}
cfg="$here/config/experiments/3.1-two-joint.ini"
t0=$(date +%s.%N)
"$here/build/bin/hrl-train" -q -c "$cfg" -s "$s10" -o "$work/t10train" --no-log
t1=$(date +%s.%N)
"$here/scripts/run-sim.sh" -c "$cfg" -s "$s10" -o "$work/t10stack" --no-report --no-log >"$work/t10stack.out" 2>&1
t2=$(date +%s.%N)
echo "time to the 10th success, Section 3.1 (3.1-two-joint.ini), seed $s10:"
for w in train stack; do
  d="$work/t10$w"
  t10=$(get "$d/summary.ini" trials_to_10th_success)
  if [ "$w" = train ]; then a=$t0 b=$t1; else a=$t1 b=$t2; fi
  awk -v w="$w" -v t10="${t10:--}" -v tr="$(get "$d/summary.ini" trials)" -v sim="$(get "$d/summary.ini" simulated_s)" \
      -v a="$a" -v b="$b" 'BEGIN { printf "  %-5s: 10th success at trial %s (%s trials, %.1f simulated min) in %.1f s wall\n",
      w, t10, tr, sim / 60, b - a }'
done
if cmp -s "$work/t10train/trials.csv" "$work/t10stack/trials.csv"; then
  echo "  the two runs' trials are identical"
else
  echo "  the two runs' trials differ (see docs/reliability.md, section 7)"
fi
