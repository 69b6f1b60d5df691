#!/usr/bin/env bash
# hrl-ctl over LCM in the private network: its commands arrive on OPERATOR as operator_t with the
# right command, seq and origin (recorded by lcm-logger, read back by hrl-report); the status view
# shows a replayed run's trial, sub-goal, servo and CAN state, once or refreshing; bad input is a
# one-line error with status 1 (2 for a usage error).
source "$(dirname "$0")/tools_lib.sh"
CTL="$B/hrl-ctl"

check "-h prints the usage and exits 0" bash -c "'$CTL' -h | grep -q 'Usage: hrl-ctl'"
one_line_error() { # RC WANT CMD...: expected status RC and a single line on stderr naming the problem
  local want_rc=$1 want=$2; shift 2
  set +e; "$@" >/dev/null 2>"$T/err"; local rc=$?; set -e
  [ $rc -eq "$want_rc" ] && [ "$(wc -l <"$T/err")" -eq 1 ] && grep -q -- "$want" "$T/err" ||
    { echo "  rc=$rc: $(cat "$T/err")"; return 1; }
}
check "unknown command: one-line usage error, status 2" one_line_error 2 "unknown command 'jump'" "$CTL" jump
check "no command: one-line usage error" one_line_error 2 "no command" "$CTL"
check "--watch with a command is refused" one_line_error 2 "status only" "$CTL" --watch start
check "a bad --set is refused (status 1)" one_line_error 1 "nosuch" "$CTL" --set nosuch.key=1 status
check "a repeated start is refused" one_line_error 2 "repeat" "$CTL" --repeat 2 start
check "--repeat with estop is refused (it resends until confirmed)" one_line_error 2 "repeat" "$CTL" --repeat 2 estop
check "a bad --timeout is refused" one_line_error 2 "timeout" "$CTL" --timeout 0 estop
check "a bad --period is refused" one_line_error 2 "period" "$CTL" --period x status --watch

# commands: recorded and decoded
start_logger "$T/ops.lcm"
"$CTL" start >"$T/start.out"
"$CTL" estop --timeout 0.2 >/dev/null 2>&1 || true # nobody confirms: resent for 0.2 s, exit 3
"$CTL" clear --timeout 0.2 >/dev/null 2>&1 || true
"$CTL" --repeat 2 stop >/dev/null
stop_logger
check "start says what it sent" grep -q "sent start (seq 1, origin .*:[0-9]*) on OPERATOR" "$T/start.out"
"$B/hrl-report" -i "$T/ops.lcm" -o "$T/ops" --no-plots 2>/dev/null
# columns: utime, seq, command, origin
cut -d, -f2,3 "$T/ops/OPERATOR.csv" | tail -n +2 >"$T/ops.got"
uniq -c "$T/ops.got" | awk '{print ($1 >= 3 ? "n" : $1) "," $2}' >"$T/ops.runs"
printf '1,1,1\nn,1,3\nn,1,5\n2,1,2\n' >"$T/ops.want"
check "OPERATOR carries start once, estop and clear resent with one seq, stop twice ($(tr '\n' ' ' <"$T/ops.runs"))" \
  cmp -s "$T/ops.runs" "$T/ops.want"
origins=$(cut -d, -f4 "$T/ops/OPERATOR.csv" | tail -n +2 | sort -u | wc -l)
check "each hrl-ctl names itself host:pid ($origins origins for 4 processes)" [ "$origins" -eq 4 ]

# status with nobody talking: exit 4 and says so
set +e; "$CTL" status --wait 0.3 >"$T/quiet.out" 2>"$T/quiet.err"; rc=$?; set -e
check "status with nothing heard exits 4 and says so" \
  bash -c "[ $rc -eq 4 ] && grep -q 'nothing heard' '$T/quiet.err' && grep -q 'nothing on TRIAL' '$T/quiet.out'"

# status during a replayed run
"$B/hrl-report" --demo-log "$T/run.lcm" --demo-trials 3 --demo-seconds 1.5 >/dev/null
lcm-logplayer "$T/run.lcm" >/dev/null 2>&1 &
PLAYER=$!
PIDS+=("$PLAYER")
sleep 0.3
"$CTL" status --wait 2 >"$T/status.out"
check "status shows the running trial" grep -Eq '^trial +[1-3] running' "$T/status.out"
check "status shows the sub-goal" grep -Eq '^sub-goal +trial [1-3] step [0-2] cell' "$T/status.out"
check "status shows servo health" grep -Eq '^servo +lockstep +OK +periods' "$T/status.out"
check "status shows CAN health" grep -Eq '^can +RUNNING +watchdog OK +motors ok/ok' "$T/status.out"
check "status shows CAN_STATUS's fault cause, reply ids, lost replies and dropped frames" \
  grep -Eq '^can +RUNNING .* fault none +reply-id master/motor +lost 4/7 +tx-dropped 9' "$T/status.out"
check "status shows the learner and the sim" \
  bash -c "grep -Eq '^learner +modules' '$T/status.out' && grep -Eq '^sim +steps' '$T/status.out'"
# refreshing, not a terminal: one plain line per period until SIGINT, then exit 0; the status
# channels are marked stale once the run has ended
"$CTL" status --watch --period 0.25 --stale 1 >"$T/watch.out" 2>&1 &
WATCH=$!
PIDS+=("$WATCH")
wait "$PLAYER" || true
sleep 1.6
kill -INT "$WATCH"
set +e; wait "$WATCH"; rc=$?; set -e
lines=$(grep -c ' trial=[1-3] phase=' "$T/watch.out" || true)
check "--watch without a tty prints plain lines ($lines) and exits 0 on SIGINT (rc $rc)" \
  bash -c "[ $rc -eq 0 ] && [ $lines -ge 8 ] && ! grep -q $'\033' '$T/watch.out'"
check "while the run goes on the servo is OK, after its end stale" \
  bash -c "grep -q 'servo=OK' '$T/watch.out' && tail -n 1 '$T/watch.out' | grep -q 'servo=stale can=stale'"
# ---- e-stop and clear are confirmed, not fire-and-forget -----------------------------------------
PEER=${PEER:-build/tests/ctl_peer}
peer() { # NAME ARGS...: a stand-in receiver in the background, its summary in $T/NAME.peer
  local n=$1; shift
  "$PEER" "$@" >"$T/$n.peer" 2>&1 &
  PEER_PID=$!
  PIDS+=("$PEER_PID")
  sleep 0.3
}
peer_done() { kill -INT "$PEER_PID" 2>/dev/null || true; wait "$PEER_PID" 2>/dev/null || true; }
ctl_rc() { set +e; "$CTL" "$@" >"$T/ctl.out" 2>"$T/ctl.err"; CTL_RC=$?; set -e; }
ctl_rc estop --timeout 0.5
check "estop with nothing listening: exit 3, says not confirmed (rc $CTL_RC)" \
  bash -c "[ $CTL_RC -eq 3 ] && grep -q 'NOT confirmed' '$T/ctl.err' && [ \$(wc -l <'$T/ctl.err') -eq 1 ]"
# a robot: servo and CAN driver; the first 3 datagrams are lost: the e-stop is resent until both
# report the latch, every resend with the same seq
peer robot --servo --clocked --can --drop 3
ctl_rc estop
peer_done
check "estop over a lossy network: resent until the servo and hrl-can confirm (rc $CTL_RC)" \
  bash -c "[ $CTL_RC -eq 0 ] && grep -q 'hrl-servo' '$T/ctl.out' && grep -q 'hrl-can' '$T/ctl.out' && grep -q 'latched 1' '$T/robot.peer'"
check "every resend carries one seq ($(cat "$T/robot.peer"))" \
  bash -c "grep -Eq 'datagrams ([4-9]|[1-9][0-9]+) seqs 1 ' '$T/robot.peer'"
peer robot2 --servo --clocked --can --latched --drop 2
ctl_rc clear
peer_done
check "clear over a lossy network: resent until both report the latch lifted (rc $CTL_RC)" \
  bash -c "[ $CTL_RC -eq 0 ] && grep -q 'latched 0' '$T/robot2.peer' && grep -q 'lifted' '$T/ctl.out'"
peer stuck --servo --clocked --can-stuck
ctl_rc estop --timeout 0.6
peer_done
check "estop that hrl-can does not report (FAULT): exit 3, names hrl-can (rc $CTL_RC)" \
  bash -c "[ $CTL_RC -eq 3 ] && grep -q 'hrl-can' '$T/ctl.err'"
peer nosim --servo
ctl_rc estop --timeout 0.6
peer_done
check "estop with a servo but no plant heard: exit 3 (rc $CTL_RC)" \
  bash -c "[ $CTL_RC -eq 3 ] && grep -q 'plant' '$T/ctl.err'"
peer sim --servo --sim
ctl_rc estop
peer_done
check "estop in simulation: the servo confirms, hrl-sim has no latch to report (rc $CTL_RC)" \
  bash -c "[ $CTL_RC -eq 0 ] && grep -q 'hrl-sim' '$T/ctl.out'"

# ---- a TRIAL flood with oversized claims does not grow hrl-ctl; a closed pipe ends --watch --------
"$CTL" status --watch --period 0.2 >/dev/null 2>&1 &
WATCH2=$!
PIDS+=("$WATCH2")
sleep 0.3
peer flood --flood-trial --for 2
wait "$PEER_PID" || true
peak=$(awk '/^VmPeak/ {print $2}' "/proc/$WATCH2/status")
kill -INT "$WATCH2"; wait "$WATCH2" || true
check "a TRIAL flood claiming 2^27 cells each: hrl-ctl's peak stays under 300 MB (${peak} kB)" \
  [ "$peak" -lt 300000 ]
set +e
timeout -k 1 20 bash -c "'$CTL' status --watch --period 0.1 | head -n 1 >/dev/null"; rc=$?
set -e
check "status --watch | head -1 ends (rc $rc)" [ $rc -eq 0 ]
finish
