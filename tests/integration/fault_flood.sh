#!/usr/bin/env bash
# A flood of *valid* messages the stack must refuse, against the running lockstep stack
# (fault_garbage --kinds 128, 2000 a second): OPERATOR STARTs, each with a new seq (not a repeat)
# while a trial runs, which hrl-planner refuses ("start refused ..."), and TRIAL STARTs of the next
# trial with a NaN state, which hrl-sim ignores ("... non-finite state: ignored"). Each of those
# lines must stay bounded as lcm_safe's are: at most 6 per started minute of the run in each log
# (5 per 60 s and one "K more ... not shown" line), and the last count is said at exit (the limiter
# flushed). The forged TRIAL STARTs also start the next trial in hrl-learner and hrl-servo (the
# residue of docs/reliability.md section 10), so the run may stop early: it must stop (no hang) and
# nothing may crash. Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
gs=${GARBAGE_S:-6}
rate=${RATE:-2000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$here/tests/integration/fault_lib.sh"
fault_run 4 --garbage "$gs" --rate "$rate" --kinds 128
fail=0
[ $rc -eq 124 ] && { echo "FAIL: the stack hung (timeout)"; tail -n 5 "$work/stack.out"; fail=1; }
[ $wrc -ne 0 ] && { echo "FAIL: the watcher failed (exit $wrc)"; head -n 5 "$work/watch.err"; fail=1; }
[ "$(get valid)" -gt 100 ] || { echo "FAIL: too few valid messages sent"; fail=1; }
for p in sim servo learner planner; do
  grep -qi "sanitizer\|segmentation\|core dumped" "$work/run/$p.log" 2>/dev/null && { echo "FAIL: hrl-$p crashed"; fail=1; }
done
bound=$((6 * (elapsed / 60 + 1)))
for pk in "planner:start refused|refused starts not shown" "sim:non-finite state"; do
  p=${pk%%:*}; re=${pk#*:}
  k=$(grep -ciE "$re" "$work/run/$p.log" 2>/dev/null || true)
  echo "hrl-$p.log: ${k:-0} lines about refused valid messages (bound $bound for ${elapsed} s), $(wc -l <"$work/run/$p.log" 2>/dev/null || echo 0) lines in all"
  [ "${k:-0}" -ge 1 ] || { echo "FAIL: hrl-$p refused none (the flood did not reach it)"; fail=1; }
  [ "${k:-0}" -le "$bound" ] || { echo "FAIL: hrl-$p's log grows with the valid messages it refuses: $k lines"; grep -m 2 -iE "$re" "$work/run/$p.log"; fail=1; }
  grep -qiE "more .*not shown" "$work/run/$p.log" 2>/dev/null ||
    { echo "FAIL: hrl-$p did not say at exit how many lines it did not show"; fail=1; }
done
[ $fail -eq 0 ] || for p in sim planner; do echo "--- hrl-$p.log (last 4 lines)"; tail -n 4 "$work/run/$p.log" 2>/dev/null; done
[ $fail -eq 0 ] && echo "1 passed, 0 failed" || echo "0 passed, 1 failed"
exit $fail
