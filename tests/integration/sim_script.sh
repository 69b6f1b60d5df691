#!/usr/bin/env bash
# scripts/run-sim.sh: each process started with the priority and CPU the config gives it ([rt]
# <proc>_priority, <proc>_cpu), the processes given the config without those keys, and a bad value
# refused with a one-line error. Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0 fail=0
ok() { echo "ok - $1"; pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }
cat >"$work/exp.ini" <<INI
[config]
include = $here/config/experiments/3.1-two-joint.ini
[run]
max_trials = 2
[rt]
learner_cpu = 0
planner_cpu = 1
INI
prio=0; chrt -f 3 true 2>/dev/null && prio=3
"$here/scripts/run-sim.sh" -c "$work/exp.ini" -o "$work/run" --set rt.sim_priority=$prio --no-report \
  >"$work/out" 2>&1 && ok "a run with [rt] scheduling keys finishes" || { bad "the run failed"; tail -n 5 "$work/out"; }
c=$work/run/commands.txt
grep -q "^learner: taskset -c 0 .*hrl-learner" "$c" && ok "hrl-learner on CPU 0 (from the file)" || bad "learner CPU: $(grep learner "$c")"
grep -q "^planner: .*taskset -c 1 .*hrl-planner" "$c" && ok "hrl-planner on CPU 1" || bad "planner CPU: $(grep planner "$c")"
if [ $prio -gt 0 ]; then
  grep -q "^sim: .*chrt -f 3 .*hrl-sim" "$c" && ok "hrl-sim SCHED_FIFO 3 (from --set)" || bad "sim priority: $(grep '^sim' "$c")"
fi
grep -q "_cpu\|_priority" "$work/run/stack.ini" && bad "stack.ini still has the script's keys" || ok "the processes' config has no [rt] <proc>_ keys"
[ "$(sed -n 's/^trials = //p' "$work/run/summary.ini")" = 2 ] && ok "2 trials ran" || bad "trials: $(cat "$work/run/summary.ini")"
set +e
msg=$("$here/scripts/run-sim.sh" -c "$work/exp.ini" -o "$work/bad" --set rt.servo_cpu=99 2>&1); rc=$?
set -e
[ $rc -eq 1 ] && [ "$(wc -l <<<"$msg")" -eq 1 ] && grep -q "servo_cpu" <<<"$msg" && ok "a CPU the machine lacks: one line, exit 1" || bad "bad CPU: rc $rc: $msg"
# lcm-logger is supervised: killed mid-run, the run stops with exit 1 and says so
rm -rf "$work/lg"
"$here/scripts/run-sim.sh" -c "$work/exp.ini" -o "$work/lg" --set run.max_trials=25 --no-report >"$work/lg.out" 2>&1 &
rs=$!
lpid=""
for _ in $(seq 300); do
  lpid=$(pgrep -f "lcm-logger .*$work/lg/log.lcm" || true)
  [ -n "$lpid" ] && [ -f "$work/lg/trials.csv" ] && [ "$(wc -l <"$work/lg/trials.csv")" -ge 4 ] && break
  sleep 0.1
done
[ -n "$lpid" ] && kill -9 $lpid
set +e; wait $rs; rc=$?; set -e
[ $rc -ne 0 ] && grep -q "lcm-logger died" "$work/lg.out" && ok "lcm-logger killed mid-run: run-sim exits $rc and says so" ||
  bad "lcm-logger killed: run-sim exit $rc, output: $(tail -n 3 "$work/lg.out" | tr '\n' ' ')"

# an -o folder that holds a run is refused, nothing in it changes; --resume keeps its record aside
sum_before=$(sha256sum "$work/run/log.lcm" "$work/run/summary.ini")
set +e; msg=$("$here/scripts/run-sim.sh" -c "$work/exp.ini" -o "$work/run" --no-report 2>&1); rc=$?; set -e
[ $rc -eq 1 ] && [ "$(wc -l <<<"$msg")" -eq 1 ] && grep -q -- "--force" <<<"$msg" &&
  [ "$(sha256sum "$work/run/log.lcm" "$work/run/summary.ini")" = "$sum_before" ] &&
  ok "run-sim -o on a run folder: refused in one line, nothing changed" || bad "run-sim -o on a run folder: rc $rc: $msg"
cp "$work/run/log.lcm" "$work/first.lcm"
"$here/scripts/run-sim.sh" -c "$work/exp.ini" -o "$work/run" --resume "$work/run/checkpoints" --set run.max_trials=3 \
  --no-report >"$work/resume.out" 2>&1 && cmp -s "$work/first.lcm" "$work/run/previous-1/log.lcm" &&
  ok "run-sim --resume into it keeps the earlier log in previous-1/" || bad "resume: $(tail -n 2 "$work/resume.out" | tr '\n' ' '); $(ls "$work/run")"
[ ! -e "$work/run/stack.pid" ] && ok "stack.pid is gone after the run" || bad "stack.pid left behind"
echo "sim_script.sh: $pass passed, $fail failed"
[ $fail -eq 0 ]
