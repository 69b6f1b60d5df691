#!/usr/bin/env bash
# A full disk under the run folder (a small tmpfs in a private mount namespace): checkpoints and the
# log fail with a clear error and a non-zero exit, and the last good checkpoints stay intact (they
# load, no temporary file is left). hrl-train (checkpoints alone, then with the log) and the
# lockstep stack (the disk filled up while it runs). Needs root (it is, inside scripts/netns-run.sh).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
if [ "${FAULT_DISK_NS:-0}" != 1 ]; then
  exec unshare -m --propagation private env FAULT_DISK_NS=1 "$0" "$@"
fi
BIN=$here/build/bin
seed=${SEED:-4}
work=$(mktemp -d)
trap 'umount "$work/disk" 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p "$work/disk"
pass=0
fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
fresh() { # fresh SIZE: an empty tmpfs of that size at $work/disk
  umount "$work/disk" 2>/dev/null || true
  mount -t tmpfs -o size="$1" tmpfs "$work/disk"
}
# the checkpoints in DIR load: a resume with a trial limit of 1 loads them and ends at once
loads() { "$BIN/hrl-train" -q -s "$seed" -o "$work/check-$RANDOM" --no-log --set run.max_trials=1 --resume "$1" >"$work/loads.out" 2>&1; }
no_tmp() { ! ls "$1" | grep -q '\.tmp\.'; }

# 1. hrl-train, no log: the checkpoints grow with the INGnet units until the disk is full (a
# checkpoint at every trial, so that good ones are there before the one that fails; by default
# hrl-train writes every 50 trials, and a disk full before the first leaves none)
fresh 192k
set +e
"$BIN/hrl-train" -q -s "$seed" -o "$work/disk/run" --no-log --set run.max_trials=400 --set run.checkpoint_every=1 >"$work/t1.out" 2>&1
rc=$?
set -e
msg=$(grep -m1 -i "space\|checkpoint" "$work/t1.out" || true)
echo "  hrl-train, checkpoints only, 192 kB: exit $rc after $(($(wc -l <"$work/disk/run/trials.csv") - 1)) trials: $msg"
[ $rc -ne 0 ] && grep -q "No space left on device" <<<"$msg" && ok "hrl-train: checkpoint on a full disk is a clear error and exit $rc" \
  || bad "hrl-train on a full disk: exit $rc, message '$msg'"
cp -r "$work/disk/run/checkpoints" "$work/ck1"
no_tmp "$work/disk/run/checkpoints" && ok "hrl-train: no temporary checkpoint file left" || bad "hrl-train: temporary files left: $(ls "$work/disk/run/checkpoints")"
loads "$work/ck1" && ok "hrl-train: the last good checkpoints load ($(stat -c %s "$work/ck1/learner.ckpt") + $(stat -c %s "$work/ck1/planner.ckpt") bytes)" \
  || bad "hrl-train: the checkpoints left do not load: $(tail -n 1 "$work/loads.out")"

# 2. hrl-train with its log: the log fills most of the disk; which write meets the full disk
# first, the log's or a checkpoint's, depends on the bytes (it changed when JOINT_COMMAND grew by
# its session field), so either must end the run with a clear error naming its file
fresh 256k
set +e
"$BIN/hrl-train" -q -s "$seed" -o "$work/disk/run" --set run.max_trials=400 >"$work/t2.out" 2>&1
rc=$?
set -e
msg=$(tr "\n" " " <"$work/t2.out")
echo "  hrl-train with log.lcm, 256 kB: exit $rc: $msg"
[ $rc -ne 0 ] && grep -Eq "(log\.lcm|learner\.ckpt|planner\.ckpt): write failed: No space left on device" <<<"$msg" && ok "hrl-train: log on a full disk ends the run with exit $rc and a clear error" \
  || bad "hrl-train with a log on a full disk: exit $rc, message '$msg'"
if [ -f "$work/disk/run/checkpoints/learner.ckpt" ]; then
  cp -r "$work/disk/run/checkpoints" "$work/ck2"
  loads "$work/ck2" && ok "hrl-train with log: the checkpoints left load" || bad "hrl-train with log: checkpoints do not load: $(tail -n 1 "$work/loads.out")"
fi

# 3. the stack: the disk fills up (a filler file) while it runs
fresh 16m
"$here/scripts/run-sim.sh" -s "$seed" -o "$work/disk/run" --set run.max_trials=400 --no-report --no-log \
  >"$work/t3.out" 2>&1 &
rs=$!
for _ in $(seq 600); do [ -f "$work/disk/run/trials.csv" ] && [ "$(wc -l <"$work/disk/run/trials.csv")" -ge 6 ] && break; sleep 0.05; done
dd if=/dev/zero of="$work/disk/filler" bs=64k 2>/dev/null || true # until ENOSPC
t0=$(date +%s.%N)
set +e
timeout 120 tail --pid=$rs -f /dev/null
wait $rs
rc=$?
set -e
el=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.2f", b-a}')
msg=$(grep -h -m1 "checkpoint" "$work/t3.out" "$work/disk/run/"{learner,planner}.log 2>/dev/null | head -n 1 || true)
echo "  the stack, disk filled after 5 trials: run-sim exit $rc ${el} s later: $(grep -m1 'died first' "$work/t3.out" | cut -c1-90)"
echo "  first checkpoint error: $msg"
[ $rc -ne 0 ] && grep -q "No space left on device" <<<"$msg" && ok "stack: a checkpoint on a full disk stops the run with a clear error" \
  || bad "stack on a full disk: exit $rc, message '$msg'"
rm -f "$work/disk/filler"
no_tmp "$work/disk/run/checkpoints" && ok "stack: no temporary checkpoint file left" || bad "stack: temporary files left: $(ls "$work/disk/run/checkpoints")"
cp -r "$work/disk/run/checkpoints" "$work/ck3"
loads "$work/ck3" && ok "stack: the last good checkpoints load" || bad "stack: checkpoints do not load: $(tail -n 1 "$work/loads.out")"
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
