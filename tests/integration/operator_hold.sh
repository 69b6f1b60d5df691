#!/usr/bin/env bash
# The operator's e-stop and stop held longer than the servo's 10 s watchdog (issue 17): the checks of
# operator_resume.sh with each held 12 s (estop after the third trial, then clear and start; stop
# after the seventh, then resume), 9 trials. Between trials the stack waits for the operator as long
# as it takes: the run must go on to its trial limit and end normally. (Before: the servo's lockstep
# timeout fired on the aborted trial's last learner tick, which nobody answers, and the run died
# after 10 s.) Runs inside the private network (scripts/netns-run.sh).
set -euo pipefail
HOLD_S=${HOLD_S:-12} TRIALS=${TRIALS:-9} exec "$(dirname "$0")/operator_resume.sh"
