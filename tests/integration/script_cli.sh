#!/usr/bin/env bash
# The scripts' command lines (issue 22 item 4). For each start script: -h prints its whole header
# comment, to its last line, and no code; every option -h shows with a value (OPT VALUE) given
# without one is refused in one line, exit 1 (never a bash 'unbound variable'); every option
# install-deps.sh -h documents is accepted. make help: no make syntax, a line for every .PHONY
# target of the Makefile and the module.mk files. Ctrl-C on run-sim.sh: exit 130 and the report of
# what ran (summary.ini, plots, the run folder's summary). Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
cd "$here"
T=$(mktemp -d /tmp/hrl-script-cli.XXXXXX)
RS=""
trap '[ -n "$RS" ] && kill "$RS" 2>/dev/null; rm -rf "$T"' EXIT
pass=0 fail=0
ok() { echo "ok - $1"; pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }
header() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$1"; }

for s in scripts/run-sim.sh scripts/run-robot.sh scripts/install-deps.sh scripts/netns-run.sh tools/spy.sh; do
  out=$("$s" -h 2>&1) || { bad "$s -h: exit $?"; continue; }
  if [ "$out" = "$(header "$s")" ] && ! grep -Eq '^(set -|[a-z_]+\(\) *\{|if |for )' <<<"$out"; then
    ok "$s -h: its whole header ($(wc -l <<<"$out") lines), no code"
  else
    bad "$s -h differs from its header: $(diff <(echo "$out") <(header "$s") | head -n 4 | tr '\n' ' ')"
  fi
done

# options with a value, as -h shows them ("-c FILE", "--set SEC.KEY=VAL"), given without one
for s in scripts/run-sim.sh scripts/run-robot.sh; do
  opts=$(header "$s" | grep -oE '(^|[[ ])-{1,2}[a-z][a-z-]* [A-Z][A-Z.=_]*' | sed 's/^[[ ]//' | awk '{ print $1 }' | sort -u)
  n=0
  for o in $opts; do
    n=$((n + 1))
    set +e; msg=$(env HRL_ROBOT_SKIP_CAN_CHECK=1 "$s" "$o" 2>&1); rc=$?; set -e
    if [ $rc -eq 1 ] && [ "$(wc -l <<<"$msg")" -eq 1 ] && grep -q -- "$o" <<<"$msg" && ! grep -q "unbound" <<<"$msg"; then :
    else bad "$s $o without its value: exit $rc: $msg"; n=-99; fi
  done
  [ $n -ge 5 ] && ok "$s: each of its $n value options without a value: one line, exit 1 ($(echo $opts))" ||
    bad "$s: value options found in -h: '$opts'"
done

# install-deps.sh: every option its -h documents is accepted (with --check: nothing installed)
opts=$(scripts/install-deps.sh -h | grep -oE -- '--[a-z-]+' | sort -u)
refused=""
for o in $opts; do
  set +e; scripts/install-deps.sh --check "$o" >"$T/deps.out" 2>&1; rc=$?; set -e
  [ $rc -le 1 ] || refused="$refused $o (exit $rc: $(cat "$T/deps.out"))"
done
[ -n "$opts" ] && [ -z "$refused" ] && ok "install-deps.sh accepts each option -h documents: $(echo $opts)" ||
  bad "install-deps.sh refuses what -h documents:$refused"
set +e; scripts/install-deps.sh --with-nothing >/dev/null 2>&1; rc=$?; set -e
[ $rc -eq 2 ] && ok "install-deps.sh refuses an unknown option (exit 2)" || bad "install-deps.sh --with-nothing: exit $rc"

# make help
h=$(env -u MAKEFLAGS -u MAKELEVEL make --no-print-directory help 2>&1)
grep -Eq ':=|\$\(|^\.|^#' <<<"$h" && bad "make help prints make syntax: $(grep -E ':=|\$\(|^\.|^#' <<<"$h" | head -n 2)" ||
  ok "make help prints no make syntax"
phony=$(cat Makefile ./*/module.mk ./*/*/module.mk | awk '/^\.PHONY:/ { on = 1; sub(/^\.PHONY:/, "") } on { l = $0; on = (l ~ /\\$/); gsub(/\\/, "", l); print l }' | tr ' ' '\n' | grep . | sort -u)
missing=""
for t in $phony; do grep -Eq "(^|[ ,])make $t([ ,]|$)" <<<"$h" || missing="$missing $t"; done
[ -z "$missing" ] && ok "make help has a line for each of the $(wc -w <<<"$phony") .PHONY targets" ||
  bad "make help omits:$missing"

# Ctrl-C on run-sim.sh: the stack stops and the report of what ran is written
# a background job of a script has SIGINT ignored: give it back, as a terminal's Ctrl-C finds it
env --default-signal=INT scripts/run-sim.sh -c config/experiments/3.1-two-joint.ini -s 1 -o "$T/int" --set run.max_trials=1000 >"$T/int.out" 2>&1 &
RS=$!
for _ in $(seq 600); do
  [ -f "$T/int/trials.csv" ] && [ "$(wc -l <"$T/int/trials.csv")" -ge 4 ] && break
  kill -0 $RS 2>/dev/null || break
  sleep 0.1
done
kill -INT $RS
set +e; wait $RS; rc=$?; set -e
RS=""
ran=$(($(cat "$T/int/trials.csv" 2>/dev/null | wc -l) - 1))
[ $rc -eq 130 ] && ok "run-sim.sh interrupted: exit 130" || bad "run-sim.sh interrupted: exit $rc"
grep -q "^trials = " "$T/int/summary.ini" 2>/dev/null && grep -q "^stack_wall_s = " "$T/int/summary.ini" &&
  ok "summary.ini written ($(sed -n 's/^trials = //p' "$T/int/summary.ini") trials, trials.csv $ran)" ||
  bad "summary.ini after Ctrl-C: $(cat "$T/int/summary.ini" 2>&1 | head -n 3 | tr '\n' ' ')"
ls "$T/int"/report/*.png >/dev/null 2>&1 && ok "the plots of what ran (report/)" ||
  bad "no report after Ctrl-C: $(ls "$T/int" | tr '\n' ' ')"
grep -q "^Run folder: $T/int" "$T/int.out" && grep -q "make spy LOG=" "$T/int.out" &&
  ok "the run folder's summary printed" || bad "output after Ctrl-C: $(tail -n 4 "$T/int.out" | tr '\n' ' ')"
[ ! -e "$T/int/stack.pid" ] && ok "stack.pid removed" || bad "stack.pid left behind"
# paper.sh --quick goes through phase 2 (the transfer, from 3.1 runs that did not succeed in their
# few trials), and the report of such a smoke run draws its plots without a gnuplot warning
scripts/paper.sh --quick -o "$T/pq" --only 3.1-two-joint,4-transfer --trials 3 -j 2 --bin build/bin/hrl-train \
  >"$T/pq.out" 2>&1 || bad "paper.sh --quick: $(tail -n 2 "$T/pq.out" | tr '\n' ' ')"
if [ -f "$T/pq/4-transfer/s1/summary.ini" ] && [ -f "$T/pq/4-transfer/s2/summary.ini" ] &&
   [ ! -e "$T/pq/4-transfer/SKIPPED" ] && [ -f "$T/pq/4-transfer/s1/SOURCE" ]; then
  ok "paper.sh --quick: phase 2 ran the transfer for seeds 1 and 2"
else bad "paper.sh --quick phase 2: $(grep phase "$T/pq.out" | tr '\n' ' ')"; fi
scripts/paper-report.sh -i "$T/pq" -o "$T/pq/results.md" --title smoke >"$T/pr.out" 2>&1 || bad "paper-report.sh: $(tail -n 2 "$T/pr.out")"
grep -qi "warning" "$T/pr.out" && bad "paper-report.sh warns: $(grep -i warning "$T/pr.out" | head -n 2 | tr '\n' ' ')" ||
  ok "paper-report.sh on the smoke run: no warning"
echo "$(basename "$0"): $pass passed, $fail failed"
[ $fail -eq 0 ]
