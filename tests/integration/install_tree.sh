#!/usr/bin/env bash
# make install: an installed stack runs with no source tree. `make install PREFIX=$T/prefix`, then,
# in a mount namespace where the source tree is hidden under an empty folder, from another folder:
# hrl-run-sim runs a short simulated stack (its trials, log, checkpoints and report in ./runs/),
# hrl-run-robot --dry-run resumes from it with the installed config (a copy of robot-hw.ini in
# another folder finds its include), hrl-spy and hrl-netns-run answer. The systemd units and the
# networkd file are installed with the prefix in their paths and pass `systemd-analyze verify`,
# with the scheduling each node gets equal to config/robot-hw.ini's [rt] keys. DESTDIR stages the
# same tree with PREFIX in its paths. Inside scripts/netns-run.sh; under a minute.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
T=$(mktemp -d /tmp/hrl-install-test.XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { echo "ok - $1"; pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }
finish() { echo "$(basename "$0"): $pass passed, $fail failed"; [ $fail -eq 0 ]; }
mk() { env -u MAKEFLAGS -u MAKELEVEL -u MFLAGS make -C "$here" --no-print-directory "$@"; }

P=$T/prefix
if mk install PREFIX="$P" >"$T/install.out" 2>&1; then ok "make install PREFIX=$P"; else
  bad "make install failed: $(tail -n 3 "$T/install.out")"; finish; exit 1
fi
for f in bin/hrl-run-sim bin/hrl-run-robot bin/hrl-spy bin/hrl-netns-run bin/hrl-sim bin/hrl-can \
         bin/hrl-servo bin/hrl-learner bin/hrl-planner bin/hrl-ctl bin/hrl-report bin/hrl-train \
         share/hrl/config/robot-hw.ini share/hrl/config/experiments/3.1-two-joint.ini share/java/hrl_types.jar; do
  [ -e "$P/$f" ] || missing="${missing:-} $f"
done
[ -z "${missing:-}" ] && ok "launchers, programs, config and jar installed" || bad "not installed:$missing"
# nothing installed (but the programs' debug info) names the source tree
if grep -rIl -- "$here" "$P" >"$T/named" 2>/dev/null; then bad "installed files name the source tree: $(tr '\n' ' ' <"$T/named")"
else ok "no installed text file names the source tree"; fi

# The rest runs where the source tree does not exist: an empty folder mounted over it
cat >"$T/inner.sh" <<'EOF'
set -euo pipefail
here=$1 P=$2 T=$3
mount -t tmpfs none "$here"
[ -z "$(ls -A "$here")" ] || { echo "not ok - the source tree is still visible"; exit 1; }
echo "ok - the source tree is hidden"
mkdir -p "$T/elsewhere" && cd "$T/elsewhere"
export PATH=$P/bin:/usr/sbin:/usr/bin:/sbin:/bin
# a short simulated stack from the installed config, the run folder under ./runs (the default)
if hrl-run-sim -c "$P/share/hrl/config/experiments/3.1-two-joint.ini" -s 1 --set run.max_trials=3 \
    >"$T/sim.out" 2>&1; then echo "ok - hrl-run-sim ran from $PWD"; else
  echo "not ok - hrl-run-sim failed: $(tail -n 4 "$T/sim.out" | tr '\n' ' ')"; fi
run=$(ls -d runs/sim-* 2>/dev/null | head -n 1)
if [ -n "$run" ] && [ "$(sed -n 's/^trials = //p' "$run/summary.ini")" = 3 ] &&
   [ "$(tail -n +2 "$run/trials.csv" | wc -l)" = 3 ] && [ -s "$run/log.lcm" ] &&
   [ -f "$run/checkpoints/learner.ckpt" ] && [ -f "$run/checkpoints/planner.ckpt" ]; then
  echo "ok - 3 trials ran: summary, trials.csv, log and checkpoints in ./$run"
else echo "not ok - the run folder: '$run': $(ls "$run" 2>&1 | tr '\n' ' ')"; fi
grep -q "^sim: $P/bin/hrl-sim " "$run/commands.txt" && ! grep -q "$here" "$run/commands.txt" &&
  echo "ok - the installed programs ran" || echo "not ok - commands: $(head -n 3 "$run/commands.txt")"
ls "$run"/report/*.png >/dev/null 2>&1 && echo "ok - hrl-report's plots written" ||
  echo "not ok - no plots: $(tail -n 2 "$run/report.log" 2>&1)"
grep -q "hrl-spy --replay" "$T/sim.out" && ! grep -q "make spy\|build/bin" "$T/sim.out" &&
  echo "ok - the end message names the installed commands" || echo "not ok - end message: $(tail -n 4 "$T/sim.out")"
# the robot's start script, from the installed config and a copy of robot-hw.ini elsewhere
cp "$P/share/hrl/config/robot-hw.ini" "$T/elsewhere/my-robot.ini"
if HRL_ROBOT_SKIP_CAN_CHECK=1 hrl-run-robot --resume "$run" --dry-run >"$T/robot.out" 2>&1 &&
   HRL_ROBOT_SKIP_CAN_CHECK=1 hrl-run-robot --resume "$run" -c my-robot.ini --dry-run >>"$T/robot.out" 2>&1; then
  echo "ok - hrl-run-robot --dry-run with the installed config and with a copy of it"
else echo "not ok - hrl-run-robot --dry-run: $(grep -v '^#' "$T/robot.out" | tail -n 3 | tr '\n' ' ')"; fi
grep -q "$P/bin/hrl-can " "$T/robot.out" && echo "ok - hrl-run-robot runs the installed hrl-can" ||
  echo "not ok - hrl-run-robot commands: $(grep hrl-can "$T/robot.out")"
# what the systemd units start the nodes from: hrl-run-robot --env-file
if HRL_ROBOT_SKIP_CAN_CHECK=1 hrl-run-robot --resume "$run" -o "$T/robot-run" --env-file "$T/stack.env" >"$T/env.out" 2>&1 &&
   [ -s "$T/robot-run/stack.ini" ] && [ ! -e "$T/robot-run/log.lcm" ]; then
  echo "ok - hrl-run-robot --env-file: the run folder and stack.ini, nothing started"
else echo "not ok - hrl-run-robot --env-file: $(tail -n 2 "$T/env.out" | tr '\n' ' ')"; fi
# the copy's include, read by a program itself, with the installed config folder in HRL_CONFIG_PATH
# and without (the program's PREFIX/share/hrl/config): it gets past the config to the CAN socket
for how in "HRL_CONFIG_PATH=$P/share/hrl/config" "HRL_NONE=1"; do
  env -u HRL_CONFIG_PATH $how timeout 5 hrl-can -c my-robot.ini -i hrl-none >"$T/can.out" 2>&1 || true
  grep -q "include\|config" "$T/can.out" && echo "not ok - hrl-can on the copy ($how): $(cat "$T/can.out")" ||
    echo "ok - hrl-can reads the copy and its include, $how (then: $(head -c 60 "$T/can.out"))"
done
hrl-spy --print-network >"$T/spy.out" 2>&1 && grep -q "network" "$T/spy.out" && echo "ok - hrl-spy answers" ||
  echo "not ok - hrl-spy: $(cat "$T/spy.out")"
hrl-netns-run true && echo "ok - hrl-netns-run runs a command" || echo "not ok - hrl-netns-run"
for l in hrl-run-sim hrl-run-robot hrl-spy hrl-netns-run; do
  "$l" -h >"$T/h.out" 2>&1 && grep -qi "usage" "$T/h.out" || echo "not ok - $l -h: $(head -n 2 "$T/h.out")"
done
echo "ok - each launcher's -h"
EOF
unshare -m --propagation private bash "$T/inner.sh" "$here" "$P" "$T" >"$T/inner.out" 2>&1 || true
while read -r l; do
  case "$l" in "ok - "*) ok "${l#ok - }" ;; "not ok - "*) bad "${l#not ok - }" ;; *) echo "  $l" ;; esac
done <"$T/inner.out"
grep -q "ok - the source tree is hidden" "$T/inner.out" || bad "could not hide the source tree"

# systemd: the units and the networkd file, installed with the prefix in them, verified
U=$P/lib/systemd/system
units=("$U"/hrl-*.service "$U"/hrl-robot.target)
[ -f "$P/lib/systemd/network/80-hrl-can0.network" ] && [ ${#units[@]} -ge 6 ] &&
  ok "units installed: $(cd "$U" && ls | tr '\n' ' ')" || bad "units: ${units[*]}"
if out=$(cd "$U" && SYSTEMD_LOG_LEVEL=notice systemd-analyze verify --man=no "${units[@]##*/}" 2>&1) && [ -z "$out" ]; then
  ok "systemd-analyze verify: no complaint"; else bad "systemd-analyze verify: $out"; fi
key() { sed -n "s/^$2=//p" "$U/$1" | tail -n 1; }
rtkey() { sed -n "s/^$1 *= *\([-0-9]*\).*/\1/p" "$here/config/robot-hw.ini" | tail -n 1; }
for n in can servo learner planner logger; do
  f=hrl-$n.service
  [ "$(key $f CPUSchedulingPolicy)" = fifo ] && [ "$(key $f CPUSchedulingPriority)" = "$(rtkey ${n}_priority)" ] &&
    [ "$(key $f CPUAffinity)" = "$(rtkey ${n}_cpu)" ] && [ "$(key $f LimitMEMLOCK)" = infinity ] &&
    ok "$f: SCHED_FIFO $(rtkey ${n}_priority) on CPU $(rtkey ${n}_cpu) as robot-hw.ini, memory locking allowed" ||
    bad "$f: policy $(key $f CPUSchedulingPolicy) priority $(key $f CPUSchedulingPriority) CPU $(key $f CPUAffinity) memlock $(key $f LimitMEMLOCK)"
  exe=$P/bin/hrl-$n; [ $n = logger ] && exe=$(command -v lcm-logger)
  grep -q "^ExecStart=$exe " "$U/$f" || bad "$f: ExecStart is not $exe: $(key $f ExecStart)"
done
# every variable a unit's command line uses is set: by --env-file (hrl-run-robot, above), by the
# setup unit's Environment= or robot.env's template
unset_vars=""
for v in $(grep -h "^ExecStart=" "$U"/*.service | grep -oE '\$\{?HRL_[A-Z_]+' | tr -d '${' | sort -u); do
  grep -q "^$v=" "$T/stack.env" "$P/share/hrl/deploy/robot.env.example" 2>/dev/null ||
    grep -q "^Environment=$v=" "$U/hrl-robot-setup.service" || unset_vars="$unset_vars $v"
done
[ -f "$T/stack.env" ] && [ -z "$unset_vars" ] && ok "each HRL_ variable of the units' commands is set by --env-file, Environment= or robot.env" ||
  bad "variables the units use but nothing sets:$unset_vars"
# a restarted hrl-can must start disarmed: never --armed, and the configs keep armed = false
[ -f "$U/hrl-can.service" ] && ! grep -h "^ExecStart" "$U"/*.service | grep -q -- "--armed" && ! grep -rq "^armed *= *true" "$P/share/hrl/config/can.ini" "$P/share/hrl/config/robot-hw.ini" &&
  ok "no unit arms hrl-can: a restarted driver waits for CLEAR" || bad "a unit or the config arms hrl-can"
# stop order: systemd stops in the reverse of the start order that After= gives: from the five
# units' After= edges, the start order, reversed, must be run-robot.sh's stop order
order="" left="logger can servo learner planner"
for _ in 1 2 3 4 5; do
  for n in $left; do
    ready=1
    for d in $(sed -n 's/^After=//p' "$U/hrl-$n.service" | tr ' ' '\n' | sed -n 's/^hrl-\(logger\|can\|servo\|learner\|planner\)\.service$/\1/p'); do
      [[ " $order " == *" $d "* ]] || ready=0
    done
    if [ $ready = 1 ]; then order="$order $n"; left=$(tr ' ' '\n' <<<"$left" | grep -vx "$n" | tr '\n' ' '); break; fi
  done
done
stop=$(tr ' ' '\n' <<<"$order" | grep . | tac | tr '\n' ' ')
[ "$stop" = "servo can learner planner logger " ] && ok "stop order from After=: $stop(run-robot.sh's)" ||
  bad "stop order from After=: '$stop', start order '$order', unplaced '$left'"

# DESTDIR stages the same tree with PREFIX in its paths
if mk install DESTDIR="$T/stage" PREFIX=/opt/hrl >"$T/stage.out" 2>&1 && [ -x "$T/stage/opt/hrl/bin/hrl-run-sim" ] &&
   grep -q "^ExecStart=/opt/hrl/bin/hrl-can " "$T/stage/opt/hrl/lib/systemd/system/hrl-can.service" &&
   ! grep -rq "$T/stage" "$T/stage/opt/hrl/lib/systemd"; then ok "DESTDIR staging: PREFIX in the units"
else bad "DESTDIR staging: $(tail -n 2 "$T/stage.out")"; fi
finish
