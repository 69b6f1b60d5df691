#!/usr/bin/env bash
# tools/spy.sh (make spy) never replays a log into a running stack: --replay plays into a new
# private network of its own, even when called from inside a stack's network and with
# $HRL_STACK_PID set. Oracle: lcm-logger in this network (standing for the live stack) records
# none of the replayed messages while spy.sh replays. Joining names the stack exactly: --join
# RUN_DIR reads RUN_DIR/stack.pid and refuses a folder without one or a pid that is not that
# run's run-sim.sh; a replay with --join, or on the host's network, is refused. lcm-spy itself is
# a stand-in here (a `java` that waits), so no JVM or display is needed.
source "$(dirname "$0")/tools_lib.sh"
SPY=tools/spy.sh
mkdir -p "$T/bin"
printf '#!/bin/sh\nsleep 6\n' >"$T/bin/java"
chmod +x "$T/bin/java"
"$B/hrl-report" --demo-log "$T/demo.lcm" --demo-trials 1 --demo-seconds 0.5 >/dev/null

# a stand-in for the live stack's process in this network
sleep 60 &
STACK=$!
PIDS+=("$STACK")
start_logger "$T/live.lcm"
set +e
HRL_STACK_PID=$STACK PATH="$T/bin:$PATH" DISPLAY=:0 timeout -k 2 30 "$SPY" --replay "$T/demo.lcm" >"$T/spy.out" 2>&1
rc=$?
set -e
stop_logger
"$B/hrl-report" -i "$T/live.lcm" -o "$T/live" --no-plots 2>/dev/null
heard=$(awk '/^events:/ {print $2}' "$T/live/summary.txt")
check "spy.sh --replay ran (rc $rc: $(tr "\n" " " <"$T/spy.out"))" [ $rc -eq 0 ]
check "the running stack's network heard none of the replay ($heard messages)" [ "$heard" = 0 ]
check "spy.sh says the replay has a network of its own" grep -q "new private network" "$T/spy.out"

one_line_error() { # WORD CMD...: exit 1, one line on stderr with WORD
  local want=$1; shift
  set +e; "$@" >/dev/null 2>"$T/err"; local rc=$?; set -e
  [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && grep -q -- "$want" "$T/err" ||
    { echo "  rc=$rc: $(cat "$T/err")"; return 1; }
}
mkdir "$T/run"
check "--join a folder without stack.pid is refused" one_line_error "stack.pid" "$SPY" --join "$T/run" --print-network
echo "$STACK" >"$T/run/stack.pid"
check "--join a folder whose stack.pid is not its run-sim.sh is refused" one_line_error "not that run" "$SPY" --join "$T/run" --print-network
check "--replay with --join is refused" one_line_error "not with --join" "$SPY" --replay "$T/demo.lcm" --join "$STACK"
check "--replay on the host's network is refused" one_line_error "host" env HRL_NETNS=host "$SPY" --replay "$T/demo.lcm"
check "--join PID names that process's network" bash -c "'$SPY' --join $STACK --print-network | grep -q 'process $STACK'"
finish
