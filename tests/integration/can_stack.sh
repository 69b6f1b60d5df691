#!/usr/bin/env bash
# The CAN path without a CAN kernel: hrl-vrobot (the ODE sim behind the MIT motor and pitch-sensor
# protocol) <-unix seqpacket, struct can_frame-> hrl-can <-LCM-> hrl-servo (clocked) with
# can_vmtool playing the learner's posture. Checks from the LCM log: the posture reached, every
# published state against the virtual robot's truth, and after hrl-servo is killed the watchdog's
# zero -> damp -> disabled; then hrl-can's SIGTERM exit. Timing figures are printed, not asserted.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
bus="unix:$tmp/bus.sock"
# the shank welded upright without ground: a robot on a stand, so the posture is the servo's to hold
# the supine reading on the stand: the postures and figures below were set for its gravity torques
rig=(--set vrobot.start_deg=0,0,0 --set sim.fixture=weld_shank --set sim.ground=false --set robot.hip_sign=1)
# the motors reply on their own ids (CubeMars AK V1.x) here, on the master id in fault_can.sh: hrl-can's
# reply_id = auto must learn either
rig+=(--set vrobot.reply_id=motor)

build/bin/hrl-vrobot -c config/vrobot.ini -i "$bus" "${rig[@]}" --truth VROBOT_TRUTH -v 2>"$tmp/vrobot.err" &
vr=$!; pids+=($vr)
for _ in $(seq 50); do [ -S "$tmp/bus.sock" ] && break; sleep 0.1; done
lcm-logger -q "$tmp/session.lcm" & lg=$!; pids+=($lg)
# a shared 2-core machine stalls a process for tens of ms at times: silence means 100 ms here
build/bin/hrl-can -c config/can.ini -i "$bus" --armed --set can.reply_timeout_periods=100 --set can.max_lost_replies=100 \
  --set pitch.timeout_periods=100 -v >"$tmp/can.out" 2>"$tmp/can.err" &
cn=$!; pids+=($cn)
sleep 0.5
build/bin/hrl-servo -c config/servo.ini --mode clocked >"$tmp/servo.out" 2>"$tmp/servo.err" &
sv=$!; pids+=($sv)
# the hold: 4000 states (4 s simulated), 30 s of wall time at most
timeout 30 build/tests/can_vmtool posture --hip -20 --knee 10 --until-states 4000 2>"$tmp/posture.err" || true
kill $sv; wait $sv || true
sleep 1.5   # wd_zero 5 + wd_damp 50 + wd_disable 1000 periods
kill $cn; crc=0; wait $cn || crc=$?
sleep 0.2; kill $lg $vr; wait $lg $vr 2>/dev/null || true
sed 's/^/hrl-can: /' "$tmp/can.err"; cat "$tmp/can.out"; cat "$tmp/vrobot.err"
[ $crc -eq 0 ] || { echo "FAIL: hrl-can exited $crc after SIGTERM"; exit 1; }
grep -q "safe, watchdog disabled" "$tmp/can.err" || { echo "FAIL: hrl-can never reached safe/disabled"; exit 1; }
grep -q "motor1 (id 2) replies on its own id" "$tmp/can.err" || { echo "FAIL: hrl-can did not say which reply id it found"; exit 1; }
build/tests/can_vmtool check --lcm-log "$tmp/session.lcm" --hip -20 --knee 10 --tol 5 \
  --truth-tol 0.05 --watchdog --min-states 2000
