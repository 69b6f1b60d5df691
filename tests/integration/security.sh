#!/usr/bin/env bash
# Security items of issue 9 (docs/security.md). 1: every default LCM URL is ttl=0 (the programs'
# built-in default, the start scripts without a config, the spy launcher), and no config file
# reaches past the robot's segment (ttl > 1). 2: an lcm-logplayer replay of a recorded run's
# JOINT_COMMANDs into a running simulated stack reaches no motor: every replayed command the sim
# hears is rejected as another session, and the run ends identical to hrl-train's. 3: the same on
# the CAN path (hrl-vrobot behind hrl-can, no servo): a replay of a recorded CAN session would
# drive the motors of a driver with the recorded session (its ticks line up with a fresh driver's:
# the control case), and drives nothing of a driver with its own. 4: an OPERATOR ESTOP from a
# stranger process stops the simulated stack's torque at once. Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=$here/build/bin
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "security: run it inside scripts/netns-run.sh" >&2; exit 1; }
unset LCM_DEFAULT_URL LCM_URL
work=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
pass=0
fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
wait_lines() { local i; for i in $(seq $(($3 * 100))); do [ "$(lines "$1")" -ge "$2" ] && return 0; sleep 0.01; done; return 1; }

# logcount LOG: "CHANNEL count" lines, and "wd_ok N" (CAN_STATUS with watchdog OK: motors driven
# by a command, CAN_STATUS's int8 watchdog follows utime and state)
logcount() {
  perl -e '
    open(my $f, "<", $ARGV[0]) or die "$ARGV[0]: $!"; binmode $f; local $/; my $d = <$f>;
    my ($p, %n, $ok) = (0); $ok = 0;
    while ($p + 28 <= length $d) {
      my ($sync, undef, undef, $cl, $dl) = unpack("N Q> Q> N N", substr($d, $p, 28));
      last if $sync != 0xEDA1DA01;
      my $ch = substr($d, $p + 28, $cl);
      $n{$ch}++;
      $ok++ if $ch eq "CAN_STATUS" && unpack("x17 c", substr($d, $p + 28 + $cl, 18)) == 0;
      $p += 28 + $cl + $dl;
    }
    print "$_ $n{$_}\n" for sort keys %n;
    print "wd_ok $ok\n";' "$1"
}
count() { sed -n "s/^$2 \([0-9]*\)$/\1/p" <<<"$1" | head -n 1; }

# ---- 1. ttl=0 by default --------------------------------------------------------------------------
echo "1. default LCM URLs"
bad_url=""
for p in hrl-sim hrl-servo hrl-can hrl-learner hrl-planner hrl-ctl hrl-report hrl-vrobot; do
  [ -x "$BIN/$p" ] || { bad_url="$bad_url $p(missing)"; continue; }
  u=$("$BIN/$p" -h 2>&1 | tr -s ' \n' ' ' | grep -o 'udpm://[^ ,)]*' | sort -u || true)
  [ -n "$u" ] || { bad_url="$bad_url $p(no default in -h)"; continue; }
  for x in $u; do [ "${x##*\?}" = "ttl=0" ] || bad_url="$bad_url $p($x)"; done
done
grep -q '^#define HRL_LCM_DEFAULT_URL "udpm://[^"]*?ttl=0"$' "$here/common/proc.h" || bad_url="$bad_url proc.h"
u=$(sed -n 's/^URL=\${LCM_URL:-\${LCM_DEFAULT_URL:-\(.*\)}}$/\1/p' "$here/tools/spy.sh")
[ "${u##*\?}" = "ttl=0" ] || bad_url="$bad_url spy.sh($u)"
# run-sim.sh without a config: the URL every process got
"$here/scripts/run-sim.sh" -c /dev/null -s 1 -o "$work/url" --set run.max_trials=1 --no-report --no-log >/dev/null 2>&1 || true
# (the stack's own URL, derived from its session: docs/security.md section 6)
su=$(cat "$work/url/lcm_url" 2>/dev/null || echo none)
n=$(grep -c -F -- "--lcm $su " "$work/url/commands.txt" || true)
[ "$n" -eq 4 ] && [ "${su##*\?}" = "ttl=0" ] || bad_url="$bad_url run-sim.sh($n of 4 on $su)"
# run-robot.sh with a config that has no [lcm] url
mkdir -p "$work/ck/checkpoints" && : >"$work/ck/checkpoints/learner.ckpt" && : >"$work/ck/checkpoints/planner.ckpt"
printf '[servo]\nmode = clocked\n[rt]\ncan_priority = 85\nservo_priority = 80\n' >"$work/hw.ini"
HRL_ROBOT_SKIP_CAN_CHECK=1 "$here/scripts/run-robot.sh" -c "$work/hw.ini" --resume "$work/ck" --dry-run \
  >"$work/robot.out" 2>&1 || true
n=$(grep -c 'udpm://239.255.76.67:7667\\?ttl=0' "$work/robot.out" || true) # the commands, %q-quoted
if grep -q 'no permission for real-time' "$work/robot.out"; then
  echo "  (run-robot.sh --dry-run needs SCHED_FIFO here: not checked)"
elif [ "$n" -lt 5 ]; then
  bad_url="$bad_url run-robot.sh($n of 5 ttl=0: $(head -c 200 "$work/robot.out"))"
fi
# no config reaches past one router hop
for f in "$here"/config/*.ini "$here"/config/experiments/*.ini; do
  t=$(sed -n 's/^url *= *udpm:.*[?&]ttl=\([0-9]*\).*/\1/p' "$f")
  [ -z "$t" ] || [ "$t" -le 1 ] || bad_url="$bad_url $(basename "$f")(ttl=$t)"
done
[ -z "$bad_url" ] && ok "every default LCM URL is ttl=0, no config has ttl > 1" || bad "not ttl=0:$bad_url"

# ---- 2. a replayed run into a running simulated stack ---------------------------------------------
echo "2. lcm-logplayer replay of a recorded run's JOINT_COMMANDs into a running stack"
"$here/scripts/run-sim.sh" -s 3 -o "$work/old" --set run.max_trials=4 --no-report >"$work/old.out" 2>&1 ||
  bad "the recorded run failed"
old=$(logcount "$work/old/log.lcm")
replayed=$(count "$old" JOINT_COMMAND)
trials=40 # the stack must outlast the replay (the recorded run's wall time)
"$BIN/hrl-train" -q -s 5 -o "$work/ref" --set run.max_trials=$trials
"$here/scripts/run-sim.sh" -s 5 -o "$work/new" --set run.max_trials=$trials --no-report --no-log >"$work/new.out" 2>&1 &
rs=$!
pids+=($rs)
wait_lines "$work/new/trials.csv" 2 120 || bad "the running stack made no progress"
# into the running stack's own URL (a replay on another one reaches nothing at all)
lcm-logplayer -l "$(cat "$work/new/lcm_url")" -e '^JOINT_COMMAND$' "$work/old/log.lcm" >"$work/play.out" 2>&1 || bad "lcm-logplayer failed"
during=$(($(lines "$work/new/trials.csv") - 1))
kill -0 $rs 2>/dev/null || bad "the stack ended before the replay did: not every replayed command could be heard"
set +e; wait $rs; rc=$?; set -e
got=$(sed -n 's/.*of another session \([0-9]*\).*/\1/p' "$work/new/sim.log")
echo "  replayed $replayed JOINT_COMMANDs (a run of session $(grep -o 'sim.session=[0-9]*' "$work/old/commands.txt" | cut -d= -f2)) while the stack ran to trial $during; hrl-sim: $(grep 'commands rejected' "$work/new/sim.log")"
[ $rc -eq 0 ] || bad "the stack run failed during the replay (exit $rc): $(tail -n 3 "$work/new.out")"
# a datagram may be lost on the way; none may be taken
[ -n "$got" ] && [ "$got" -le "$replayed" ] && [ "$got" -ge $((replayed * 9 / 10)) ] &&
  ok "hrl-sim rejected $got of the $replayed replayed commands as another session (the rest were not received)" ||
  bad "hrl-sim rejected ${got:-?} as another session, $replayed were replayed"
same=1
cmp -s "$work/new/trials.csv" "$work/ref/trials.csv" || same=0
for c in learner planner; do cmp -s "$work/new/checkpoints/$c.ckpt" "$work/ref/checkpoints/$c.ckpt" || same=0; done
[ $same = 1 ] && ok "the replay moved nothing: trials and checkpoints identical to hrl-train -s 5" ||
  bad "the run under replay differs from hrl-train -s 5"

# ---- 3. the CAN path: a replayed session against hrl-can ------------------------------------------
echo "3. the CAN path: hrl-vrobot <-> hrl-can, a recorded session's JOINT_COMMANDs replayed"
# the supine reading on the stand: the postures and figures below were set for its gravity torques
rig=(--set vrobot.start_deg=0,0,0 --set sim.fixture=weld_shank --set sim.ground=false --set robot.hip_sign=1)
# The replay's commands carry the recorded servo's (trial, tick); with no live servo the driver's
# watchdog is not OK, so a command of the right session is taken whatever its numbers (the control
# case), and the session check comes first.
can_up() { # can_up DIR SESSION: vrobot and hrl-can on their own bus socket, logged
  local d=$1
  mkdir -p "$d"
  "$BIN/hrl-vrobot" -c "$here/config/vrobot.ini" -i "unix:$d/bus.sock" "${rig[@]}" 2>"$d/vrobot.err" &
  vr=$!
  pids+=($vr)
  for _ in $(seq 50); do [ -S "$d/bus.sock" ] && break; sleep 0.1; done
  lcm-logger -q "$d/log.lcm" &
  lg=$!
  pids+=($lg)
  "$BIN/hrl-can" -c "$here/config/can.ini" -i "unix:$d/bus.sock" --armed --set can.reply_timeout_periods=100 --set can.max_lost_replies=100 \
    --set pitch.timeout_periods=100 --set can.session="$2" \
    >"$d/can.out" 2>"$d/can.err" &
  cn=$!
  pids+=($cn)
  sleep 0.5
}
can_down() {
  kill -TERM $cn 2>/dev/null || true
  wait $cn 2>/dev/null || true
  sleep 0.2
  kill -TERM $lg $vr 2>/dev/null || true
  wait $lg $vr 2>/dev/null || true
}
# the recording: a servo of session 111 holding a posture for 3 s
can_up "$work/can-rec" 111
"$BIN/hrl-servo" -c "$here/config/servo.ini" --mode clocked --set servo.session=111 >"$work/can-rec/servo.out" 2>&1 &
sv=$!
pids+=($sv)
timeout 30 "$here/build/tests/can_vmtool" posture --hip -20 --knee 10 --until-states 3000 2>/dev/null || true
kill -TERM $sv; wait $sv 2>/dev/null || true
can_down
rec=$(logcount "$work/can-rec/log.lcm")
echo "  recorded: $(count "$rec" JOINT_COMMAND) JOINT_COMMANDs, CAN_STATUS with the motors driven: $(count "$rec" wd_ok)"
declare -A wd rej
for s in 111 222; do
  can_up "$work/can-$s" "$s"
  lcm-logplayer -e '^JOINT_COMMAND$' "$work/can-rec/log.lcm" >/dev/null 2>&1 || true
  sleep 0.2
  can_down
  r=$(logcount "$work/can-$s/log.lcm")
  wd[$s]=$(count "$r" wd_ok)
  rej[$s]=$(sed -n 's/.*(of another session \([0-9]*\)).*/\1/p' "$work/can-$s/can.out")
  echo "  replayed into hrl-can with session $s: CAN_STATUS with the motors driven ${wd[$s]}; $(grep -o 'rejected [0-9]* (of another session [0-9]*)' "$work/can-$s/can.out")"
done
# the control: the same replay does drive a driver of the recorded session, so the check below
# is what stops it (a fresh driver counts its ticks from 0 at the same 1 kHz as the recording)
[ "${wd[111]:-0}" -gt 0 ] && ok "control: the replay drives the motors of a driver with the recorded session" ||
  bad "control: the replay did not get through even with the recorded session (the test shows nothing)"
[ "${wd[222]:-1}" -eq 0 ] && [ "${rej[222]:-0}" -gt 0 ] &&
  ok "with its own session hrl-can took none of the replay (${rej[222]} rejected as another session), the motors stayed at zero" ||
  bad "hrl-can with its own session: motors driven ${wd[222]:-?} times, rejected as another session ${rej[222]:-?}"

# ---- 4. the e-stop from anyone --------------------------------------------------------------------
echo "4. OPERATOR ESTOP from a process that is not part of the stack"
"$here/scripts/run-sim.sh" -s 5 -o "$work/es" --set run.max_trials=50 --no-report >"$work/es.out" 2>&1 &
rs=$!
pids+=($rs)
if wait_lines "$work/es/trials.csv" 2 120; then
  export LCM_DEFAULT_URL; LCM_DEFAULT_URL=$(cat "$work/es/lcm_url") # the stack's own URL
  "$BIN/hrl-ctl" estop >"$work/ctl.out" 2>&1 || true
  sleep 1
  "$BIN/hrl-ctl" quit >/dev/null 2>&1 || true
  unset LCM_DEFAULT_URL
  set +e; timeout 30 tail --pid=$rs -f /dev/null; wait $rs 2>/dev/null; set -e
  # after the e-stop every state the sim publishes has its fault bit set and zero torque
  st=$("$BIN/hrl-report" -i "$work/es/log.lcm" -o "$work/es/rep" --every 1 --no-plots >/dev/null 2>&1 && echo yes || echo no)
  echo "  hrl-ctl estop: $(head -c 160 "$work/ctl.out" | tr '\n' ' ')"
  if [ "$st" = yes ] && [ -f "$work/es/rep/ROBOT_STATE.csv" ]; then
    # the fault column turns 1 and stays: the sim applies zero torque whatever it is sent
    f=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /^fault/) c = i; next }
                 c { if ($c == 1) on = 1; else if (on) back++; n += on }
                 END { printf "%d %d", n, back }' "$work/es/rep/ROBOT_STATE.csv")
    read -r on back <<<"$f"
    [ "$on" -gt 0 ] && [ "$back" -eq 0 ] && ok "the e-stop from hrl-ctl latched in the sim: $on states after it with the fault bit, none without" ||
      bad "e-stop: $on states with the fault bit, $back without after it"
  else
    bad "e-stop: no ROBOT_STATE table from the log"
  fi
else
  bad "e-stop: the stack made no progress"
fi

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
