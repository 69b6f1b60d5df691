#!/usr/bin/env bash
# hrl-sim over LCM: `hrl-sim --start` answers a test peer's commands in lockstep, rejects a NaN
# command, obeys a TRIAL start and exits 0 on TRIAL PHASE_DONE. Run inside scripts/netns-run.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
B=${B:-build}
[ "${HRL_IN_NETNS:-0}" = "1" ] || { echo "sim_smoke: run me through scripts/netns-run.sh" >&2; exit 1; }
make --no-print-directory -s "$B/bin/hrl-sim" "$B/tests/sim_probe" >/dev/null

out=$(mktemp -d)
trap 'kill $probe $sim 2>/dev/null || true; rm -rf "$out"' EXIT
"$B/tests/sim_probe" >"$out/probe.log" 2>&1 &
probe=$!
for _ in $(seq 50); do grep -q ready "$out/probe.log" && break; sleep 0.1; done
# the supine reading, whose lying start (90, 0, 0) rests on every link: sim_probe checks that state
"$B/bin/hrl-sim" --start --set robot.hip_sign=1 --set robot.foot_heel=0.03 --set robot.lying_deg=90,0,0 \
  >"$out/sim.log" 2>&1 &
sim=$!

prc=0; wait $probe || prc=$?
cat "$out/probe.log"
src=0
for _ in $(seq 50); do kill -0 $sim 2>/dev/null || break; sleep 0.1; done
if kill -0 $sim 2>/dev/null; then
  echo "sim_smoke: hrl-sim still running after PHASE_DONE" >&2; kill -TERM $sim; src=1
else
  wait $sim || src=$?
fi
[ -s "$out/sim.log" ] && sed 's/^/hrl-sim: /' "$out/sim.log"
[ $prc -eq 0 ] && [ $src -eq 0 ] && echo "sim_smoke: ok" && exit 0
echo "sim_smoke: FAILED (probe $prc, hrl-sim $src)" >&2
exit 1
