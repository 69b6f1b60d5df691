#!/usr/bin/env bash
# scripts/paper.sh's schedule (issue 19): phase 1 lists the longest experiments first, every run
# once; in a full invocation each seed's 4-transfer starts as soon as its 3.1 run has finished, not
# after the whole of phase 1; the total wall time is written to wall.log. The runs are made by a
# stand-in for hrl-train (--bin) that records when each one starts and claims 10 successes: this
# tests the scheduling only (paper_quick.sh runs the real program). Slurm array tasks packing
# several runs each (--pack N --run-index K) make every run exactly once.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
P=${PAPER_SH:-$here/scripts/paper.sh}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0 fail=0
ok() { echo "ok - $1"; pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }

cat >"$work/fake-train" <<'EOS'
#!/usr/bin/env bash
# stand-in for hrl-train: -h names --transfer; a run records "<experiment>/<seed>" and finishes
[ "${1:-}" = -h ] && { echo "  --transfer DIR"; exit 0; }
out=""; while [ $# -gt 0 ]; do [ "$1" = -o ] && out=$2; shift; done
run=${out%.part}; run=${run#$FAKE_ROOT/}
echo "$run" >>"$FAKE_ROOT/order"
sleep 0.2
printf 'trials = 20\nsuccesses = 10\ntrials_to_10th_success = 20\nwall_s = 0.2\n' >"$out/summary.ini"
printf '[run]\nmax_trials = 1000\nsuccesses = 10\n' >"$out/config.ini"
printf 'trial,result\n' >"$out/trials.csv"
EOS
chmod +x "$work/fake-train"

# 1. the list: longest first, every (experiment, seed) once
"$P" -o "$work/l" --seeds 2 --list --phase 1 >"$work/list"
first=$(head -n 1 "$work/list")
n=$(wc -l <"$work/list"); u=$(sort -u "$work/list" | wc -l)
[ "$first" = "3.3-plain 1" ] && [ "$n" = 28 ] && [ "$u" = 28 ] \
  && ok "phase 1 starts with the longest experiment (3.3-plain) and lists each of 14 x 2 runs once" \
  || bad "phase 1 list: first '$first', $n lines, $u distinct"

# 2. a full invocation: 4-transfer s1 starts while phase 1 still has runs to start
export FAKE_ROOT=$work/r
mkdir -p "$FAKE_ROOT"
"$P" -o "$FAKE_ROOT" -j 2 --seeds 2 --bin "$work/fake-train" >"$work/out" 2>&1 || bad "paper.sh with the stand-in failed: $(tail -n 2 "$work/out")"
tr=$(grep -n '^4-transfer/s1$' "$FAKE_ROOT/order" | cut -d: -f1)
src=$(grep -n '^3.1-two-joint/s1$' "$FAKE_ROOT/order" | cut -d: -f1)
last1=$(grep -vn '^4-transfer/' "$FAKE_ROOT/order" | tail -n 1 | cut -d: -f1)
total=$(grep -c . "$FAKE_ROOT/order")
if [ -n "$tr" ] && [ -n "$src" ] && [ "$tr" -gt "$src" ] && [ "$tr" -lt "$last1" ] && [ "$total" = 30 ]; then
    ok "4-transfer s1 started ${tr}th of $total, after its 3.1 run ($src) and before phase 1's last (${last1}th)"
else
    bad "order: 3.1-two-joint/s1 at ${src:-?}, 4-transfer/s1 at ${tr:-?}, phase 1's last at ${last1:-?}, $total runs"
fi
# 3. the total in the run folder
grep -q ' total .*total_s=[0-9.]*' "$FAKE_ROOT/wall.log" && grep -q 'paper.sh: total ' "$work/out" \
  && ok "wall.log and the output give the total ($(grep -o 'total_s=[0-9.]*' "$FAKE_ROOT/wall.log"))" \
  || bad "no total in wall.log: $(tail -n 2 "$FAKE_ROOT/wall.log" 2>/dev/null)"
# 4. Slurm array tasks with several runs each (--pack N): tasks 1..ceil(runs/N) together make
# every listed run exactly once, in the list's order; a task past the end is refused in one line
pk=$work/pk
FAKE_ROOT=$pk; mkdir -p "$pk"
"$P" -o "$pk" --seeds 2 --list --phase 1 | sed 's|^\([^ ]*\) \(.*\)$|\1/s\2|' >"$work/pk.want"
n=$(wc -l <"$work/pk.want"); tasks=$(( (n + 3) / 4 )); st=0
for k in $(seq 1 "$tasks"); do
    "$P" -o "$pk" --seeds 2 --bin "$work/fake-train" --phase 1 --pack 4 --run-index "$k" >"$work/pk.$k" 2>&1 || st=1
done
pk_first=$(grep -c '^start ' "$work/pk.1" || true); pk_last=$(grep -c '^start ' "$work/pk.$tasks" || true)
if [ $st = 0 ] && cmp -s "$pk/order" "$work/pk.want" && [ "$pk_first" = 4 ] && [ "$pk_last" = $((n - 4 * (tasks - 1))) ]; then
    ok "--pack 4: $tasks tasks made the $n runs of phase 1 once each, in order (task 1: 4 runs, task $tasks: $pk_last)"
else
    bad "--pack 4: exit $st, task 1 $pk_first runs, task $tasks $pk_last runs, order vs list: $(diff "$pk/order" "$work/pk.want" 2>&1 | head -n 3 | tr '\n' ' ')"
fi
set +e; msg=$("$P" -o "$pk" --seeds 2 --bin "$work/fake-train" --phase 1 --pack 4 --run-index $((tasks + 1)) 2>&1); rc=$?; set -e
[ $rc = 1 ] && [ "$(wc -l <<<"$msg")" = 1 ] && grep -q "run-index $((tasks + 1))" <<<"$msg" \
  && ok "--pack 4 --run-index $((tasks + 1)) (past the last task) refused in one line: $msg" \
  || bad "--run-index past the last task: exit $rc: $msg"
echo "paper_schedule.sh: $pass passed, $fail failed"
[ $fail -eq 0 ]
