#!/usr/bin/env bash
# The make-paper bound (issue 19, docs/speed.md): the bare simulator's real-time factor
# (build/bench/bench_sim, the direct stepper, CPU time) times the simulated seconds of every run of a
# finished make paper gives the least CPU time make paper can take with this simulator; divided by
# the cores, the least wall time. Printed beside what that make paper took (its wall.log and its
# runs' own wall times) and the 10-minute goal, all as ratios of figures of this run, with the load
# average. PAPER_BOUND_DIR: the make paper folder (default runs/paper). Figures only.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
dir=${PAPER_BOUND_DIR:-$here/runs/paper}
cores=${PAPER_BOUND_CORES:-$(nproc)}
goal=${PAPER_BOUND_GOAL_S:-600}
get() { sed -n "s/^$2 = //p" "$1" | head -n 1; }
shopt -s nullglob
files=("$dir"/*/s*/summary.ini)
if [ ${#files[@]} -eq 0 ]; then
    echo "paper_bound: no make paper runs in $dir (make paper, or PAPER_BOUND_DIR=...): nothing to bound"
    exit 0
fi
sim=0 wall=0 n=0
for f in "${files[@]}"; do
    case $f in *.part/*) continue ;; esac
    sim=$(awk -v a="$sim" -v b="$(get "$f" simulated_s)" 'BEGIN { printf "%.3f", a + b }')
    wall=$(awk -v a="$wall" -v b="$(get "$f" wall_s)" 'BEGIN { printf "%.3f", a + b }')
    n=$((n + 1))
done
total=""
# the last "total" line's total_s= (scripts/paper.sh writes it; paper-report.sh reads it the same way)
[ -f "$dir/wall.log" ] && total=$(awk '$2 == "total" { for (i = 3; i <= NF; i++) if ($i ~ /^total_s=/) t = substr($i, 9) } END { print t }' "$dir/wall.log")
load0=$(cut -d' ' -f1 /proc/loadavg)
bare() { "$here/build/bench/bench_sim" "${PAPER_BOUND_STEPS:-100000}" | sed -n 's/.*direct .*real-time factor \([0-9.]*\) (CPU) \/ \([0-9.]*\) (wall).*/\1 \2/p'; }
read -r b1c b1w <<<"$(bare)"
read -r b2c b2w <<<"$(bare)"
load1=$(cut -d' ' -f1 /proc/loadavg)
awk -v sim="$sim" -v wall="$wall" -v n="$n" -v total="$total" -v b1="$b1c" -v b2="$b2c" \
    -v w1="$b1w" -v w2="$b2w" -v cores="$cores" -v goal="$goal" -v l0="$load0" -v l1="$load1" -v dir="$dir" 'BEGIN {
  bc = (b1 + b2) / 2; bw = (w1 + w2) / 2
  cpu = sim / bc; least = cpu / cores
  printf "make-paper bound, %d runs of %s (%.0f simulated s), load average %s -> %s:\n", n, dir, sim, l0, l1
  printf "  bare ODE (bench_sim direct)       : real-time factor %.1f (CPU) %.1f (wall)  [%.1f/%.1f, %.1f/%.1f]\n", bc, bw, b1, w1, b2, w2
  printf "  least CPU time (simulated / bare) : %.0f s\n", cpu
  printf "  least wall time on %d cores        : %.0f s = %.2f of the %d s goal\n", cores, least, least / goal, goal
  printf "  the runs own wall times, summed   : %.0f s = %.2f of the least CPU time (their real-time factor %.1f)\n", wall, wall / cpu, sim / wall
  if (total != "") printf "  that make paper took (wall.log)   : %.0f s = %.2f of the least wall time\n", total, total / least
}'
