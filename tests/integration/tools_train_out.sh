#!/usr/bin/env bash
# hrl-train -o DIR on a folder that already holds a run (log.lcm, checkpoints/, trials.csv or
# summary.ini) is refused with one line and exit 1, and nothing in it changes; --force overwrites;
# --resume continues there and keeps the earlier record in DIR/previous-N/. An empty folder (as
# scripts/paper.sh makes) is fine. No LCM: hrl-train runs in one process.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${BIN:-$here/build/bin}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0 fail=0
ok() { echo "ok - $1"; pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }
train() { "$BIN/hrl-train" -q -s 1 --set run.max_trials=2 "$@"; }
sums() { (cd "$1" && find . -type f | sort | xargs sha256sum); }

mkdir "$work/empty"
train -o "$work/empty" >/dev/null 2>&1 && ok "an empty folder is used" || bad "an empty folder was refused"
train -o "$work/run" >/dev/null 2>&1 || bad "first run failed"
sums "$work/run" >"$work/before"
set +e; msg=$(train -o "$work/run" 2>&1); rc=$?; set -e
[ $rc -eq 1 ] && [ "$(wc -l <<<"$msg")" -eq 1 ] && grep -q -- "--force" <<<"$msg" &&
  ok "a second run into it is refused: one line, exit 1 ($msg)" || bad "second run: rc $rc: $msg"
sums "$work/run" >"$work/after"
cmp -s "$work/before" "$work/after" && ok "nothing in the run folder changed" || bad "the run folder changed: $(diff "$work/before" "$work/after" | head -n 4 | tr '\n' ' ')"
cp "$work/run/log.lcm" "$work/first.lcm"
train -o "$work/run" --resume "$work/run/checkpoints" --set run.max_trials=4 >/dev/null 2>&1 && ok "--resume continues in it" || bad "--resume was refused"
cmp -s "$work/first.lcm" "$work/run/previous-1/log.lcm" && ok "--resume kept the earlier log in previous-1/" || bad "the earlier log is lost: $(ls "$work/run")"
grep -q "^trials = 4" "$work/run/summary.ini" && ok "the resumed run counts on (4 trials)" || bad "resumed summary: $(grep trials "$work/run/summary.ini")"
train -o "$work/run" --force >/dev/null 2>&1 && ok "--force overwrites" || bad "--force was refused"
echo "tools_train_out.sh: $pass passed, $fail failed"
[ $fail -eq 0 ]
