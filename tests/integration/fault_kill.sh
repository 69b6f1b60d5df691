#!/usr/bin/env bash
# hrl-learner or hrl-planner killed (SIGKILL) in the lockstep stack. Part 1, bare processes (no
# supervisor): what the servo and the sim do, timed. Part 2: under scripts/run-sim.sh, killed
# mid-trial and at a trial boundary, then restarted with --resume from the run folder's checkpoints;
# the resumed run must finish, and its final checkpoints are compared (cmp) with those of an
# uninterrupted hrl-train run with the same seed and trial count: they must be identical (the planner
# saves its state at the trial's end, before the next trial draws; a resume takes the newest pair of
# checkpoints saved at the same trial). STRICT=0 only reports a difference.
# Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=$here/build/bin
seed=${SEED:-5}
trials=${TRIALS:-12}
kill_at=${KILL_AT:-5}     # trials ended before the kill
tmo=${SERVO_TIMEOUT_S:-3} # the servo's lockstep_timeout_s in part 1 (default config: 10 s)
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
pass=0
fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
now() { date +%s.%N; }
dt() { awk -v a="$1" -v b="$2" 'BEGIN{printf "%.2f", b-a}'; }
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
# waits until FILE has at least N lines, at most S seconds
wait_lines() { local i; for i in $(seq $(($3 * 200))); do [ "$(lines "$1")" -ge "$2" ] && return 0; sleep 0.005; done; return 1; }
alive() { kill -0 "$1" 2>/dev/null; }

# ---- Part 1: bare processes -------------------------------------------------------------------
part1() { # part1 learner|planner
  local victim=$1 d=$work/bare-$1
  mkdir -p "$d"
  "$here/build/tests/fault_garbage" --watch 120 >"$d/watch.out" 2>&1 & local wpid=$!
  pids+=($wpid)
  "$BIN/hrl-sim" >"$d/sim.log" 2>&1 & local sim=$!
  "$BIN/hrl-servo" --mode lockstep --set servo.lockstep_timeout_s="$tmo" >"$d/servo.log" 2>&1 & local servo=$!
  "$BIN/hrl-learner" -s "$seed" -o "$d" >"$d/learner.log" 2>&1 & local learner=$!
  "$BIN/hrl-planner" -s "$seed" -o "$d" --set run.max_trials="$trials" >"$d/planner.log" 2>&1 & local planner=$!
  pids+=($sim $servo $learner $planner)
  # trials.csv has a header line: kill_at + 1 lines = kill_at trials ended; then into the next trial
  wait_lines "$d/trials.csv" $((kill_at + 1)) 60 || { bad "bare stack: no progress"; return; }
  sleep 0.2
  local v=$learner
  [ "$victim" = planner ] && v=$planner
  kill -KILL $v
  local t0 t1
  t0=$(now)
  local servo_rc=none
  for _ in $(seq $(((tmo + 5) * 20))); do alive $servo || break; sleep 0.05; done
  t1=$(now)
  if alive $servo; then
    echo "  hrl-$victim killed mid-trial: hrl-servo still running $(dt "$t0" "$t1") s later (not waiting on an answer: no state arrives)"
    servo_rc=running
  else
    set +e; wait $servo; servo_rc=$?; set -e
    echo "  hrl-$victim killed mid-trial: hrl-servo exited $servo_rc after $(dt "$t0" "$t1") s: $(tail -n 1 "$d/servo.log")"
  fi
  local sim_state=exited
  alive $sim && sim_state="running, idle (steps only on a command)"
  echo "  hrl-sim: $sim_state"
  # the sim and what is left must end on SIGTERM, promptly
  local t2
  t2=$(now)
  for p in $sim $servo $learner $planner; do alive $p && kill -TERM $p 2>/dev/null || true; done
  for _ in $(seq 40); do alive $sim || alive $servo || alive $learner || alive $planner || break; sleep 0.05; done
  local left=""
  for p in $sim $servo $learner $planner; do alive $p && left="$left $p"; done
  echo "  the rest ended on SIGTERM within $(dt "$t2" "$(now)") s${left:+ (still alive:$left)}"
  kill -TERM $wpid 2>/dev/null || true
  wait $wpid 2>/dev/null || true
  local zeros
  zeros=$(sed -n 's/.* zero_mode=\([0-9]*\).*/\1/p' "$d/watch.out")
  [ -n "$left" ] && bad "$victim killed: processes did not end on SIGTERM:$left"
  grep -q "bad=0 " "$d/watch.out" || bad "$victim killed: a non-finite or too large command: $(cat "$d/watch.out")"
  if [ "$servo_rc" = 1 ]; then
    [ "${zeros:-0}" -ge 3 ] && ok "$victim killed: servo timed out, sent zero torque ($zeros MODE_ZERO) and exited 1" \
      || bad "$victim killed: servo exited without zero-torque commands ($(cat "$d/watch.out"))"
  elif [ "$servo_rc" = running ]; then
    ok "$victim killed: the servo had no state waiting for an answer and stays idle (no command is sent)"
  else
    bad "$victim killed: servo exit status $servo_rc"
  fi
}

# ---- Part 2: kill under run-sim.sh, resume, compare -------------------------------------------
"$BIN/hrl-train" -q -s "$seed" -o "$work/ref" --set run.max_trials="$trials"

# both checkpoint files begin with a framed block (magic, version, u64 length) whose payload starts
# with variant (i32) and trial (i32): the trial is at byte 20
ckpt_trial() { od -An -t d4 -j 20 -N 4 "$1" | tr -d ' '; }
child_of() { pgrep -P "$1" -x "$2" | head -n 1; }

part2() { # part2 learner|planner mid|boundary
  local victim=$1 when=$2 d=$work/kill-$1-$2
  "$here/scripts/run-sim.sh" -s "$seed" -o "$d/a" --set run.max_trials="$trials" --no-report --no-log \
    >"$d.out" 2>&1 & local rs=$!
  pids+=($rs)
  wait_lines "$d/a/trials.csv" $((kill_at + 1)) 120 || { bad "$victim $when: no progress"; return; }
  [ "$when" = mid ] && sleep 0.05
  local v
  v=$(child_of $rs "hrl-$victim")
  [ -n "$v" ] || { bad "$victim $when: no hrl-$victim process"; return; }
  kill -KILL "$v"
  local t0
  t0=$(now)
  set +e; wait $rs; local rc=$?; set -e
  local ended
  ended=$(($(lines "$d/a/trials.csv") - 1))
  echo "  $victim killed $when (after $ended trials): run-sim exited $rc after $(dt "$t0" "$(now)") s: $(grep -m1 'died first' "$d.out" | cut -c1-100)"
  [ $rc -ne 0 ] || bad "$victim $when: run-sim reported success after a kill"
  local lt pt
  lt=$(ckpt_trial "$d/a/checkpoints/learner.ckpt")
  pt=$(ckpt_trial "$d/a/checkpoints/planner.ckpt")
  echo "  checkpoints left: learner.ckpt of trial $lt, planner.ckpt of trial $pt"
  "$here/scripts/run-sim.sh" -s "$seed" -o "$d/b" --set run.max_trials="$trials" --no-report --no-log \
    --resume "$d/a/checkpoints" >"$d.resume.out" 2>&1 || { bad "$victim $when: the resumed run failed: $(tail -n 3 "$d.resume.out")"; return; }
  local resumed
  # a resumed run in a new folder writes trials.csv with its header, then its own trials
  resumed=$(($(lines "$d/b/trials.csv") - 1))
  local same=1
  for c in learner planner; do cmp -s "$d/b/checkpoints/$c.ckpt" "$work/ref/checkpoints/$c.ckpt" || same=0; done
  # the resumed run's trials are the tail of the reference's
  tail -n "$resumed" "$work/ref/trials.csv" | cmp -s - <(tail -n +2 "$d/b/trials.csv") || same=0
  head -n 1 "$d/b/trials.csv" | cmp -s - <(head -n 1 "$work/ref/trials.csv") || same=0
  ok "$victim killed $when: the run resumed from its checkpoints and finished ($resumed more trials)"
  if [ $same = 1 ]; then
    ok "$victim killed $when: final checkpoints and trials identical to the uninterrupted run"
  elif [ "${STRICT:-1}" = 1 ]; then
    bad "$victim killed $when: final state differs from the uninterrupted run"
  else
    echo "KNOWN: $victim killed $when: final state differs from the uninterrupted run (docs/reliability.md; STRICT=1 fails)"
  fi
}

echo "Part 1: bare processes, servo lockstep_timeout_s = $tmo"
part1 learner
part1 planner
echo "Part 2: under run-sim.sh, seed $seed, $trials trials, killed after $kill_at"
for v in learner planner; do
  for w in boundary mid; do part2 $v $w; done
done
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
