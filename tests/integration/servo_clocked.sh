#!/usr/bin/env bash
# hrl-servo in clocked mode for a few hundred 1 ms periods inside the private network, fed by
# servo_peer at 1 kHz (with an ESTOP and CLEAR mid-run, then SIGTERM). Checks that the statistics are
# consistent (p50 <= p99 <= max, overruns <= periods, periods as counted by the peer's last status),
# that commands stay within the torque limit and that shutdown sends zero torque. No time assertion.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
tmp=$(mktemp -d); trap 'kill $sv 2>/dev/null || true; rm -rf "$tmp"' EXIT
field() { sed -n "s/.* $1 \([-0-9.]*\).*/\1/p" "$2" | head -1; }

build/bin/hrl-servo --mode clocked --set servo.status_hz=20 >"$tmp/servo.out" 2>"$tmp/servo.err" &
sv=$!
rc=0
build/tests/servo_peer --mode clocked --states 400 --estop --min-status 3 --kill $sv \
  >"$tmp/peer.out" || rc=$?
src=0; wait $sv || src=$?
cat "$tmp/peer.out" "$tmp/servo.out"; sed 's/^/servo stderr: /' "$tmp/servo.err"
[ $rc -eq 0 ] || { echo "FAIL: servo_peer reported errors (rc $rc)"; exit 1; }
[ $src -eq 0 ] || { echo "FAIL: hrl-servo exited $src after SIGTERM"; exit 1; }

periods=$(field periods "$tmp/servo.out"); overruns=$(field overruns "$tmp/servo.out")
p50=$(field p50 "$tmp/servo.out"); p99=$(field p99 "$tmp/servo.out"); max=$(field max "$tmp/servo.out")
last=$(field last_periods "$tmp/peer.out"); answered=$(field states_answered "$tmp/peer.out")
bad=$(field bad "$tmp/peer.out")
for v in periods overruns p50 p99 max last answered bad; do
  [ -n "${!v}" ] || { echo "FAIL: no '$v' in the summaries"; exit 1; }
done
fail=0
check() { if eval "$1"; then echo "ok: $2"; else echo "FAIL: $2 ($1)"; fail=1; fi; }
check "[ $periods -ge 400 ]" "at least one period per state published ($periods)"
check "[ $p50 -le $p99 ] && [ $p99 -le $max ]" "p50 $p50 <= p99 $p99 <= max $max"
check "[ $overruns -le $periods ]" "overruns $overruns <= periods $periods"
check "[ $last -eq $periods ]" "final SERVO_STATUS counts the periods the servo ran ($last)"
check "[ $answered -ge 300 ]" "most states were commanded from ($answered of 400+)"
check "[ $bad -eq 0 ]" "no command outside the limit or malformed"
exit $fail
