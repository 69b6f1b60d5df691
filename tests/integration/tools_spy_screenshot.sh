#!/usr/bin/env bash
# lcm-spy for real: in the private network, under Xvfb, tools/spy.sh starts lcm-spy with the
# project's jar, lcm-logplayer replays a synthetic run, and screenshots of the channel table and of
# the ROBOT_STATE viewer go to build/spy_channels.png and build/spy_robot_state.png for a person to
# look at (every channel listed with its hrl type, nothing undecodable, the fields decoded).
# Not part of make test (a JVM under Xvfb takes seconds); run it alone:
#   tests/integration/tools_spy_screenshot.sh
source "$(dirname "$0")/tools_lib.sh"
OUT=${HRL_SPY_OUT:-build}
need=()
for c in Xvfb xwd xwininfo xdotool convert java; do command -v "$c" >/dev/null || need+=("$c"); done
if [ ${#need[@]} -gt 0 ]; then
  echo "missing: ${need[*]} (scripts/install-deps.sh installs xvfb x11-apps x11-utils xdotool imagemagick)"
  exit 1
fi
# ImageMagick's own convert, not a stand-in earlier on the PATH
CONVERT=convert
[ -x /usr/bin/convert ] && CONVERT=/usr/bin/convert

d=91
while [ -e "/tmp/.X11-unix/X$d" ] || [ -e "/tmp/.X$d-lock" ]; do d=$((d + 1)); done
Xvfb ":$d" -screen 0 1024x768x24 -nolisten tcp >"$T/xvfb.out" 2>&1 &
PIDS+=($!)
export DISPLAY=":$d"
# a busy machine can take many seconds to bring Xvfb up: wait for it to answer, not for a socket
for _ in $(seq 300); do timeout 5 xwininfo -root >/dev/null 2>&1 && break; sleep 0.1; done
if ! timeout 5 xwininfo -root >/dev/null 2>&1; then
  fail "Xvfb answers on $DISPLAY: $(cat "$T/xvfb.out")"; finish; exit 1
fi
ok "Xvfb answers on $DISPLAY"

"$B/hrl-report" --demo-log "$T/run.lcm" --demo-trials 6 --demo-seconds 2 >/dev/null
tools/spy.sh >"$T/spy.out" 2>&1 &
SPY=$!
PIDS+=("$SPY")
win=""
for _ in $(seq 300); do
  win=$(timeout 5 xdotool search --name "LCM Spy" 2>/dev/null | head -n 1 || true)
  [ -n "$win" ] && break
  kill -0 "$SPY" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$win" ]; then
  fail "the lcm-spy window opens: $(tail -n 5 "$T/spy.out")"; finish; exit 1
fi
ok "the lcm-spy window opens"
check "lcm-spy found the project's 12 types in the jar" grep -q "Found 12 LCM types" "$T/spy.out"

( lcm-logplayer -s 4 "$T/run.lcm"; lcm-logplayer "$T/run.lcm" ) >/dev/null 2>&1 &
PLAYER=$!
PIDS+=("$PLAYER")
sleep 4
shot() { xwd -root -silent >"$T/shot.xwd" && "$CONVERT" "xwd:$T/shot.xwd" "$1"; }
check "screenshot of the channel table: $OUT/spy_channels.png" shot "$OUT/spy_channels.png"
# open ROBOT_STATE's viewer: rows are sorted by channel name, ROBOT_STATE is the 7th of 11
geo=$(timeout 5 xwininfo -id "$win" | awk '/Absolute upper-left X/{x=$NF} /Absolute upper-left Y/{y=$NF} END{print x, y}')
read -r wx wy <<<"$geo"
timeout 5 xdotool mousemove $((wx + 60)) $((wy + 20 + 6 * 16 + 8)) click --repeat 2 --delay 80 1
sleep 2.5
check "screenshot of the ROBOT_STATE viewer: $OUT/spy_robot_state.png" shot "$OUT/spy_robot_state.png"
check "lcm-spy is still running" kill -0 "$SPY"
for f in "$OUT/spy_channels.png" "$OUT/spy_robot_state.png"; do
  check "$f is a real picture" bash -c "[ \$(stat -c %s '$f') -gt 5000 ]"
done
finish
