#!/usr/bin/env bash
# hrl-train against the bare simulator, in the same benchmark run (issue 19): a whole Section 3.1
# run (config/experiments/3.1-two-joint.ini, seed TRAIN_BENCH_SEED, default 2: 540 trials, no log,
# checkpoints as configured) and build/bench/bench_sim stepping the same ODE model with nothing
# around it. Prints both real-time factors, by CPU time of the process and by wall time, and their
# ratio, the figure "hrl-train / bare ODE", with the load average it ran under. Figures only.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seed=${TRAIN_BENCH_SEED:-2}
cfg=${TRAIN_BENCH_CONFIG:-$here/config/experiments/3.1-two-joint.ini}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
get() { sed -n "s/^$2 = //p" "$1"; }
load0=$(cut -d' ' -f1 /proc/loadavg)
# bare ODE first and last, hrl-train between: a load that changes shows as the two bare figures
bare() { "$here/build/bench/bench_sim" "${TRAIN_BENCH_STEPS:-100000}" | sed -n 's/.*direct .*real-time factor \([0-9.]*\) (CPU) \/ \([0-9.]*\) (wall).*/\1 \2/p'; }
[ -x "$here/build/bench/bench_sim" ] || { echo "train_speed.sh: $here/build/bench/bench_sim not built (make bench builds it)" >&2; exit 1; }
read -r b1c b1w <<<"$(bare)"
[ -n "$b1c" ] || { echo "train_speed.sh: bench_sim printed no real-time factor" >&2; exit 1; }
/usr/bin/time -f "%e %U %S" -o "$work/time" "${TRAIN_BIN:-$here/build/bin/hrl-train}" -q --no-log -c "$cfg" -s "$seed" -o "$work/run" "$@"
# TRAIN_BIN_BASE: another hrl-train (an older build) on the same run right after, its CPU time as a
# ratio to this one's in the same benchmark run (both must give the same trials)
base=""
read -r tw tu ts <"$work/time"
if [ -n "${TRAIN_BIN_BASE:-}" ]; then
    /usr/bin/time -f "%e %U %S" -o "$work/time.base" "$TRAIN_BIN_BASE" -q --no-log -c "$cfg" -s "$seed" -o "$work/base" "$@"
    read -r bw_ bu_ bs_ <"$work/time.base"
    same=differ
    cmp -s "$work/run/trials.csv" "$work/base/trials.csv" && same="the same"
    base=$(awk -v a="$tu" -v b="$ts" -v c="$bu_" -v d="$bs_" -v s="$same" 'BEGIN { printf "%.2f (CPU: %.2f s against %.2f s; trials.csv %s)", (a + b) / (c + d), a + b, c + d, s }')
fi
read -r b2c b2w <<<"$(bare)"
read -r tw tu ts <"$work/time"
sim=$(get "$work/run/summary.ini" simulated_s)
trials=$(get "$work/run/summary.ini" trials)
load1=$(cut -d' ' -f1 /proc/loadavg)
awk -v sim="$sim" -v tw="$tw" -v tu="$tu" -v ts="$ts" -v b1c="$b1c" -v b1w="$b1w" -v b2c="$b2c" -v b2w="$b2w" \
    -v n="$trials" -v seed="$seed" -v l0="$load0" -v l1="$load1" -v base="$base" -v cfgname="$(basename "$cfg")" 'BEGIN {
  bc = (b1c + b2c) / 2; bw = (b1w + b2w) / 2; tc = sim / (tu + ts); tww = sim / tw
  printf "hrl-train, whole run of %s (seed %d: %d trials, %.1f s simulated), load average %s -> %s:\n", cfgname, seed, n, sim, l0, l1
  printf "  bare ODE (bench_sim direct)  : real-time factor %7.1f (CPU) %7.1f (wall)  [before %.1f/%.1f, after %.1f/%.1f]\n", bc, bw, b1c, b1w, b2c, b2w
  printf "  hrl-train                    : real-time factor %7.1f (CPU) %7.1f (wall)  [%.2f s wall, %.2f s user, %.2f s sys]\n", tc, tww, tw, tu, ts
  printf "  hrl-train / bare ODE         : %.2f (CPU)  %.2f (wall)\n", tc / bc, tww / bw
  if (base != "") printf "  hrl-train / TRAIN_BIN_BASE    : %s\n", base }'
