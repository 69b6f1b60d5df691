#!/usr/bin/env bash
# hrl-can's and hrl-vrobot's start-up checks of the bus config (issue 18 item 9, issue 17 item 10):
# the motor count must be the robot's two joints, motor ids must fit the MIT reply's byte 0 (1..255),
# bus ids 11 bits. Each bad value: exit status 1 and one line on stderr naming its key. Nothing is
# opened before the checks, so no bus or LCM is needed (a process that got past them would wait
# for its unix socket: `timeout` ends it, and that is a failure).
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
# refused PROG INI WANT SETS...: exit 1, exactly one line on stderr, containing WANT
refused() {
  local prog=$1 ini=$2 want=$3; shift 3
  local rc=0
  timeout 10 "build/bin/$prog" -c "$ini" -i "unix:$tmp/none.sock" "$@" >"$tmp/out" 2>"$tmp/err" </dev/null || rc=$?
  local lines; lines=$(wc -l <"$tmp/err")
  if [ "$rc" -ne 1 ] || [ "$lines" -ne 1 ] || ! grep -q -- "$want" "$tmp/err"; then
    echo "can_config: FAIL: $prog $*: exit $rc, $lines line(s) on stderr, want 1 and 1 line with '$want':"
    sed 's/^/  /' "$tmp/err"
    fail=1
  else
    echo "can_config: ok: $prog $*: $(cat "$tmp/err")"
  fi
}
for p in "hrl-can config/can.ini" "hrl-vrobot config/vrobot.ini"; do
  set -- $p
  refused "$1" "$2" "can.motors = 3.*2 joints" --set can.motors=3 \
    --set motor2.id=3 --set motor2.p_min=-12.5 --set motor2.p_max=12.5 --set motor2.v_min=-50 \
    --set motor2.v_max=50 --set motor2.kp_min=0 --set motor2.kp_max=500 --set motor2.kd_min=0 \
    --set motor2.kd_max=5 --set motor2.t_min=-25 --set motor2.t_max=25
  refused "$1" "$2" "can.motors = 1.*2 joints" --set can.motors=1
  refused "$1" "$2" "motor0.id = 256: out of range \[1, 255\]" --set motor0.id=256
  refused "$1" "$2" "motor1.id = 768: out of range \[1, 255\]" --set motor1.id=0x300
  refused "$1" "$2" "pitch.id = 2048: out of range \[1, 2047\]" --set pitch.id=0x800
  refused "$1" "$2" "pitch.rate_id = 2048: out of range \[0, 2047\]" --set pitch.rate_id=0x800
done
[ $fail -eq 0 ] && echo "can_config: all checks held"
exit $fail
