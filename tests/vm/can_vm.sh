#!/usr/bin/env bash
# The real SocketCAN path in a VM: a Debian kernel (fetched with apt-get download) under
# qemu-system-x86_64 -machine q35,accel=tcg with an initramfs of busybox and the project's binaries.
# Inside (tests/vm/guest-init.sh): a vxcan pair, hrl-vrobot on one end, hrl-can and hrl-servo on the
# other, LCM on the VM's loopback; the robot held at a posture, hrl-servo killed, the watchdog's
# zero -> damp -> disabled, hrl-can stopped with SIGTERM; then one trial through scripts/run-robot.sh
# (hrl-can, clocked hrl-servo, hrl-learner, hrl-planner, lcm-logger), `place` and `hrl-ctl start`,
# which must end by its own rules, with its commands and replies on the bus. The guest writes its logs as a tar onto a
# raw disk; this script unpacks them, checks them and prints the figures.
# Leaves build/can-vm-candump.log and build/can-vm-session.lcm (and build/can-vm-console.log).
# HRL_VM_HOLD: states (simulated ms) the posture is held, 2500; HRL_VM_PERIOD_US: the stack's period in
# the VM, 4000. Skips (exit 0) when the kernel package cannot be had, unless HRL_REQUIRE_VM=1.
set -euo pipefail
cd "$(dirname "$0")/../.."
vm=build/vm
skip() { echo "can_vm: SKIP: $*"; [ "${HRL_REQUIRE_VM:-0}" = 1 ] && { echo "can_vm: HRL_REQUIRE_VM=1: failing"; exit 1; }; exit 0; }
command -v qemu-system-x86_64 >/dev/null || skip "no qemu-system-x86_64 (scripts/install-deps.sh installs it)"
for b in build/bin/hrl-can build/bin/hrl-vrobot build/bin/hrl-servo build/tests/can_vmtool \
         build/bin/hrl-learner build/bin/hrl-planner build/bin/hrl-ctl build/bin/hrl-train; do
  [ -x "$b" ] || { echo "can_vm: $b not built (make all)"; exit 1; }
done
mkdir -p "$vm"
kdir=$(tests/vm/fetch-kernel.sh "$vm") || skip "the Debian kernel package could not be fetched"
work=$(mktemp -d "$vm/run.XXXXXX")
qpid=
cleanup() { [ -n "$qpid" ] && kill "$qpid" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
# part 2's controller: a short Section 3.1 run in hrl-train (what it learnt does not matter here,
# only that a trial runs from start to its end through the robot stack)
build/bin/hrl-train -q --no-log -c config/experiments/3.1-two-joint.ini -s 1 --set run.max_trials=20 \
  -o "$work/sim" >/dev/null
tests/vm/build-initramfs.sh "$kdir" "$work/initramfs.gz" "$work/sim/checkpoints"
truncate -s 64M "$work/out.img"
kernel=$(ls "$kdir"/boot/vmlinuz-* | head -1)
echo "can_vm: booting $(basename "$kernel") under TCG"
t0=$(date +%s.%N)
timeout 330 qemu-system-x86_64 -machine q35,accel=tcg -cpu max -smp 2 -m 1024 -nographic -no-reboot \
  -kernel "$kernel" -initrd "$work/initramfs.gz" \
  -append "console=ttyS0 panic=-1 quiet loglevel=3 hrl_hold=${HRL_VM_HOLD:-2500} hrl_period_us=${HRL_VM_PERIOD_US:-4000}" \
  -drive "file=$work/out.img,format=raw,if=virtio" </dev/null >"$work/console.log" 2>&1 &
qpid=$!
qrc=0; wait $qpid || qrc=$?; qpid=
t1=$(date +%s.%N)
cp "$work/console.log" build/can-vm-console.log
grep '^vm: ' "$work/console.log" | tr -d '\r' || true
echo "can_vm: the VM ran $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s (qemu exit $qrc)"
[ $qrc -eq 0 ] || { echo "can_vm: FAIL: qemu exit $qrc (timeout 330 s is 124); console: build/can-vm-console.log"; tail -20 "$work/console.log"; exit 1; }
mkdir -p "$work/out"
tar xf "$work/out.img" -C "$work/out" 2>/dev/null || { echo "can_vm: FAIL: the guest wrote no results"; exit 1; }
cp "$work/out/candump.log" build/can-vm-candump.log
cp "$work/out/session.lcm" build/can-vm-session.lcm
fail=0
[ "$(cat "$work/out/can.rc")" = 0 ] || { echo "can_vm: FAIL: hrl-can exited $(cat "$work/out/can.rc") on SIGTERM"; fail=1; }
[ "$(cat "$work/out/check.rc")" = 0 ] || { echo "can_vm: FAIL: the checks inside the VM failed"; fail=1; }
# SIGTERM's last frames: zero torque to each motor, then exit motor mode (FD), as candump saw them
tail_frames=$(grep ' vxcan0 00[12]#' build/can-vm-candump.log | tail -4 | awk '{print $3}' | tr '\n' ' ')
echo "can_vm: the driver's last four frames: $tail_frames"
if ! echo "$tail_frames" | grep -Eq '^001#7FFF7FF0000007FF 002#7FFF7FF0000007FF 001#FFFFFFFFFFFFFFFD 002#FFFFFFFFFFFFFFFD $'; then
  echo "can_vm: FAIL: shutdown was not zero torque then exit motor mode"; fail=1
fi
# candump on the robot's computer must see the commands (CAN_RAW_LOOPBACK on in hrl-can): here its
# own interface vxcan1 shows them as sent, not only the robot's end vxcan0 as received (issue 18)
for id in 001 002; do
  own=$(grep -c " vxcan1 $id#" build/can-vm-candump.log || true)
  echo "can_vm: candump on hrl-can's interface vxcan1: $own frames to motor $id"
  [ "$own" -gt 0 ] || { echo "can_vm: FAIL: candump on hrl-can's interface does not see its commands to $id"; fail=1; }
done
# the interface down and up again (guest-init.sh): noticed, then FAULT waiting for CLEAR
grep -q "FAULT: the CAN interface went down" "$work/out/can.err" ||
  { echo "can_vm: FAIL: hrl-can did not notice vxcan1 going down"; fail=1; }
grep -q "CAN interface vxcan1 is up again" "$work/out/can.err" ||
  { echo "can_vm: FAIL: hrl-can did not notice vxcan1 coming up again"; fail=1; }
grep -q "fault, watchdog disabled: the CAN interface went down" "$work/out/can.err" ||
  { echo "can_vm: FAIL: after the interface came up hrl-can was not in FAULT (disabled) waiting for CLEAR"; fail=1; }
# part 2: one trial through run-robot.sh, from the operator's start to its own end
if [ -r "$work/out/robot/trials.csv" ]; then cp "$work/out/robot/trials.csv" build/can-vm-trials.csv; fi
cp "$work/out/candump-trial.log" build/can-vm-candump-trial.log 2>/dev/null || true
trial=$(sed -n 2p "$work/out/robot/trials.csv" 2>/dev/null || true)
echo "can_vm: part 2, the trial through the robot stack: ${trial:-none}"
case "$trial" in
  1,success,*|1,fall,*|1,timeout,*) ;;
  *) echo "can_vm: FAIL: no trial ended by its own rules (run-robot.sh exit $(cat "$work/out/run-robot.rc" 2>/dev/null))"
     sed 's/^/  /' "$work/out/run-robot.err" 2>/dev/null | tail -n 8; fail=1 ;;
esac
[ "$(cat "$work/out/run-robot.rc" 2>/dev/null)" = 0 ] || { echo "can_vm: FAIL: run-robot.sh exit $(cat "$work/out/run-robot.rc" 2>/dev/null)"; fail=1; }
# the trial's commands (8 bytes to motor 1 and 2, not the special frames) and replies on the bus
ncmd=$(grep -Ec ' vxcan0 00[12]#[0-9A-F]{16}$' build/can-vm-candump-trial.log 2>/dev/null || true)
nrep=$(grep -Ec ' vxcan1 000#' build/can-vm-candump-trial.log 2>/dev/null || true)
echo "can_vm: part 2's candump: ${ncmd:-0} commands to the motors, ${nrep:-0} replies (build/can-vm-candump-trial.log)"
[ "${ncmd:-0}" -gt 200 ] && [ "${nrep:-0}" -gt 200 ] || { echo "can_vm: FAIL: the trial's commands and replies are not on the bus"; fail=1; }
echo "can_vm: candump log: build/can-vm-candump.log ($(wc -l <build/can-vm-candump.log) frames)"
echo "can_vm: LCM log:     build/can-vm-session.lcm ($(du -h build/can-vm-session.lcm | cut -f1))"
[ $fail -eq 0 ] && echo "can_vm: all checks held"
exit $fail
