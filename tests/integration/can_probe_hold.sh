#!/usr/bin/env bash
# hrl-can-probe hold and jog against hrl-vrobot (issue 18 item 8), the dead-man fed through a FIFO
# as a terminal's auto-repeat would feed it. Every frame goes through build/tests/probe_tap, which
# logs the probe's commands and the robot's true joint angles (decoded with the robot's own sign,
# gear and offset). The oracles, over every frame of each run:
#   - no key, no torque: without a dead-man key, every command is zero torque;
#   - the clamp: no command's torque beyond [probe] tau_max (motor side: / gear), kp = kd = 0;
#   - every ending (another key, end of input, SIGTERM, a silent motor) sends each motor a zero
#     command and then FD (exit motor mode) as its last frames;
#   - hold holds: while the key comes, the posture stays; when it stops, the limp robot sags
#     (so the check can fail);
#   - jog: the joint ends at its start + travel, or at its soft limit, and never goes past it.
# The robot's motors have sign -1 and gear 2 on the knee (config of both sides), so a sign or
# gear slip in the probe pushes the wrong way or too far.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
trap '' PIPE
tmp=$(mktemp -d)
vr= tap= pr=
cleanup() {
  for p in $keyer $pr $tap $vr; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [ -n "${KEEP:-}" ]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
fail=0
bad() { echo "can_probe_hold: FAIL: $*"; fail=1; }
BUS=(--set motor1.sign=-1 --set motor1.gear=2)
TAU=5 # N m at the joint, the clamp of these runs, and a stiff PD: the lying robot's knee needs
# some 2 N m against gravity, 1 deg off with kp 100 (config/probe.ini's 20 and 3 N m would sag 5 deg)
# Dead-man timeout 0.5 s: a loaded machine may hold the key-writing loop below for 0.2 s.
PROBE=(build/bin/hrl-can-probe -c config/probe.ini "${BUS[@]}" --timeout 0.5 --tau-max $TAU --set probe.hold_kp=100)

rig() { # rig NAME VROBOT-SETS...: hrl-vrobot and the tap in front of it
  local n=$1; shift
  build/bin/hrl-vrobot -c config/vrobot.ini "${BUS[@]}" -i "unix:$tmp/$n.vr" --control "$tmp/$n.ctl" "$@" \
    2>"$tmp/$n.vr.err" &
  vr=$!
  for _ in $(seq 100); do [ -S "$tmp/$n.vr" ] && break; sleep 0.1; done
  build/tests/probe_tap -c config/vrobot.ini "${BUS[@]}" "$@" --listen "$tmp/$n.tap" --robot "$tmp/$n.vr" \
    --log "$tmp/$n.log" &
  tap=$!
  for _ in $(seq 100); do [ -S "$tmp/$n.tap" ] && break; sleep 0.1; done
}
start() { # start NAME PROBE-ARGS...: the probe, its keys on fd 3
  local n=$1; shift
  mkfifo "$tmp/$n.keys"
  "${PROBE[@]}" -i "unix:$tmp/$n.tap" "$@" <"$tmp/$n.keys" >"$tmp/$n.out" 2>"$tmp/$n.err" &
  pr=$!
  exec 3>"$tmp/$n.keys"
}
keyer=
keys_on() { # the dead-man key at 20 Hz, from a writer of its own, until keys_off
  (while printf ' ' >&3 2>/dev/null; do sleep 0.05; done) &
  keyer=$!
}
keys_off() { [ -z "$keyer" ] || { kill "$keyer" 2>/dev/null || true; wait "$keyer" 2>/dev/null || true; keyer=; }; }
keys() { keys_on; sleep "$1"; keys_off; }
until_out() { # until_out NAME PATTERN: up to 30 s (a hung probe fails the run, not the machine)
  for _ in $(seq 300); do grep -q "$2" "$tmp/$1.out" && return 0; sleep 0.1; done
  bad "$1: never printed '$2'"; return 1
}
finish() { # finish NAME: waits for the probe, stops the rig; the probe's status in rc
  local n=$1
  exec 3>&- || true
  rc=0; wait "$pr" || rc=$?
  pr=
  # the tap ends by itself once it has forwarded (and logged) all the probe sent
  for _ in $(seq 100); do kill -0 "$tap" 2>/dev/null || break; sleep 0.1; done
  kill "$tap" "$vr" 2>/dev/null || true
  wait "$tap" "$vr" 2>/dev/null || true
  tap= vr=
  sed "s/^/$n: /" "$tmp/$n.out"
  sed "s/^/$n (stderr): /" "$tmp/$n.err"
}
# the truth at a line of the log: the last reply of motor ID before line L (joint deg)
joint_at() { awk -v id="$2" -v l="$3" 'NR <= l && $1 == "<" && $2 == id { a = $7 } END { print a }' "$tmp/$1.log"; }
lines() { wc -l <"$tmp/$1.log"; }
# |a - b| <= tol
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; exit !(a != "" && b != "" && d <= t && -d <= t) }'; }

check_clamp() { # every command: kp = kd = 0, |t| within TAU / gear + 1 LSB (50/4095 N m)
  awk -v tau=$TAU '$1 == ">" && $3 == "cmd" { g = $2 == 2 ? 2 : 1; n++
        if ($6 != 0 || $7 != 0 || $8 > tau / g + 0.0123 || $8 < -tau / g - 0.0123) { print; b++ } }
      END { exit !(n > 0 && b == 0) }' "$tmp/$1.log" >"$tmp/$1.clamp" || bad "$1: a command past the clamp or with kp/kd: $(head -2 "$tmp/$1.clamp")"
}
check_no_torque() {
  awk '$1 == ">" && $3 == "cmd" { n++; if ($6 != 0 || $7 != 0 || $8 > 0.0123 || $8 < -0.0123) b++ }
      END { exit !(n > 0 && b == 0) }' "$tmp/$1.log" || bad "$1: torque without a dead-man key"
}
check_torque() {
  awk '$1 == ">" && $3 == "cmd" && ($8 > 0.05 || $8 < -0.05) { n++ } END { exit !(n > 0) }' "$tmp/$1.log" ||
    bad "$1: no torque at all while the key came"
}
check_ending() { # each motor's last frames: a zero command, then FD
  for id in 1 2; do
    awk -v id=$id '$1 == ">" && $2 == id { p = l; l = $0 }
        END { split(p, a, " "); exit !(l ~ / FD$/ && a[3] == "cmd" && a[8] <= 0.0123 && a[8] >= -0.0123) }' \
      "$tmp/$1.log" || bad "$1: motor $id's last frames are not a zero command then FD"
  done
}

# 1. no key at all, then 'q': no torque ever; zero then FD; status 0
rig nokey
start nokey hold
until_out nokey "hold SPACE" || true
sleep 1
printf 'q' >&3 2>/dev/null || true
finish nokey
[ $rc -eq 0 ] || bad "nokey: status $rc"
grep -q "ended (key 0x71)" "$tmp/nokey.out" || bad "nokey: not ended by the key"
check_no_torque nokey
check_ending nokey

# 2. hold: the key for 2 s (the posture holds), none until the probe stops and 1 s more (the limp
# robot sags), the key again, then end of input
rig hold
start hold hold
until_out hold "hold SPACE" || true
keys_on
until_out hold "moving" || true
sleep 0.5
a=$(lines hold)
sleep 2
b=$(lines hold)
keys_off
until_out hold "stopped, zero torque (no key" || true
sleep 1.5
c=$(lines hold)
keys 1
finish hold
[ $rc -eq 0 ] || bad "hold: status $rc"
grep -q "ended (end of input)" "$tmp/hold.out" || bad "hold: not ended by the end of input"
h0=$(joint_at hold 1 $a) k0=$(joint_at hold 2 $a) h1=$(joint_at hold 1 $b) k1=$(joint_at hold 2 $b)
k2=$(joint_at hold 2 $c) h2=$(joint_at hold 1 $c)
echo "hold: held: hip $h0 -> $h1 deg, knee $k0 -> $k1 deg; limp 1.5 s: hip $h2, knee $k2 deg"
near "$h0" "$h1" 2 && near "$k0" "$k1" 2 || bad "hold: the posture moved while held"
near "$h1" "$h2" 3 && near "$k1" "$k2" 3 && bad "hold: limp, the robot did not sag (the hold check proves nothing)"
check_clamp hold
check_torque hold
check_ending hold

# 3. SIGTERM while the key comes
rig term
start term hold
until_out term "hold SPACE" || true
keys_on
sleep 1
kill -TERM "$pr"
sleep 1
keys_off
finish term
[ $rc -eq 0 ] || bad "term: status $rc"
grep -q "ended (SIGINT/SIGTERM)" "$tmp/term.out" || bad "term: not ended by the signal"
check_ending term
check_clamp term

# 4. a motor falls silent: the probe ends (status 3) with zero then FD to each
rig silent
start silent hold
until_out silent "hold SPACE" || true
keys_on
sleep 1
echo "motor 0 silent 1" >"$tmp/silent.ctl"
sleep 2
keys_off
finish silent
[ $rc -eq 3 ] || bad "silent: status $rc, want 3"
grep -q "hip (\[motor0\] id 1) silent" "$tmp/silent.out" || bad "silent: the silent motor not named"
check_ending silent

# 5. jog the knee -12 deg at 12 deg/s (downward: the lying robot's knee holds there with some
# 2 N m; lifting it needs more than the clamp): it ends 12 deg from where the probe found it,
# never past; 6. the same toward a soft limit 4 deg away: it ends at the limit, never past
jog() { # jog NAME TRAVEL WANT-FROM-START [SETS of both sides]
  local n=$1 travel=$2 want=$3; shift 3
  rig "$n" "$@"
  start "$n" "$@" jog knee --travel "$travel" --rate 12
  until_out "$n" "hold SPACE" || true
  keys_on
  for _ in $(seq 300); do grep -q "at the end of its travel" "$tmp/$n.out" && break; sleep 0.1; done
  sleep 1
  keys_off
  printf 'q' >&3 2>/dev/null || true
  finish "$n"
  [ $rc -eq 0 ] || bad "$n: status $rc"
  local s f e
  s=$(awk '$1 == "<" && $2 == 2 { print $7; exit }' "$tmp/$n.log")
  f=$(joint_at "$n" 2 "$(lines "$n")")
  e=$(awk -v s="$s" -v w="$want" 'BEGIN { print s + w }')
  echo "$n: knee from $s deg to $f deg (want $e: $want from the start)"
  near "$f" "$e" 2 || bad "$n: the knee did not end $want deg from its start"
  awk -v e="$e" -v d="$want" '$1 == "<" && $2 == 2 && ($7 - e) * (d > 0 ? 1 : -1) > 2 { b++ } END { exit b > 0 }' \
    "$tmp/$n.log" || bad "$n: the knee went past its end"
  check_clamp "$n"
  check_ending "$n"
}
jog jog -12 -12
# the knee starts at [robot] lying_deg -8.4; a soft limit at -12.4 is 4 deg below it
jog limit -12 -4 --set motor1.joint_min_deg=-12.4

[ $fail -eq 0 ] && echo "can_probe_hold: all checks held"
exit $fail
