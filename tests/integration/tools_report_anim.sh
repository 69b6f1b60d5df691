#!/usr/bin/env bash
# hrl-report's animations of the first and the last successful stand-up, decoded by ImageMagick
# (a decoder that is not ours): as many frames as the trial's duration (from --info) at the stated
# rate, each frame 1/fps s, so the GIF plays at real speed; in the first frame the robot lies (its
# red head low, a body length from the ankle), in the last it stands (the head straight above
# the ankle, high); --fps that does not divide 100 is refused. The exact pixels of every frame
# against the kinematics are test_report's test_animation.
source "$(dirname "$0")/tools_lib.sh"
R="$B/hrl-report"
CONVERT=convert
[ -x /usr/bin/convert ] && CONVERT=/usr/bin/convert
command -v identify >/dev/null || { echo "missing identify (imagemagick, scripts/install-deps.sh)"; exit 1; }

# 4 trials of 1.5 s; trials 2 and 4 stand up, their last sub-goal switch at 1.0 s, so the
# animation (up to 2 s past it) is the whole trial
"$R" --demo-log "$T/demo.lcm" --demo-trials 4 --demo-seconds 1.5 >/dev/null
check "hrl-report writes the report with the animations" "$R" -i "$T/demo.lcm" -o "$T/out" --no-plots
"$R" --info "$T/demo.lcm" >"$T/info"
for which in first:2 last:4; do
  name=${which%:*}; trial=${which#*:}; gif="$T/out/standup_$name.gif"
  check "standup_$name.gif is trial $trial" grep -q "^animation standup_$name.gif: trial $trial," "$T/out/summary.txt"
  dur=$(awk -v t="$trial" '$1 == t && $4 == "success" { print $3 }' "$T/info")
  want=$(awk -v d="$dur" 'BEGIN { printf "%d", int(d * 25 + 1e-9) + 1 }')
  got=$(identify "$gif" 2>/dev/null | wc -l)
  check "standup_$name.gif: $want frames for $dur s at 25 fps ($got)" [ "$got" = "$want" ]
  delays=$(identify -format '%T\n' "$gif" | sort -u | tr '\n' ' ')
  check "every frame lasts 4/100 s (delays: $delays)" [ "$delays" = "4 " ]
  read -r X0 GROUND < <(sed -n "s/^animation standup_$name.gif: .* x0 \([0-9.]*\) ground \([0-9.]*\) .*/\1 \2/p" "$T/out/summary.txt")
  # the centre of the red head's pixels in frame K: "x y n"
  head_at() { "$CONVERT" "$gif[$1]" txt:- | grep -i '#C03020' |
    awk -F'[,:]' '{ x += $1; y += $2; n++ } END { if (n) printf "%.1f %.1f %d\n", x / n, y / n, n; else print "nan nan 0" }'; }
  read -r ux uy un < <(head_at $((want - 1)))
  check "last frame: the head stands above the ankle ($ux, $uy; ankle x $X0, ground $GROUND)" \
    awk -v x="$ux" -v y="$uy" -v n="$un" -v x0="$X0" -v g="$GROUND" 'BEGIN { exit !(n > 20 && (x - x0) ^ 2 < 9 && g - y > 150) }'
  read -r hx hy hn < <(head_at 0)
  check "frame 0: the head lies low (under 1/4 of its upright height), a body length from the ankle ($hx, $hy)" \
    awk -v x="$hx" -v y="$hy" -v n="$hn" -v x0="$X0" -v g="$GROUND" -v uy="$uy" 'BEGIN { H = g - uy
      exit !(n > 20 && g - y > 0 && g - y < H / 4 && (x - x0) ^ 2 > (H / 2) ^ 2) }'
done
check "--fps 10: 16 frames of 10/100 s" bash -c "'$R' -i '$T/demo.lcm' -o '$T/out10' --no-plots --fps 10 &&
  [ \$(identify '$T/out10/standup_first.gif' | wc -l) = 16 ] && [ \"\$(identify -format '%T\n' '$T/out10/standup_first.gif' | sort -u)\" = 10 ]"
set +e; "$R" -i "$T/demo.lcm" -o "$T/out3" --no-plots --fps 3 2>"$T/fps3.err"; rc=$?; set -e
check "--fps 3 is refused: one line, exit 2 (a usage error)" bash -c "[ $rc = 2 ] && [ \$(wc -l <'$T/fps3.err') = 1 ] && grep -q 'divisor of 100' '$T/fps3.err'"
check "--no-anim writes none" bash -c "'$R' -i '$T/demo.lcm' -o '$T/out-none' --no-plots --no-anim && ! ls '$T'/out-none/*.gif 2>/dev/null"
finish
