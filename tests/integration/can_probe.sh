#!/usr/bin/env bash
# hrl-can-probe, the bring-up tool, against hrl-vrobot in both reply conventions (issue 18): each
# motor's id, the id its replies come on, their length, temperature; an id nobody has is silent.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
tmp=$(mktemp -d)
vr=
cleanup() { [ -n "$vr" ] && kill "$vr" 2>/dev/null; wait 2>/dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
fail=0
probe() { # probe NAME VROBOT-SETS...: a fresh virtual robot, one probe of ids 1-3
  local name=$1; shift
  build/bin/hrl-vrobot -c config/vrobot.ini -i "unix:$tmp/$name.sock" "$@" 2>"$tmp/$name.vr.err" &
  vr=$!
  for _ in $(seq 50); do [ -S "$tmp/$name.sock" ] && break; sleep 0.1; done
  build/bin/hrl-can-probe -c config/can.ini -i "unix:$tmp/$name.sock" --ids 1-3 --wait-ms 50 >"$tmp/$name.out" || true
  kill "$vr"; wait "$vr" 2>/dev/null || true; vr=
  sed "s/^/$name: /" "$tmp/$name.out"
}
want() { grep -q "$2" "$tmp/$1.out" || { echo "can_probe: FAIL: $1: no '$2'"; fail=1; }; }
probe motor --set vrobot.reply_id=motor --set vrobot.temp_c=33
want motor "id 1: replies on its own id (CubeMars AK V1.x: reply_id motor), 8 bytes"
want motor "id 2: replies on its own id (CubeMars AK V1.x: reply_id motor), 8 bytes.*33 deg C, error 0 (none)"
want motor "id 3: silent"
probe master --set vrobot.reply_id=master --set vrobot.extended_reply=false
want master "id 1: replies on the master id (bgkatz: reply_id master), 6 bytes"
want master "id 2: replies on the master id.*no temperature (6-byte reply: unmonitored)"
want master "2 motor(s) answered of ids 1-3"
[ $fail -eq 0 ] && echo "can_probe: all checks held"
exit $fail
