#!/usr/bin/env bash
# hrl-report -i on files that are not whole LCM logs: random bytes, a text file, an empty file,
# /dev/zero, a FIFO, a log cut inside its last event. Each is refused with one line on stderr and
# exit 1, within a few seconds (no scan of an endless device), and nothing is written. A whole log
# is read, and the summary says how many ROBOT_STATE ticks it lacks (here none).
source "$(dirname "$0")/tools_lib.sh"
R="$B/hrl-report"

"$R" --demo-log "$T/good.lcm" --demo-trials 2 --demo-seconds 0.5 >/dev/null
head -c 20000 /dev/urandom >"$T/random.bin"
: >"$T/empty.lcm"
size=$(stat -c %s "$T/good.lcm")
head -c $((size - 7)) "$T/good.lcm" >"$T/cut.lcm"
mkfifo "$T/fifo"
refused() { # NAME FILE WORD: exit 1 within 10 s, one stderr line with WORD, no output folder
  local name=$1 file=$2 word=$3
  set +e; timeout -k 2 10 "$R" -i "$file" -o "$T/out-$name" --no-plots >/dev/null 2>"$T/$name.err"; local rc=$?; set -e
  [ $rc -eq 1 ] && [ "$(wc -l <"$T/$name.err")" -eq 1 ] && grep -q -- "$word" "$T/$name.err" &&
    [ ! -e "$T/out-$name" ] || { echo "  rc=$rc: $(head -c 300 "$T/$name.err")"; return 1; }
}
check "random bytes are refused" refused random "$T/random.bin" "not an LCM log"
check "README.md is refused" refused readme README.md "not an LCM log"
check "an empty file is refused" refused empty "$T/empty.lcm" "empty"
check "/dev/zero is refused at once" refused zero /dev/zero "not a regular file"
check "a FIFO is refused" refused fifo "$T/fifo" "not a regular file"
check "a log cut inside its last event is refused" refused cut "$T/cut.lcm" "truncated"
set +e; "$R" --compare "$T/good.lcm" "$T/cut.lcm" >/dev/null 2>"$T/cmp.err"; rc=$?; set -e
check "--compare with a cut log: exit 1, names it" bash -c "[ $rc -eq 1 ] && grep -q truncated '$T/cmp.err'"
check "a whole log is read" "$R" -i "$T/good.lcm" -o "$T/out-good" --no-plots
check "its summary counts no tick gaps" grep -q "^ROBOT_STATE tick gaps: 0 " "$T/out-good/summary.txt"
# the plots: gnuplot runs plots.gp without an error and draws every picture (a quote in a title
# once left joints.png empty)
plots_drawn() {
  "$R" -i "$T/good.lcm" -o "$T/out-plots" >"$T/plots.out" 2>&1 || { cat "$T/plots.out"; return 1; }
  ! grep -qi "warning\|error\|failed" "$T/plots.out" || { cat "$T/plots.out"; return 1; }
  local p
  for p in learning_curve subgoals standup joints; do
    [ "$(head -c 4 "$T/out-plots/$p.png" | od -An -tx1 | tr -d ' \n')" = 89504e47 ] ||
      { echo "  $p.png is no PNG ($(stat -c %s "$T/out-plots/$p.png") bytes)"; return 1; }
  done
}
check "gnuplot draws all four plots, without a word on stderr" plots_drawn
finish
