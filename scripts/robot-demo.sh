#!/usr/bin/env bash
# The paper's Section 4 through the hardware stack, without hardware: hrl-train learns Section 3.1
# (one seed that stands up), then scripts/run-robot.sh resumes that run and drives hrl-vrobot (the
# ODE robot with the "hardware" model behind the MIT motor and pitch-sensor protocol) through
# hrl-can and the clocked 1 kHz servo in real time. The virtual robot's --auto-place plays the bench
# operator: it places the robot lying after each trial and sends `hrl-ctl start`'s OPERATOR START,
# and (--auto-clear) clears a fault of hrl-can after a second, as that operator would after a look
# (on a loaded, non-real-time machine the virtual motors can fall silent for 20 ms); each clear is
# in vrobot.log and counted at its end.
# Learning goes on until the 10th stand-up or 200 trials, as on the real robot; the run folder is
# the one run-robot.sh leaves (log.lcm, trials.csv, summary.ini, checkpoints/, report/ with plots).
#
# Usage: scripts/netns-run.sh scripts/robot-demo.sh [-s SEED] [-o DIR] [--trials N] [--sim DIR]
#   -s SEED      the 3.1 seed to learn in simulation (default 1: 10 stand-ups at trial 511)
#   -o DIR       the demo's folder (default runs/robot-demo-YYYYmmdd-HHMMSS): sim/ and robot/
#   --trials N   the hardware run's trial limit (default 200, the paper's)
#   --sim DIR    skip the simulated learning: resume this hrl-train run folder instead
#   -h           this text
# Runs inside a private network namespace (make robot-demo does that); real time: about 1 s of
# wall time per simulated second of the trials plus 1.5 s of placing each, 3-15 minutes in all.
set -euo pipefail
prog=robot-demo
here=$(cd "$(dirname "$0")/.." && pwd)
BIN=${BIN:-$here/build/bin}
seed=1
out=""
trials=200
sim=""
die() { echo "$prog: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    -s) [ $# -ge 2 ] || die "-s needs a value (see -h)"; seed=$2; shift 2 ;;
    -o) [ $# -ge 2 ] || die "-o needs a value (see -h)"; out=$2; shift 2 ;;
    --trials) [ $# -ge 2 ] || die "--trials needs a value (see -h)"; trials=$2; shift 2 ;;
    --sim) [ $# -ge 2 ] || die "--sim needs a value (see -h)"; sim=$2; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see -h)" ;;
  esac
done
[[ $seed =~ ^[0-9]+$ ]] || die "-s '$seed': expected a seed number"
[[ $trials =~ ^[1-9][0-9]*$ ]] || die "--trials '$trials': expected a positive number"
[ "${HRL_IN_NETNS:-0}" = 1 ] || die "run me through scripts/netns-run.sh (make robot-demo does)"
[ -n "$out" ] || out=$here/runs/robot-demo-$(date +%Y%m%d-%H%M%S)
case "$out" in /*) ;; *) out=$PWD/$out ;; esac
[ -e "$out/robot" ] && die "$out/robot exists: choose another -o"
mkdir -p "$out"

if [ -z "$sim" ]; then
  sim=$out/sim
  echo "$prog: 1. Section 3.1 in simulation (hrl-train, seed $seed) into $sim"
  "$BIN/hrl-train" -q --no-log -c "$here/config/experiments/3.1-two-joint.ini" -s "$seed" -o "$sim"
fi
[ -r "$sim/checkpoints/learner.ckpt" ] || die "$sim has no checkpoints/learner.ckpt"
succ=$(sed -n 's/^successes = //p' "$sim/summary.ini" 2>/dev/null || echo 0)
echo "$prog:    the simulated run: $(sed -n 's/^trials = //p' "$sim/summary.ini") trials, $succ stand-ups"

# the motors and the sensor are hardware on the robot: the virtual one must not wait for the CPU
# behind the rest of the machine (a 20 ms gap is a silent motor to hrl-can), so SCHED_FIFO where allowed
vrobot_rt=()
chrt -f 1 true 2>/dev/null && vrobot_rt=(chrt -f 70)
echo "$prog: 2. hrl-vrobot (hardware model) on a unix socket, --auto-place"
sock=$out/bus.sock
"${vrobot_rt[@]}" "$BIN/hrl-vrobot" -c "$here/config/vrobot.ini" -c "$here/config/experiments/hardware-model.ini" \
  -i "unix:$sock" --auto-place --auto-clear -v 2>"$out/vrobot.log" &
vr=$!
trap 'kill $vr 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
[ -S "$sock" ] || die "hrl-vrobot did not come up: $(tail -n 2 "$out/vrobot.log")"

echo "$prog: 3. scripts/run-robot.sh --resume $sim (hrl-can, clocked hrl-servo, learner, planner, logger)"
rc=0
"$here/scripts/run-robot.sh" -i "unix:$sock" --resume "$sim" -o "$out/robot" \
  --set run.max_trials="$trials" || rc=$?
kill -INT $vr 2>/dev/null || true
wait $vr 2>/dev/null || true
trap - EXIT
echo "$prog: the robot run: $out/robot (summary.ini, trials.csv, report/)"
echo "$prog: $(grep 'placed .* times' "$out/vrobot.log" | tail -n 1)"
[ -r "$out/robot/summary.ini" ] && sed -n 's/^/  /p' "$out/robot/summary.ini"
exit $rc
