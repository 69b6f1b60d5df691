#!/usr/bin/env bash
# hrl-can-probe measure against hrl-vrobot (issue 18 item 8): the robot's joint has a sign, gear
# and offset the probe's config does not know (config/can.ini: 1, 1, 0); the operator's hand (the
# robot's --control 'turn J DEG') turns it by a known angle between two Enters; the printed
# [motorN] lines must give back the robot's own sign, gear (within 1 %) and offset_deg (within
# 0.5 deg). Two joints with opposite signs, so a probe that prints one sign always fails; a third
# run turns nothing and must say so (status 3), not print lines.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
trap '' PIPE
tmp=$(mktemp -d)
vr= pr=
cleanup() {
  for p in $pr $vr; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [ -n "${KEEP:-}" ]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
fail=0
bad() { echo "can_probe_measure: FAIL: $*"; fail=1; }
until_file() { # until_file FILE PATTERN: up to 30 s
  for _ in $(seq 300); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  bad "never saw '$2' in $(basename "$1")"; return 1
}

# measure NAME JOINT J TURN FROM SIGN GEAR OFFSET [no-turn]: the robot lying at start_deg with
# joint J at FROM deg, its [motorJ] sign, gear and offset_deg as given
measure() {
  local n=$1 joint=$2 j=$3 turn=$4 from=$5 sign=$6 gear=$7 off=$8 noturn=${9:-}
  local start="0,10,-20"
  [ "$j" = 0 ] && start="0,$from,-20" || start="0,10,$from"
  build/bin/hrl-vrobot -c config/vrobot.ini -i "unix:$tmp/$n.vr" --control "$tmp/$n.ctl" \
    --set vrobot.start_deg="$start" --set "motor$j.sign=$sign" --set "motor$j.gear=$gear" \
    --set "motor$j.offset_deg=$off" --set "motor$j.start_min_deg=-360" --set "motor$j.start_max_deg=360" \
    2>"$tmp/$n.vr.err" &
  vr=$!
  for _ in $(seq 100); do [ -S "$tmp/$n.vr" ] && break; sleep 0.1; done
  mkfifo "$tmp/$n.keys"
  build/bin/hrl-can-probe -c config/probe.ini -i "unix:$tmp/$n.vr" measure "$joint" --turn "$turn" --from "$from" \
    <"$tmp/$n.keys" >"$tmp/$n.out" 2>"$tmp/$n.err" &
  pr=$!
  exec 3>"$tmp/$n.keys"
  until_file "$tmp/$n.out" "press Enter" || true
  printf '\n' >&3 2>/dev/null || true
  until_file "$tmp/$n.out" "first mark" || true
  if [ -z "$noturn" ]; then
    echo "turn $j $turn" >"$tmp/$n.ctl"
    until_file "$tmp/$n.vr.err" "turn of joint $j by .* done" || true
  else
    sleep 1
  fi
  printf '\n' >&3 2>/dev/null || true
  exec 3>&-
  rc=0; wait "$pr" || rc=$?
  pr=
  kill "$vr" 2>/dev/null || true; wait "$vr" 2>/dev/null || true; vr=
  sed "s/^/$n: /" "$tmp/$n.out" "$tmp/$n.err"
}
# the printed value of KEY in the probe's output
val() { sed -n "s/^$2 = //p" "$tmp/$1.out"; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; exit !(a != "" && d <= t && -d <= t) }'; }
check() { # check NAME J SIGN GEAR OFFSET
  local n=$1 j=$2 sign=$3 gear=$4 off=$5
  [ $rc -eq 0 ] || bad "$n: status $rc"
  grep -qx "\[motor$j\]" "$tmp/$n.out" || bad "$n: no [motor$j] line"
  [ "$(val "$n" sign)" = "$sign" ] || bad "$n: sign '$(val "$n" sign)', the robot's is $sign"
  near "$(val "$n" gear)" "$gear" "$(awk -v g="$gear" 'BEGIN { print g / 100 }')" ||
    bad "$n: gear '$(val "$n" gear)', the robot's is $gear"
  near "$(val "$n" offset_deg)" "$off" 0.5 || bad "$n: offset_deg '$(val "$n" offset_deg)', the robot's is $off"
}

measure knee knee 1 30 -20 -1 2 15
check knee 1 -1 2 15
measure hip hip 0 -20 10 1 6 -5
check hip 0 1 6 -5
measure still knee 1 30 -20 -1 2 15 no-turn
[ $rc -eq 3 ] || bad "still: status $rc, want 3 (nothing turned)"
grep -q "was the knee turned" "$tmp/still.err" || bad "still: no word that nothing moved"
grep -q "^sign = " "$tmp/still.out" && bad "still: printed config lines for a joint that did not move"

[ $fail -eq 0 ] && echo "can_probe_measure: all checks held"
exit $fail
