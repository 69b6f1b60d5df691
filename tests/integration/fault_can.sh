#!/usr/bin/env bash
# Issue 9's CAN-side system test: hrl-vrobot <-unix seqpacket-> can_tap <-> hrl-can <-LCM-> hrl-servo
# (clocked) with can_vmtool playing the posture. can_tap (the bus in the middle) runs the scenario
# below: a foreign-frame flood at bus rate, a motor that stops answering, a reply with an error
# code, bus-off and restart, and e-stops from two publishers; it checks states, counts and ratios
# and prints every time it measures (never asserts one). docs/reliability-can.md explains it all.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
for b in build/bin/hrl-vrobot build/bin/hrl-can build/bin/hrl-servo build/bin/hrl-ctl \
         build/tests/can_tap build/tests/can_vmtool; do
  [ -x "$b" ] || { echo "fault_can: $b not built (make all unit-tests)"; exit 1; }
done
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}" $(cat "$tmp"/can2.pid "$tmp"/servo2.pid 2>/dev/null); do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true; rm -rf "$tmp"
}
trap cleanup EXIT
wait_for() { for _ in $(seq 100); do [ -e "$1" ] && return 0; sleep 0.1; done; echo "fault_can: FAIL: no $1"; cat "$tmp"/*.out "$tmp"/*.err 2>/dev/null; exit 1; }

# Foreign frames at the rate a 1 Mbit/s bus carries: an 8-byte standard data frame is 111 bits
# without stuff bits (SOF 1, id 11, RTR/IDE/r0 3, DLC 4, data 64, CRC 15+1, ACK 2, EOF 7, IFS 3),
# at most 135 with them: 1e6/111 = 9009 frames/s, 1e6/135 = 7407. 9000 a second, on top of the
# stack's own 5 frames a period (a real bus would have room for only ~4300 foreign ones then).
FLOOD=${HRL_FLOOD_RATE:-9000}
# the robot on a stand (shank welded upright, no ground): the posture is the servo's to hold
# the supine reading on the stand: the postures and figures below were set for its gravity torques
rig=(--set vrobot.start_deg=0,0,0 --set sim.fixture=weld_shank --set sim.ground=false --set robot.hip_sign=1)
# a shared 2-core machine stalls a process for 100 ms and more at times (a soak beside it): silence
# means 250 ms here (20 and 50 periods by default); the disable step is 300 periods (1000 by default)
# to keep the test short
canset=(--set can.reply_timeout_periods=250 --set can.max_lost_replies=250 --set pitch.timeout_periods=250 --set can.wd_disable_periods=300)
# the robot is on a stand, not lying: after a fault its limp hip hangs at -70 deg, where a CLEAR
# re-probes it (config/can.ini's start bounds are a lying robot's)
canset+=(--set motor0.start_min_deg=-180 --set motor0.start_max_deg=180 --set motor1.start_min_deg=-180
         --set motor1.start_max_deg=180)

cat >"$tmp/scenario" <<EOF
# ---- start-up: the driver probes, enters motor mode, the servo drives the posture
expect-status state running 10
expect-torque 10
sleep 2
# ---- 1. the flood: unflooded and flooded seconds alternate, so the machine's slow moments fall on
# both alike; the rates are compared as ratios within the same run
EOF
# The flooded rates as a fraction of the quiet ones, measured in the same run: 0.81-1.23 on this
# machine at load 7-12, 0.42-0.66 while both cores also ran the paper's experiments (the flooder, the
# tap and the stack then share what is left). The test asks that the driver keeps working, not for a
# speed: at least 0.3 (HRL_FAULT_CAN_MIN_RATIO); the figure is printed either way.
MIN_RATIO=${HRL_FAULT_CAN_MIN_RATIO:-0.3}
for _ in 1 2 3 4; do
  printf 'window-begin quiet\nsleep 1\nwindow-end quiet\nflood %s\nwindow-begin flood\nsleep 1\nwindow-end flood\nflood 0\n' "$FLOOD"
done >>"$tmp/scenario"
cat >>"$tmp/scenario" <<EOF
check-flood 2
check flood flood_hz >= $((FLOOD * 9 / 10))
check-ratio quiet flood states_hz $MIN_RATIO
check-ratio quiet flood cmd_frames_hz $MIN_RATIO
check-ratio quiet flood lcm_cmd_hz $MIN_RATIO
check flood fwd_drop == 0
check-posture quiet -20 10 5
check-posture flood -20 10 5
# ---- 2a. the hip motor stops answering
vrobot motor 0 silent 1
expect-zero 1
expect-status state fault 1
expect-status motor_ok0 0 1
expect-status motor_ok1 1 0
sleep 0.05
window-begin silent
sleep 0.5
vrobot motor 0 silent 0
sleep 0.5
expect-status state fault 0
window-end silent
check silent torque == 0
check silent enter == 0
operator clear
expect-status state running 2
expect-torque 2
sleep 1
# ---- 2b. the knee motor replies with an error code (2, over-current)
vrobot motor 1 error 2
expect-zero 1
expect-status state fault 1
expect-status motor_error1 2 1
sleep 0.05
window-begin error
sleep 0.3
# the operator confirms too early: the motor still reports it
operator clear
sleep 0.5
expect-status state fault 0
vrobot motor 1 error 0
sleep 0.5
expect-status state fault 0
window-end error
check error torque == 0
check error enter == 0
operator clear
expect-status state running 2
expect-torque 2
sleep 1
# ---- 2c. bus-off, as the kernel reports it, then the controller's restart
errframe busoff
expect-status state bus-off 1
expect-status bus_off_count 1 0
sleep 0.05
window-begin busoff
sleep 0.5
window-end busoff
check busoff drv_frames == 0
errframe restarted
sleep 0.05
window-begin restarted
sleep 0.5
window-end restarted
expect-status state fault 0
check restarted torque == 0
check restarted enter == 0
operator clear
expect-status state running 2
expect-torque 2
sleep 1
# ---- 3. e-stop during torque, from this tool; forged torque commands after it
operator estop
expect-zero 0.5
expect-status state estop 1
window-begin estop
forge 100
sleep 0.5
# one forged command per state heard: under an e-stop the states come at the damping rate (170 Hz
# seen at load 13), so wait until all 100 are out rather than counting on 0.5 s
expect-forged 5
window-end estop
check estop torque == 0
check estop forged == 100
check estop rejected >= 100
spawn build/bin/hrl-ctl clear
wait-operator clear 5
expect-status state running 2
expect-torque 2
sleep 1
# ---- 3b. e-stop from hrl-ctl (another publisher)
spawn build/bin/hrl-ctl estop
wait-operator estop 5
expect-zero 0.5
expect-status state estop 1
sleep 0.2
operator clear
expect-status state running 2
expect-torque 2
sleep 0.5
window-begin final
sleep 1.5
window-end final
check-posture final -20 10 5
# ---- 4. the e-stop survives a restart (issue 18): latched, hrl-can and hrl-servo killed with -9
# and started again as the start script would (no --armed), no CLEAR: no torque frame, no motor
# mode, for 3 s; the operator's CLEAR then arms it
operator estop
expect-zero 0.5
expect-status state estop 1
sleep 0.2
spawn kill -9 \$(cat $tmp/can.pid) \$(cat $tmp/servo.pid)
sleep 0.3
spawn build/bin/hrl-can -c config/can.ini -i unix:$tmp/bus.sock ${canset[*]} -v >$tmp/can2.out 2>$tmp/can2.err & echo \$! >$tmp/can2.pid
spawn build/bin/hrl-servo -c config/servo.ini --mode clocked >$tmp/servo2.out 2>$tmp/servo2.err & echo \$! >$tmp/servo2.pid
mark
window-begin restart
sleep 3
window-end restart
check restart torque == 0
check restart enter == 0
expect-status state estop 0
operator clear
expect-status state running 2
expect-torque 2
sleep 1
EOF

build/bin/hrl-vrobot -c config/vrobot.ini -i "unix:$tmp/robot.sock" "${rig[@]}" --control "$tmp/vrobot.ctl" \
  -v 2>"$tmp/vrobot.err" &
pids+=($!); vr=$!
wait_for "$tmp/robot.sock"; wait_for "$tmp/vrobot.ctl"
build/tests/can_tap -c config/can.ini --listen "$tmp/bus.sock" --robot "$tmp/robot.sock" \
  --vrobot-ctl "$tmp/vrobot.ctl" --scenario "$tmp/scenario" --done "$tmp/done" >"$tmp/tap.out" 2>&1 &
pids+=($!); tap=$!
wait_for "$tmp/bus.sock"
build/bin/hrl-can -c config/can.ini -i "unix:$tmp/bus.sock" --armed "${canset[@]}" -v >"$tmp/can.out" 2>"$tmp/can.err" &
pids+=($!); cn=$!; echo $cn >"$tmp/can.pid"
sleep 0.3
build/bin/hrl-servo -c config/servo.ini --mode clocked >"$tmp/servo.out" 2>"$tmp/servo.err" &
pids+=($!); sv=$!; echo $sv >"$tmp/servo.pid"
build/tests/can_vmtool posture --hip -20 --knee 10 2>"$tmp/posture.err" &
pids+=($!); po=$!

# the scenario takes about 30 s; 90 s at most
for _ in $(seq 900); do [ -e "$tmp/done" ] && break; kill -0 $tap 2>/dev/null || break; sleep 0.1; done
kill $po $sv 2>/dev/null || true; wait $po $sv 2>/dev/null || true
[ -s "$tmp/servo2.pid" ] && { kill "$(cat "$tmp/servo2.pid")" 2>/dev/null || true; }
crc=0
if [ -s "$tmp/can2.pid" ]; then
  # section 4 restarted the driver through the tap's shell: not this script's child, so its exit
  # status is not ours to read; it must leave on SIGTERM (can_stack.sh checks the status itself)
  c2=$(cat "$tmp/can2.pid"); kill "$c2" 2>/dev/null || true
  for _ in $(seq 50); do kill -0 "$c2" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$c2" 2>/dev/null && { echo "fault_can: FAIL: the restarted hrl-can did not exit on SIGTERM"; crc=1; }
  wait $cn 2>/dev/null || true
else
  kill $cn; wait $cn || crc=$?
fi
sleep 0.2
kill $tap; trc=0; wait $tap || trc=$?
kill $vr; wait $vr 2>/dev/null || true
cat "$tmp/tap.out"
sed 's/^/hrl-can: /' "$tmp/can.err"; cat "$tmp/can.out"
[ -e "$tmp/can2.err" ] && { sed 's/^/hrl-can (restarted): /' "$tmp/can2.err"; cat "$tmp/can2.out"; }
cat "$tmp/vrobot.err"
fail=0
[ -e "$tmp/done" ] || { echo "fault_can: FAIL: the scenario did not end within 90 s"; fail=1; }
[ $trc -eq 0 ] || { echo "fault_can: FAIL: the scenario failed (can_tap exit $trc)"; fail=1; }
[ $crc -eq 0 ] || { echo "fault_can: FAIL: hrl-can exited $crc after SIGTERM"; fail=1; }
# SIGTERM: zero torque to each motor, then exit motor mode, as the tap saw them on the transport
grep -q "the driver's last frames: zero zero exit exit" "$tmp/tap.out" ||
  { echo "fault_can: FAIL: hrl-can's shutdown was not zero torque then exit motor mode"; fail=1; }
grep -q "fault, watchdog [a-z]*: a motor went silent" "$tmp/can.err" ||
  { echo "fault_can: FAIL: hrl-can did not name the silent motor"; fail=1; }
grep -q "FAULT: a motor went silent: motor0 (hip, id 1)" "$tmp/can.err" ||
  { echo "fault_can: FAIL: hrl-can's log did not tell which motor went silent"; fail=1; }
grep -q "fault, watchdog [a-z]*: a motor error code" "$tmp/can.err" ||
  { echo "fault_can: FAIL: hrl-can did not name the motor error code"; fail=1; }
grep -q "not armed: the devices are probed" "$tmp/can2.err" 2>/dev/null ||
  { echo "fault_can: FAIL: the restarted hrl-can did not say it waits for CLEAR"; fail=1; }
[ $fail -eq 0 ] && echo "fault_can: all checks held"
exit $fail
