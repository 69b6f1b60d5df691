#!/usr/bin/env bash
# hrl-servo in lockstep inside the private network: servo_peer plays the plant and the learner for
# three trials. It checks each command answers its own tick with the torque the library computes,
# that 10th ticks wait for their ACTOR_OUTPUT, that stale outputs are ignored and that an ended
# trial's unanswered tick is dropped; PHASE_DONE ends the servo. Then the learner-timeout error.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
tmp=$(mktemp -d); sv=""; trap '[ -n "$sv" ] && kill $sv 2>/dev/null; rm -rf "$tmp"' EXIT
field() { sed -n "s/.* $1 \([-0-9.]*\).*/\1/p" "$2" | head -1; }
fail=0
check() { if eval "$1"; then echo "ok: $2"; else echo "FAIL: $2 ($1)"; fail=1; fi; }

# bad input: one clear line, status 2 for a usage error, 1 for a bad config
for args in "--priority 90:2" "--mode fast:2" "--set servo.nope=1:1" "extra:2"; do
  want=${args##*:}; args=${args%:*}
  if build/bin/hrl-servo $args >"$tmp/bad.out" 2>&1; then r=0; else r=$?; fi
  check "[ $r -eq $want ] && [ \$(wc -l <$tmp/bad.out) -eq 1 ]" "hrl-servo $args: one-line error, exit $want"
done
build/bin/hrl-servo -h | grep -q "Usage: hrl-servo" && echo "ok: -h prints usage"

trials=3; ticks=41
timeout 60 build/bin/hrl-servo --mode lockstep >"$tmp/servo.out" 2>"$tmp/servo.err" &
sv=$!
rc=0
build/tests/servo_peer --mode lockstep --trials $trials --ticks $ticks --min-status 1 >"$tmp/peer.out" || rc=$?
src=0; wait $sv || src=$?; sv=""
cat "$tmp/peer.out" "$tmp/servo.out"; sed 's/^/servo stderr: /' "$tmp/servo.err"
check "[ $rc -eq 0 ]" "servo_peer found every lockstep command right"
check "[ $src -eq 0 ]" "hrl-servo ended by itself on PHASE_DONE"
checked=$(field commands_checked "$tmp/peer.out")
cmds=$(field commands "$tmp/servo.out"); stale=$(field stale_outputs "$tmp/servo.out")
dropped=$(field dropped "$tmp/servo.out")
# per trial: ticks 0..39 answered (40 is left unanswered); stale outputs at ticks 10, 20, 30
check "[ ${checked:-0} -eq $(( trials * (ticks - 1) )) ]" "commands checked: ${checked:-none}"
check "[ ${cmds:-0} -eq $(( checked + 1 )) ]" "servo commands = checked + the start-up probe (${cmds:-none})"
check "[ ${stale:-0} -eq $(( trials * 3 )) ]" "stale ACTOR_OUTPUTs ignored and counted (${stale:-none})"
check "[ ${dropped:-0} -eq $(( trials - 1 )) ]" "pending tick of each ended trial dropped (${dropped:-none})"

# the learner never answers: an error after lockstep_timeout_s, with zero torque, not a hang
timeout 60 build/bin/hrl-servo --mode lockstep --set servo.lockstep_timeout_s=0.5 \
  >"$tmp/t.out" 2>"$tmp/t.err" &
sv=$!
rc=0; build/tests/servo_peer --mode timeout --min-status 0 >"$tmp/tp.out" || rc=$?
src=0; wait $sv || src=$?; sv=""
cat "$tmp/tp.out"; sed 's/^/servo stderr: /' "$tmp/t.err"
check "[ $rc -eq 0 ]" "zero-torque command seen after the timeout"
check "[ $src -eq 1 ]" "hrl-servo exits 1 on the learner timeout"
check "grep -q 'no ACTOR_OUTPUT for tick 0 of trial 1' $tmp/t.err" "the timeout names the tick and trial"
exit $fail
