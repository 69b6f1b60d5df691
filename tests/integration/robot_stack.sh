#!/usr/bin/env bash
# The whole robot stack end to end, as docs/operating.md's bring-up runs it, without hardware:
# scripts/run-robot.sh (hrl-can, the clocked 1 kHz hrl-servo, hrl-learner, hrl-planner waiting for
# the operator, lcm-logger) resumed from a transferred controller, against hrl-vrobot (the
# "hardware" model behind the MIT motor protocol) over the unix-socket transport, in real time.
# Trials as the operator runs them: `place` (on hrl-vrobot's --control FIFO), then `hrl-ctl start`;
# three at least, and on until the first stand-up (at most MAX_TRIALS, 25), then `hrl-ctl quit`. The
# learned controllers stand up in about 1 trial of 5 (hrl-train on this model: 10 of the first 44
# after the transfer, 11 of trials 201-250), so three trials alone would miss a stand-up half of
# the time; 25 miss it with a chance of 0.2% at that rate. Checks (the oracle of the trial
# protocol, docs/stack.md):
#   - each trial ends with its own outcome (success, fall or time-out: no abort, no trial that never
#     starts), numbered 1, 2, 3, ... as a --new-run, and one stands up;
#   - every ROBOT_STATE and JOINT_COMMAND during a trial carries that trial's number (the one the
#     planner started), ticks rise within it, and the learner stepped in every trial;
#   - the controller is the one hrl-train stood up with on the same model (so a stand-up here is
#     the CAN path reproducing it, not luck).
# No time is asserted. Runs in the private network (make test does that).
set -euo pipefail
cd "$(dirname "$0")/../.."
here=$PWD
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
BIN=$here/build/bin
T=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$T"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$T"/robot/*.log "$T"/vrobot.log "$T"/run-robot.err; do [ -f "$f" ] && sed "s|^|  ${f##*/}: |" "$f" | tail -n 5; done; exit 1; }

echo "1. a transferred controller: Section 3.1 in hrl-train (seed 1), then Section 4's transfer on the hardware model until it stands up"
"$BIN/hrl-train" -q --no-log -c config/experiments/3.1-two-joint.ini -s 1 -o "$T/sim" >/dev/null
"$BIN/hrl-train" -q --no-log -c config/experiments/hardware-model.ini -c config/experiments/4-hardware.ini \
  --transfer "$T/sim/checkpoints" -s 1 -o "$T/hw" >/dev/null
hw_succ=$(sed -n 's/^successes = //p' "$T/hw/summary.ini")
echo "   hrl-train on the hardware model: $(sed -n 's/^trials = //p' "$T/hw/summary.ini") trials, $hw_succ stand-ups"
[ "${hw_succ:-0}" -ge 1 ] || fail "the controller never stood up in hrl-train: nothing to reproduce"

# the motors and the sensor are hardware on the robot: the virtual one must not wait for the CPU
# behind the rest of the machine (a 20 ms gap is a silent motor to hrl-can), so SCHED_FIFO where allowed
vrobot_rt=()
chrt -f 1 true 2>/dev/null && vrobot_rt=(chrt -f 70)
echo "2. hrl-vrobot (hardware model) on a unix socket, with the operator's --control FIFO"
"${vrobot_rt[@]}" "$BIN/hrl-vrobot" -c config/vrobot.ini -c config/experiments/hardware-model.ini -i "unix:$T/bus.sock" \
  --control "$T/ctl" -v 2>"$T/vrobot.log" &
pids+=($!)
for _ in $(seq 50); do [ -S "$T/bus.sock" ] && [ -p "$T/ctl" ] && break; sleep 0.1; done
[ -S "$T/bus.sock" ] || fail "hrl-vrobot did not come up"

MAX_TRIALS=${MAX_TRIALS:-25}
echo "3. scripts/run-robot.sh -i unix:... --resume (3 trials at least, on to the first stand-up, at most $MAX_TRIALS)"
"$here/scripts/run-robot.sh" -i "unix:$T/bus.sock" --resume "$T/hw" -o "$T/robot" \
  --set run.max_trials="$MAX_TRIALS" >"$T/run-robot.out" 2>"$T/run-robot.err" &
rr=$!
pids+=($rr)
url=$(sed -n 's/^url = //p' config/robot-hw.ini | head -n 1)
ctl() { "$BIN/hrl-ctl" --lcm "$url" "$@"; }
# hrl-can starts disarmed (held as under an e-stop): the operator arms it with clear once it has
# probed the motors, then waits for it to run (hrl-ctl status: its CAN line) before the first start
up=0
for _ in $(seq 30); do
  line=$(ctl status 2>/dev/null | grep -i '^can ' || true)
  case "$line" in *RUNNING*) up=1; break ;; *ESTOP*) ctl clear >/dev/null 2>&1 || true ;; esac
done
[ $up = 1 ] || fail "hrl-can never reported 'running' in hrl-ctl status"
trials_done() { [ -f "$T/robot/trials.csv" ] && echo $(($(wc -l <"$T/robot/trials.csv") - 1)) || echo 0; }
stood=0
for n in $(seq "$MAX_TRIALS"); do
  [ $n -gt 3 ] && [ $stood = 1 ] && break
  echo place >"$T/ctl"
  sleep 1.2 # the placing (0.5 s) and the robot settling
  status=$(ctl start 2>&1) || fail "hrl-ctl start: $status"
  # the operator's view while the trial runs: it names this trial, not the simulation's count
  [ $n -le 3 ] && echo "   trial $n: hrl-ctl status: $(ctl status 2>/dev/null | grep '^trial' || echo nothing)"
  for _ in $(seq 300); do [ "$(trials_done)" -ge $n ] && break; sleep 0.1; done
  [ "$(trials_done)" -ge $n ] || fail "trial $n did not end within 30 s"
  last=$(tail -n 1 "$T/robot/trials.csv")
  echo "   trial $n: $last"
  case "$last" in *,success,*) stood=1 ;; esac
done
ran=$(trials_done)
[ "$ran" -lt "$MAX_TRIALS" ] && ctl quit >/dev/null
for _ in $(seq 100); do kill -0 $rr 2>/dev/null || break; sleep 0.1; done
kill -0 $rr 2>/dev/null && fail "the run did not end after its $ran trials: $(tail -n 3 "$T/robot/trials.csv")"
rc=0; wait $rr || rc=$?
[ $rc = 0 ] || fail "run-robot.sh exited $rc: $(tail -n 3 "$T/run-robot.err")"

echo "4. checks"
res=0
check() { if eval "$1"; then echo "ok: $2"; else echo "FAIL: $2 ($1)"; res=1; fi; }
csv=$T/robot/trials.csv
check "[ $ran -ge 3 ]" "$ran trials recorded"
check "[ \"\$(cut -d, -f1 \"$csv\" | tail -n +2 | tr '\n' ' ')\" = \"$(seq -s ' ' 1 "$ran") \" ]" "numbered 1 to $ran (a new run, not the simulation's count)"
check "! tail -n +2 \"$csv\" | cut -d, -f2 | grep -qv -e success -e fall -e timeout" \
  "each ended with its own outcome (success, fall or time-out)"
check "tail -n +2 \"$csv\" | cut -d, -f2 | grep -q success" "at least one stood up"
"$BIN/hrl-report" -i "$T/robot/log.lcm" -o "$T/rep" --no-plots >"$T/report.out" 2>&1 || fail "hrl-report: $(tail -n 2 "$T/report.out")"
# the log, per channel in the order logged: (trial, tick) never goes back (the trial is the
# planner's, the tick the servo's; a state is stamped with its command's), only trials the planner
# started appear, and each of them has its states and commands
for ch in ROBOT_STATE JOINT_COMMAND; do
  read -r n back trials < <(awk -F, -v ran="$ran" '
    NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "trial") ct = i; if ($i == "tick") ck = i }; next }
    { tr = $ct + 0; tk = $ck + 0; n++
      if (tr < ptr || (tr == ptr && tk < ptk) || tr > ran) back++
      ptr = tr; ptk = tk; seen[tr]++ }
    END { m = 0; for (k = 1; k <= ran; k++) if (seen[k] >= 100) m++; print n + 0, back + 0, m }' \
    "$T/rep/$ch.csv")
  check "[ \"${n:-0}\" -gt 1000 ] && [ \"${back:-1}\" = 0 ] && [ \"${trials:-0}\" = $ran ]" \
    "$ch: ${n:-0} messages, ${back:-?} going back in (trial, tick) or of a trial not started, ${trials:-0} of $ran trials with 100 or more"
done
steps=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "steps") c = i; next } c && $c > m { m = $c } END { print m + 0 }' "$T/rep/LEARNER_STATUS.csv")
check "[ \"${steps:-0}\" -gt 100 ]" "the learner stepped (${steps:-0} steps)"
kill -INT "${pids[0]}" 2>/dev/null; wait "${pids[0]}" 2>/dev/null || true
check "grep -q 'placed $ran times' \"$T/vrobot.log\"" \
  "hrl-vrobot was placed before each trial"
if [ $res = 0 ]; then echo "robot_stack: all checks held"; else
  # what each process said, for the cause (a loaded machine once gave an abort at 48 ms, not seen again)
  cat "$T/run-robot.err"
  for f in "$T"/robot/*.log "$T"/vrobot.log; do [ -f "$f" ] && grep -v '^trial ' "$f" | sed "s|^|  ${f##*/}: |" | tail -n 15; done
  grep -h 'abort\|not ready\|NOT_READY\|fault' "$T"/robot/*.log 2>/dev/null | head -n 20 || true
fi
exit $res
