#!/usr/bin/env bash
# hrl-view draws what it hears where the kinematics put it. In the private network:
#   1. headless: hrl-view --screenshot listens, build/tests/view_pub publishes a known little run
#      (3 ended trials, trial 4's start, 2 sub-goals, SERVO_STATUS, one ROBOT_STATE) and prints
#      where the head, the toe and the ghost's head must be (common/robot.h's kinematics, in the
#      ground frame); the pixels there must be the head's red, the foot's grey and the ghost's blue,
#      and where a mirrored figure would put the head, the background. The e-stop is red text.
#   2. a replay: hrl-report --demo-log through lcm-logplayer, drawn after 500 messages;
#   3. the real window under Xvfb: the same pixels in a screenshot of the screen, and SIGTERM
#      closes it with status 0.
# Also: nothing in tools/view publishes; no display and bad input give one line and status 1.
source "$(dirname "$0")/tools_lib.sh"
CONVERT=convert
[ -x /usr/bin/convert ] && CONVERT=/usr/bin/convert
PUB=build/tests/view_pub
VIEW=$B/hrl-view
for c in "$VIEW" "$PUB"; do [ -x "$c" ] || { echo "missing $c: run make"; exit 1; }; done
need=()
for c in Xvfb xwd xwininfo "$CONVERT" lcm-logplayer; do command -v "$c" >/dev/null || need+=("$c"); done
if [ ${#need[@]} -gt 0 ]; then
  echo "missing: ${need[*]} (scripts/install-deps.sh installs xvfb x11-apps x11-utils imagemagick)"
  exit 1
fi

# the pixel's colour, RRGGBB, in a picture
pixel() { "$CONVERT" "$1" -format "%[hex:p{$2,$3}]" info: 2>/dev/null | cut -c1-6; }
# the pixel of a ground-frame point (m) with hrl-view's printed mapping: px = ankle_x + scale x,
# py = ground_y - scale z (computed here, not by hrl-view, so a mirrored drawing cannot agree)
to_px() { awk -v ax="$ANKLE_X" -v gy="$GROUND_Y" -v s="$SCALE" -v x="$1" -v z="$2" \
  'BEGIN { printf "%d %d\n", int(ax + s * x), int(gy - s * z) }'; }
mapping() { # reads hrl-view's "scene: ankle_x A ground_y G scale S px/m" line
  read -r ANKLE_X GROUND_Y SCALE < <(sed -n 's/.*ankle_x \([0-9.]*\) ground_y \([0-9.]*\) scale \([0-9.]*\) px\/m.*/\1 \2 \3/p' "$1")
  [ -n "${SCALE:-}" ]
}
# check_at NAME PICTURE X Z WANT [OFFX OFFY]: the pixel of ground point (X, Z) is colour WANT
# (RRGGBB, or "blue": blue clearly above red and green)
check_at() {
  local name=$1 pic=$2 want=$5 px py got
  read -r px py < <(to_px "$3" "$4")
  px=$((px + ${6:-0})); py=$((py + ${7:-0}))
  got=$(pixel "$pic" "$px" "$py")
  if [ "$want" = blue ]; then
    local r=$((16#${got:0:2})) g=$((16#${got:2:2})) b=$((16#${got:4:2}))
    if [ $b -gt $((r + 40)) ] && [ $b -gt $((g + 20)) ]; then ok "$name at ($px, $py) is blue ($got)"
    else fail "$name at ($px, $py) is blue: got $got"; fi
  elif [ "$got" = "$want" ]; then ok "$name at ($px, $py) is $want"
  else fail "$name at ($px, $py) is $want: got ${got:-nothing}"; fi
}
red_text_pixels() { # pixels of the alarm red in the two text lines
  "$CONVERT" "$1" -crop 960x46+0+0 +repage txt:- | grep -ci '#D00000' || true
}

check "nothing in tools/view publishes" bash -c "! grep -nE '(lcm_publish|_t_publish)[[:space:]]*\\(' tools/view/*.[ch]"
out=$(env -u DISPLAY -u WAYLAND_DISPLAY "$VIEW" 2>&1) && rc=0 || rc=$?
check "no display: status 1 and one line ($out)" \
  bash -c "[ $rc = 1 ] && [ \$(printf '%s\n' \"\$1\" | wc -l) = 1 ] && grep -q 'no display' <<<\"\$1\"" _ "$out"
out=$("$VIEW" --size 10 2>&1) && rc=0 || rc=$?
check "bad --size: status 2 (a usage error) and one line" bash -c "[ $rc = 2 ] && [ \$(printf '%s\n' \"\$1\" | wc -l) = 1 ]" _ "$out"

# ---- 1. headless screenshot of known messages --------------------------------------------------
shoot() { # shoot PNG [view_pub args]: hrl-view --screenshot after view_pub's 8 messages
  local png=$1; shift
  "$VIEW" --screenshot "$png" --after 8 --timeout 15 >"$T/view.out" 2>"$T/view.err" &
  local v=$!
  PIDS+=("$v")
  for _ in $(seq 100); do grep -q "listening on" "$T/view.err" && break; sleep 0.1; done
  "$PUB" "$@" >"$T/pub.out"
  wait "$v"
}
check "hrl-view --screenshot after the 8 known messages" shoot "$T/known.png"
cat "$T/view.out"
check "hrl-view printed its scene mapping" mapping "$T/view.out"
read -r _ HX HZ < <(grep '^head ' "$T/pub.out")
read -r _ TX TZ < <(grep '^toe ' "$T/pub.out")
read -r _ GX GZ < <(grep '^ghost_head ' "$T/pub.out")
read -r _ EX EZ < <(grep '^empty ' "$T/pub.out")
check_at "the head" "$T/known.png" "$HX" "$HZ" D02818
check_at "the toe of the foot" "$T/known.png" "$TX" "$TZ" 505050
check_at "the ghost's head (the sub-goal posture)" "$T/known.png" "$GX" "$GZ" blue
check_at "the mirrored head's place (background)" "$T/known.png" "$EX" "$EZ" F5F5F0
check_at "the ground line under the ankle" "$T/known.png" 0 0 806040 0 1
n=$(red_text_pixels "$T/known.png")
check "no red text without an e-stop ($n red pixels)" test "$n" = 0
check "hrl-view --screenshot with an e-stop on SERVO_STATUS" shoot "$T/estop.png" --estop
n=$(red_text_pixels "$T/estop.png")
check "the e-stop is red text ($n red pixels)" bash -c "[ $n -gt 30 ]"
cp "$T/known.png" "${HRL_VIEW_OUT:-build}/view_known.png" 2>/dev/null || true

# ---- 2. a replay ------------------------------------------------------------------------------
"$B/hrl-report" --demo-log "$T/demo.lcm" --demo-trials 2 --demo-seconds 1 >/dev/null
"$VIEW" --screenshot "$T/replay.png" --after 500 --timeout 30 >"$T/replay.out" 2>"$T/replay.err" &
v=$!
PIDS+=("$v")
for _ in $(seq 100); do grep -q "listening on" "$T/replay.err" && break; sleep 0.1; done
lcm-logplayer -s 2 "$T/demo.lcm" >/dev/null 2>&1 || true
check "hrl-view draws a replay of hrl-report --demo-log" wait "$v"
body=$("$CONVERT" "$T/replay.png" txt:- | grep -ci '#303030' || true)
check "the replay's robot is drawn ($body body pixels)" bash -c "[ $body -gt 200 ]"

# ---- 3. the real window, under Xvfb -----------------------------------------------------------
d=91
while [ -e "/tmp/.X11-unix/X$d" ] || [ -e "/tmp/.X$d-lock" ]; do d=$((d + 1)); done
Xvfb ":$d" -screen 0 1024x768x24 -nolisten tcp >"$T/xvfb.out" 2>&1 &
PIDS+=($!)
export DISPLAY=":$d"
for _ in $(seq 300); do timeout 5 xwininfo -root >/dev/null 2>&1 && break; sleep 0.1; done
if ! timeout 5 xwininfo -root >/dev/null 2>&1; then
  fail "Xvfb answers on $DISPLAY: $(cat "$T/xvfb.out")"; finish; exit 1
fi
"$VIEW" --size 960x600 >"$T/win.out" 2>"$T/win.err" &
WIN=$!
PIDS+=("$WIN")
geo=""
for _ in $(seq 150); do
  geo=$(timeout 5 xwininfo -name "hrl-view  udpm://239.255.76.67:7667?ttl=0" 2>/dev/null \
        | awk '/Absolute upper-left X/{x=$NF} /Absolute upper-left Y/{y=$NF} END{if (x != "") print x, y}' || true)
  [ -n "$geo" ] && grep -q "listening on" "$T/win.err" && break
  kill -0 "$WIN" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$geo" ]; then
  fail "the hrl-view window opens: $(cat "$T/win.err")"; finish; exit 1
fi
ok "the hrl-view window opens at $geo"
read -r wx wy <<<"$geo"
"$PUB" >/dev/null
# the window redraws at most 25 times a second: on a busy machine, give it a few seconds
read -r hpx hpy < <(to_px "$HX" "$HZ")
for _ in $(seq 20); do
  sleep 0.3
  xwd -root -silent >"$T/screen.xwd" && "$CONVERT" "xwd:$T/screen.xwd" "$T/screen.png"
  [ "$(pixel "$T/screen.png" $((hpx + wx)) $((hpy + wy)))" = D02818 ] && break
done
check_at "in the window: the head" "$T/screen.png" "$HX" "$HZ" D02818 "$wx" "$wy"
check_at "in the window: the toe" "$T/screen.png" "$TX" "$TZ" 505050 "$wx" "$wy"
check_at "in the window: the mirrored head's place" "$T/screen.png" "$EX" "$EZ" F5F5F0 "$wx" "$wy"
kill -TERM "$WIN"
rc=0; wait "$WIN" || rc=$?
check "SIGTERM closes the window with status 0 (got $rc)" test "$rc" = 0
finish
