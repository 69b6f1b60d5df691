#!/usr/bin/env bash
# make paper's machinery in small: 2 experiments x 1 seed x 5 trials through scripts/paper.sh and
# scripts/paper-report.sh into a temporary folder. Checks the runs, the resume rules (done runs
# skipped, a killed .part run redone), the transfer plumbing and that the report's tables say what
# the trials.csv files say. Not a result: the numbers are 5 trials.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
bad() { echo "FAIL: $*"; fail=1; }
P="$here/scripts/paper.sh"
R="$here/scripts/paper-report.sh"
runs="$work/runs"
opts=(-o "$runs" -j 2 --seeds 1 --trials 5 --only 3.1-two-joint,3.2-d30)

"$P" "${opts[@]}" >"$work/p1.out" 2>&1 || { bad "paper.sh failed"; cat "$work/p1.out"; exit 1; }
for e in 3.1-two-joint 3.2-d30; do
    d="$runs/$e/s1"
    [ -f "$d/summary.ini" ] || bad "$e: no summary.ini"
    n=$(($(wc -l <"$d/trials.csv") - 1))
    [ "$n" = 5 ] || bad "$e: $n trials, want 5"
    [ -f "$d/log.lcm" ] || bad "$e: seed 1 should be logged"
done
grep -q '^variant = one_joint' "$runs/3.2-d30/s1/summary.ini" || bad "3.2-d30 did not run the one-joint variant"
grep -q '^theta1_step = 30' "$runs/3.2-d30/s1/config.ini" || bad "3.2-d30 did not use dtheta1 = 30"
[ ! -d "$runs/3.3-plain" ] || bad "--only ran an experiment it did not list"
# phase 2 with no successful 3.1 run: skipped, and said so
grep -q 'nothing to transfer' "$runs/4-transfer/SKIPPED" 2>/dev/null && bad "4-transfer not in --only but SKIPPED written" || true

# resumable: done runs are skipped (trials.csv untouched), a killed run (.part) is redone
sum1=$(md5sum "$runs/3.1-two-joint/s1/trials.csv")
mkdir -p "$runs/3.2-d30/s2.part" && echo junk >"$runs/3.2-d30/s2.part/trials.csv"
"$P" "${opts[@]}" --seeds 2 >"$work/p2.out" 2>&1 || { bad "paper.sh (resumed) failed"; cat "$work/p2.out"; }
grep -q 'skip 3.1-two-joint seed 1' "$work/p2.out" || bad "a done run was not skipped"
[ "$(md5sum "$runs/3.1-two-joint/s1/trials.csv")" = "$sum1" ] || bad "a done run was rewritten"
[ -f "$runs/3.2-d30/s2/summary.ini" ] && [ ! -d "$runs/3.2-d30/s2.part" ] || bad "the killed run was not redone"
[ -f "$runs/3.2-d30/s2/log.lcm" ] && bad "seed 2 wrote a log (--log-seeds 1)" || true

# the transfer plumbing, on a copy whose summary is edited to claim 10 successes (only to reach
# the code path; the copy is thrown away and is never reported)
tr="$work/tr"
mkdir -p "$tr/3.1-two-joint" && cp -r "$runs/3.1-two-joint/s1" "$tr/3.1-two-joint/s1"
sed -i 's/^trials_to_10th_success =.*/trials_to_10th_success = 5/' "$tr/3.1-two-joint/s1/summary.ini"
[ "$("$P" -o "$tr" --seeds 1 --list --phase 2)" = "4-transfer 1" ] || bad "--list --phase 2 does not list the transfer"
"$P" -o "$tr" --seeds 1 --trials 3 --only 4-transfer >"$work/p3.out" 2>&1 || { bad "transfer run failed"; cat "$work/p3.out"; }
t="$tr/4-transfer/s1"
# hrl-train --resume --new-run counts from trial 1; a plain --resume continues at the source's 6
first=6
"$here/build/bin/hrl-train" -h | grep -q -- '--new-run' && first=1
[ "$(head -n 2 "$t/trials.csv" | tail -n 1 | cut -d, -f1)" = "$first" ] || bad "the transfer's first trial is not $first"
cmp -s "$t/trials.csv" "$runs/3.1-two-joint/s1/trials.csv" && bad "the transfer repeated the source run" || true
[ "$(($(wc -l <"$t/trials.csv") - 1))" = 3 ] || bad "the transfer did not run 3 trials"
# and with no successful source: skipped, said so
"$P" -o "$runs" --seeds 1 --only 4-transfer >"$work/p4.out" 2>&1 || bad "paper.sh with nothing to transfer failed"
grep -q 'nothing to transfer' "$runs/4-transfer/SKIPPED" || bad "no SKIPPED note for the transfer"

# bad input: one line, exit 1
"$P" -o "$runs" --only 9.9-none >"$work/bad.out" 2>&1 && bad "an unknown experiment was accepted" || true
[ "$(wc -l <"$work/bad.out")" = 1 ] || bad "the error is not one line: $(cat "$work/bad.out")"
"$P" --jobs 0 >/dev/null 2>&1 && bad "-j 0 was accepted" || true

# the report
"$R" -i "$runs" -o "$work/doc/results.md" >"$work/r.out" 2>&1 || { bad "paper-report.sh failed"; cat "$work/r.out"; exit 1; }
md="$work/doc/results.md"
for h in "## 3.1 two-joint robot" "## 3.2 one-joint robot, dtheta1 = 30 deg" "## The paper's findings, tested" "## Wall time"; do
    grep -qF "$h" "$md" || bad "report lacks '$h'"
done
grep -q '^| runs reaching 10 successes | 7/10 | 0/2 |' "$md" || bad "3.1 table: paper 7/10 beside ours 0/2 not found"
grep -q '^| runs reaching 10 successes | 10/10 | 0/2 |' "$md" || bad "3.2-d30 table: paper 10/10 beside ours 0/2 not found"
grep -q '4-transfer.*UNDECIDED\|Skipped:' "$md" || bad "the skipped transfer is not reported"
grep -q 'Rsub matters.*UNDECIDED (no finished runs)' "$md" || bad "Rsub check should be UNDECIDED without 3.4 runs"
# each per-run row says what its trials.csv says
for e in 3.1-two-joint 3.2-d30; do
    f="$runs/$e/s1/trials.csv"
    want="| 1 | $(($(wc -l <"$f") - 1)) | $(grep -c ',success,' "$f" || true) |"
    grep -qF "$want" "$md" || bad "$e: row '$want' not in the report"
done
for p in 3.1-two-joint.png 3.2-d30.png fig8-subgoals.png 3.1-two-joint-s1-standup.png 3.1-two-joint-s1-joints.png; do
    [ -s "$work/doc/results/$p" ] || bad "plot $p missing"
    head -c 8 "$work/doc/results/$p" | od -An -c | grep -q 'P   N   G' || bad "$p is not a PNG"
done
grep -q '](results/3.2-d30.png)' "$md" || bad "the report does not link its plots relatively"

[ "$fail" = 0 ] && echo "paper_quick: OK" || exit 1
