#!/usr/bin/env bash
# hrl-ctl over LCM in the private network: its commands arrive on OPERATOR as operator_t with the
# right command, seq and origin (recorded by lcm-logger, read back by hrl-report); the status view
# shows a replayed run's trial, sub-goal, servo and CAN state, once or refreshing; bad input is a
# one-line error with status 1.
source "$(dirname "$0")/tools_lib.sh"
CTL="$B/hrl-ctl"

check "-h prints the usage and exits 0" bash -c "'$CTL' -h | grep -q 'Usage: hrl-ctl'"
one_line_error() { # expected status 1 and a single line on stderr naming the problem
  local want=$1; shift
  set +e; "$@" >/dev/null 2>"$T/err"; local rc=$?; set -e
  [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && grep -q -- "$want" "$T/err" ||
    { echo "  rc=$rc: $(cat "$T/err")"; return 1; }
}
check "unknown command: one-line error, status 1" one_line_error "unknown command 'jump'" "$CTL" jump
check "no command: one-line error" one_line_error "no command" "$CTL"
check "--watch with a command is refused" one_line_error "status only" "$CTL" --watch start
check "a bad --set is refused" one_line_error "nosuch" "$CTL" --set nosuch.key=1 status
check "a repeated start is refused" one_line_error "repeat" "$CTL" --repeat 2 start
check "a bad --period is refused" one_line_error "period" "$CTL" --period x status --watch

# commands: recorded and decoded
start_logger "$T/ops.lcm"
"$CTL" start >"$T/start.out"
"$CTL" --repeat 2 estop >/dev/null
"$CTL" clear >/dev/null
stop_logger
check "start says what it sent" grep -q "sent start (seq 1, origin .*:[0-9]*) on OPERATOR" "$T/start.out"
"$B/hrl-report" -i "$T/ops.lcm" -o "$T/ops" --no-plots 2>/dev/null
# columns: utime, seq, command, origin
cut -d, -f2,3 "$T/ops/OPERATOR.csv" | tail -n +2 >"$T/ops.got"
printf '1,1\n1,3\n1,3\n1,5\n' >"$T/ops.want"
check "OPERATOR carries start, estop twice (same seq), clear" cmp -s "$T/ops.got" "$T/ops.want"
origins=$(cut -d, -f4 "$T/ops/OPERATOR.csv" | tail -n +2 | sort -u | wc -l)
check "each hrl-ctl names itself host:pid ($origins origins for 3 processes)" [ "$origins" -eq 3 ]

# status with nobody talking: exit 2 and says so
set +e; "$CTL" status --wait 0.3 >"$T/quiet.out" 2>"$T/quiet.err"; rc=$?; set -e
check "status with nothing heard exits 2 and says so" \
  bash -c "[ $rc -eq 2 ] && grep -q 'nothing heard' '$T/quiet.err' && grep -q 'nothing on TRIAL' '$T/quiet.out'"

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
finish
