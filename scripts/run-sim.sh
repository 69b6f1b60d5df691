#!/usr/bin/env bash
# Starts the whole simulated stack in lockstep (hrl-sim, hrl-servo, hrl-learner, hrl-planner and
# lcm-logger), shows the progress until the run ends (10 stand-ups or the trial limit), and leaves a
# run folder: log.lcm, checkpoints/, trials.csv, summary.ini, plots. If any process dies, the others
# are stopped (the servo first sends zero torque) and the script says which died and how; lcm-logger
# is watched the same way (its death loses the record: the run is stopped, exit 1).
# Run it inside the private network: `scripts/netns-run.sh scripts/run-sim.sh` (make run does).
#
# Usage: scripts/run-sim.sh [-c FILE] [-s SEED] [-o DIR] [--set SEC.KEY=VAL ...] [--resume CKPT_DIR]
#                           [--force] [--no-log] [--no-report]
#   -c FILE     experiment config (default: none, the built-in defaults, as hrl-train without -c:
#               the paper's Section 3.1 with its printed parameters; make run passes
#               config/experiments/3.1-two-joint.ini)
#   -s SEED     random seed (default 1)
#   -o DIR      run folder (default runs/sim-YYYYmmdd-HHMMSS); one that already holds a run
#               (log.lcm, checkpoints/, trials.csv, summary.ini) is refused unless --force
#               (overwrite it) or --resume (continue: its log.lcm, trials.csv, summary.ini and
#               report/ are first moved into DIR/previous-N/)
#   --resume D  continue learning from the checkpoints folder D (the newest learner/planner pair)
#   While it runs, DIR/stack.pid holds this script's pid (inside the stack's private network):
#   `make spy JOIN=DIR` joins that network and no other.
#   Scheduling from the config: [rt] <proc>_priority (SCHED_FIFO 1..89, 0: none) and <proc>_cpu
#   (-1: any) for proc = sim servo learner planner logger; the processes get the config without
#   these keys. Defaults: no priority, the logger SCHED_FIFO 20 where allowed; on a machine of 2 or
#   more CPUs sim, servo, learner and planner all on the last CPU and the logger on CPU 0 (the
#   lockstep chain is one message at a time: on one CPU it runs 3x faster), -1 for any CPU.
#   env BIN=dir where the programs are (default build/bin); LCM_URL overrides the LCM URL (default:
#   the stack's own, udpm://239.255.A.B:PORT?ttl=0 derived from the session, so that two stacks in
#   one network never share a channel; printed, and recorded in the run folder's lcm_url: give it
#   to hrl-ctl and lcm-spy as LCM_DEFAULT_URL); HRL_SESSION=N the session token (default: a new
#   random one each start), given to hrl-servo and hrl-sim: the sim obeys no JOINT_COMMAND of
#   another session (docs/security.md);
#   HRL_VIEW=1 also opens hrl-view's window (make run VIEW=1): it only listens, its end is not the run's.
#   Ctrl-C (SIGINT, SIGTERM) stops the stack (the servo first) and still writes the report of what
#   ran: summary.ini, the plots, the run folder's summary; exit 130.
#   Installed (make install): `hrl-run-sim ARGS` is this script in its private network, with the
#   installed programs; its run folders then go to ./runs/ of the current folder.
set -euo pipefail
argv=("$0" "$@") # the command, for the run folder's record
here=$(cd "$(dirname "$0")/.." && pwd)
usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; }
need_arg() { [ $# -ge 2 ] && [ -n "$2" ] || { echo "run-sim: $1 needs a value (see -h)" >&2; exit 1; }; }
# the source tree (its Makefile) or an installed tree (PREFIX/share/hrl, the programs in PREFIX/bin)
if [ -f "$here/Makefile" ]; then
  installed=0; BIN=${BIN:-$here/build/bin}; runs=$here/runs
else
  installed=1; BIN=${BIN:-$(cd "$here/../../bin" 2>/dev/null && pwd)}; runs=$PWD/runs
fi
cfg=""
seed=1
out=""
sets=()
resume=""
log=1
report=1
force=0
while [ $# -gt 0 ]; do
  case "$1" in
    -c) need_arg "$@"; cfg=$2; shift 2 ;;
    -s) need_arg "$@"; seed=$2; shift 2 ;;
    -o) need_arg "$@"; out=$2; shift 2 ;;
    --set) need_arg "$@"; sets+=("$2"); shift 2 ;;
    --resume) need_arg "$@"; resume=$2; shift 2 ;;
    --no-log) log=0; shift ;;
    --no-report) report=0; shift ;;
    --force) force=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "run-sim: unknown argument '$1' (see -h)" >&2; exit 1 ;;
  esac
done
[ -z "$out" ] && out=$runs/sim-$(date +%Y%m%d-%H%M%S)
for p in hrl-sim hrl-servo hrl-learner hrl-planner; do
  [ -x "$BIN/$p" ] || { echo "run-sim: $BIN/$p is missing: run make first (or set BIN=dir)" >&2; exit 1; }
done
if [ "${HRL_IN_NETNS:-0}" != 1 ] && [ "${HRL_NETNS:-private}" != host ]; then
  echo "run-sim: not inside the private network; use scripts/netns-run.sh $0 (installed: hrl-run-sim; or HRL_NETNS=host)" >&2
  exit 1
fi
[ $force = 1 ] && [ -n "$resume" ] && { echo "run-sim: --force and --resume exclude each other" >&2; exit 1; }
held=""
for f in log.lcm checkpoints trials.csv summary.ini; do [ -e "$out/$f" ] && held="$held $f"; done
if [ -n "$held" ] && [ $force = 0 ]; then
  if [ -z "$resume" ]; then
    echo "run-sim: $out already holds a run ($held ): another -o, --resume to continue it, or --force to overwrite it" >&2
    exit 1
  fi
  n=1; while [ -e "$out/previous-$n" ]; do n=$((n + 1)); done
  mkdir "$out/previous-$n"
  for f in log.lcm trials.csv summary.ini report; do [ -e "$out/$f" ] && mv "$out/$f" "$out/previous-$n/"; done
fi
mkdir -p "$out"
out=$(cd "$out" && pwd)
: >"$out/commands.txt"

die() { echo "run-sim: $*" >&2; exit 1; }
# shellcheck source=scripts/lib/stack-config.sh
. "$here/scripts/lib/stack-config.sh"
check_sets
draw_session
if [ -n "${LCM_URL:-}" ]; then url=$LCM_URL; else stack_url "$session" 0; fi
cfg_lines=""
script_lines=""
if [ -n "$cfg" ]; then
  [ -r "$cfg" ] || die "config $cfg is missing"
  cfg=$(cd "$(dirname "$cfg")" && pwd)/$(basename "$cfg")
  cfg_lines=$(flatten "$cfg" 0)
  script_lines=$(own_file_keys "$cfg")
fi
# The servo's torque limit must not exceed the sim's: the sim refuses a command beyond its own and
# the lockstep would stop for good (issue 17). Both default to 24 N m (control/servo.c, sim/sim.c).
tau_servo=$(cfg_get servo tau_limit 24)
tau_sim=$(cfg_get sim tau_limit 24)
awk -v a="$tau_servo" -v b="$tau_sim" 'BEGIN { exit !(a + 0 <= b + 0) }' \
  || die "[servo] tau_limit = $tau_servo N m is above [sim] tau_limit = $tau_sim N m: the sim would refuse the servo's strongest commands; make the servo's at most the sim's"
declare -A prio cpu
nproc=$(nproc 2>/dev/null || echo 1)
# The lockstep chain (sim -> servo -> learner -> planner) hands one message at a time along: on one
# CPU each hop is a switch between runnable threads instead of waking an idle CPU (issue 19: 15x
# real time instead of 4.5x); the logger, which takes every message, gets the other CPU.
chain_cpu=-1 logger_cpu=-1
[ "$nproc" -ge 2 ] && chain_cpu=$((nproc - 1)) logger_cpu=0
for p in sim servo learner planner logger; do
  d=0; [ $p = logger ] && chrt -f 20 true 2>/dev/null && d=20
  prio[$p]=$(cfg_get rt "${p}_priority" $d)
  dc=$chain_cpu; [ $p = logger ] && dc=$logger_cpu
  cpu[$p]=$(cfg_get rt "${p}_cpu" "$dc")
  [[ ${prio[$p]} =~ ^[0-9]+$ ]] && [ "${prio[$p]}" -le 89 ] || die "[rt] ${p}_priority = '${prio[$p]}': expected 0..89"
  [[ ${cpu[$p]} =~ ^-?[0-9]+$ ]] && [ "${cpu[$p]}" -ge -1 ] && [ "${cpu[$p]}" -lt "$nproc" ] \
    || die "[rt] ${p}_cpu = '${cpu[$p]}': expected -1 (any) or a CPU in 0..$((nproc - 1))"
  if [ "${prio[$p]}" -gt 0 ] && ! chrt -f "${prio[$p]}" true 2>/dev/null; then
    die "[rt] ${p}_priority = ${prio[$p]}: no permission for SCHED_FIFO here (run as root or give rtprio)"
  fi
done
sched() { # sched PROC: [taskset -c N] [chrt -f N], the prefix of that process's command
  local r=()
  [ "${cpu[$1]}" -ge 0 ] && r+=(taskset -c "${cpu[$1]}")
  [ "${prio[$1]}" -gt 0 ] && r+=(chrt -f "${prio[$1]}")
  [ ${#r[@]} -eq 0 ] || printf '%s\n' "${r[@]}"
}
mapfile -t pre_sim < <(sched sim)
mapfile -t pre_servo < <(sched servo)
mapfile -t pre_learner < <(sched learner)
mapfile -t pre_planner < <(sched planner)
mapfile -t pre_logger < <(sched logger)
fwd=()
for s in "${sets[@]}"; do
  k=${s%%=*}
  is_script_key "${k%%.*}" "${k#*.}" || fwd+=(--set "$s")
done
common=(--lcm "$url")
if [ -n "$cfg" ]; then
  write_stack_cfg "$cfg" "$out/stack.ini"
  common+=(-c "$out/stack.ini")
fi
common+=("${fwd[@]}")
learner_resume=()
planner_resume=()
if [ -n "$resume" ]; then
  # the folder: each process takes the newest checkpoint of the newest pair saved at one trial
  learner_resume=(--resume "$resume")
  planner_resume=(--resume "$resume")
fi

declare -A pid name
stop_logger() {
  [ -n "${pid[logger]:-}" ] || return 0
  sleep 0.3 # what is still in flight reaches the log
  kill -INT "${pid[logger]}" 2>/dev/null || true
  for _ in $(seq 30); do kill -0 "${pid[logger]}" 2>/dev/null || break; sleep 0.1; done
}
stop_all() {
  # the servo first: its SIGTERM handler sends zero-torque commands before it exits
  for p in servo sim learner planner view; do
    [ -n "${pid[$p]:-}" ] && kill -TERM "${pid[$p]}" 2>/dev/null || true
  done
  stop_logger
  for p in servo sim learner planner logger; do
    [ -n "${pid[$p]:-}" ] && kill -TERM "${pid[$p]}" 2>/dev/null || true
  done
  sleep 0.2
  for p in servo sim learner planner logger view; do
    [ -n "${pid[$p]:-}" ] && kill -KILL "${pid[$p]}" 2>/dev/null || true
  done
  wait 2>/dev/null || true
}
# Ctrl-C: the stack stopped as at the end, and the report of what ran written all the same
trap 'trap "" INT TERM; echo; echo "run-sim: interrupted, stopping the stack; the report of what ran follows" >&2
      stop_all; finish_run 130' INT TERM
# finish_run STATUS: the wall time into summary.ini, the plots, what the run folder holds; exit
finish_run() {
  rm -f "$out/stack.pid"
  local t1 wall=""
  t1=$(date +%s.%N)
  [ -n "${t0:-}" ] && wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}')
  [ -n "$wall" ] && { echo "stack_wall_s = $wall" >>"$out/summary.ini"; } 2>/dev/null || true
  if [ $report = 1 ] && [ $log = 1 ] && [ -x "$BIN/hrl-report" ] && [ -s "$out/log.lcm" ]; then
    "$BIN/hrl-report" -i "$out/log.lcm" -o "$out/report" --every 10 >"$out/report.log" 2>&1 \
      || echo "run-sim: hrl-report failed (see $out/report.log)" >&2
  fi
  echo
  echo "Run folder: $out   (wall time ${wall:-?} s)"
  [ -f "$out/summary.ini" ] && sed -n 's/^\(trials\|successes\|trials_to_10th_success\|simulated_s\|subgoals_per_success\) = /  \1: /p' "$out/summary.ini"
  [ -d "$out/report" ] && echo "  plots: $out/report/*.png"
  if [ $log = 1 ]; then
    if [ $installed = 1 ]; then
      printf '%s\n  %s\n%s\n' "Replay the log into lcm-spy (in a private network of its own, never into a running stack):" \
        "hrl-spy --replay $out/log.lcm --loop" "or read it offline:  hrl-report -i $out/log.lcm -o $out/report"
    else
      printf '%s\n  %s\n%s\n' "Replay the log into lcm-spy (in a private network of its own, never into a running stack):" \
        "make spy LOG=$out/log.lcm" "or read it offline:  build/bin/hrl-report -i $out/log.lcm -o $out/report"
    fi
  fi
  exit "$1"
}
# who runs this stack, for `make spy JOIN=DIR` (tools/spy.sh): this script's pid, in its network
echo $$ >"$out/stack.pid"

start() { # start NAME CMD... : output to $out/NAME.log, the command line to commands.txt
  local n=$1; shift
  printf '%s: %s\n' "$n" "$*" >>"$out/commands.txt"
  case $n in sim | servo | learner) record_config "$out" "$n" "$@" ;; esac
  "$@" >"$out/$n.log" 2>&1 &
  pid[$n]=$!
  name[${pid[$n]}]=$n
  echo "$n ${pid[$n]}" >>"$out/pids"
}

printf '%s\n' "$url" >"$out/lcm_url"
record_run "$out" "${argv[@]}" # commit, command; each process's configuration as it starts
echo "run-sim: LCM URL $url (this stack's own; for hrl-ctl or lcm-spy: LCM_DEFAULT_URL=\$(cat $out/lcm_url))" >&2
: >"$out/pids"
t0=$(date +%s.%N)
if [ $log = 1 ]; then
  # lcm-logger drops what does not fit its short queue: it must not wait for the CPU behind the
  # stack, so it runs SCHED_FIFO where allowed (the default), with a larger socket buffer
  sep='?'; case "$url" in *\?*) sep='&' ;; esac
  start logger "${pre_logger[@]}" lcm-logger -q -f --lcm-url="${url}${sep}recv_buf_size=4194304" "$out/log.lcm"
  sleep 0.3
  kill -0 "${pid[logger]}" 2>/dev/null || die "lcm-logger did not start: $(tail -n 2 "$out/logger.log" | tr '\n' ' ')"
fi
if [ "${HRL_VIEW:-0}" = 1 ]; then
  start view "$BIN/hrl-view" "${common[@]}"
  echo "run-sim: hrl-view beside the run (its messages: $out/view.log)" >&2
fi
start sim "${pre_sim[@]}" "$BIN/hrl-sim" "${common[@]}" --set sim.session="$session"
start servo "${pre_servo[@]}" "$BIN/hrl-servo" "${common[@]}" --mode lockstep --set servo.session="$session"
start learner "${pre_learner[@]}" "$BIN/hrl-learner" "${common[@]}" --lockstep -s "$seed" -o "$out" "${learner_resume[@]}"
# the planner waits until it hears the other three, then starts the first trial
record_config "$out" planner "${pre_planner[@]}" "$BIN/hrl-planner" "${common[@]}" -s "$seed" -o "$out" --progress "${planner_resume[@]}"
printf 'planner: %s\n' "${pre_planner[*]} $BIN/hrl-planner ${common[*]} -s $seed -o $out --progress ${planner_resume[*]}" >>"$out/commands.txt"
"${pre_planner[@]}" "$BIN/hrl-planner" "${common[@]}" -s "$seed" -o "$out" --progress "${planner_resume[@]}" \
  2> >(tee "$out/planner.log" >&2) &
pid[planner]=$!
name[${pid[planner]}]=planner
echo "planner ${pid[planner]}" >>"$out/pids"
watched=("${pid[planner]}" "${pid[sim]}" "${pid[servo]}" "${pid[learner]}")
[ $log = 1 ] && watched+=("${pid[logger]}")

# Wait for the first process to end. The planner ending with 0 is the run's normal end: the others
# follow it (they exit on TRIAL PHASE_DONE). Anything else ending first is a failure.
status=0
set +e
wait -n "${watched[@]}"
rc=$?
set -e
# The others exit on TRIAL PHASE_DONE, which the planner publishes before it writes its summary and
# ends: one of them ending with 0 first is the normal end too, if the planner follows with 0.
if [ $rc -eq 0 ] && kill -0 "${pid[planner]}" 2>/dev/null; then
  for _ in $(seq 50); do kill -0 "${pid[planner]}" 2>/dev/null || break; sleep 0.1; done
  if ! kill -0 "${pid[planner]}" 2>/dev/null; then set +e; wait "${pid[planner]}"; rc=$?; set -e; fi
fi
first=""
# lcm-logger first: its death is a failure whatever else happened (the record is incomplete)
procs=(planner sim servo learner)
[ $log = 1 ] && procs=(logger "${procs[@]}")
for p in "${procs[@]}"; do
  if ! kill -0 "${pid[$p]}" 2>/dev/null; then first=$p; break; fi
done
if [ "$first" = planner ] && [ $rc -eq 0 ]; then
  for p in sim servo learner; do
    for _ in $(seq 50); do kill -0 "${pid[$p]}" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "${pid[$p]}" 2>/dev/null; then
      echo "run-sim: hrl-$p did not exit after the run ended; stopping it" >&2
      kill -TERM "${pid[$p]}" 2>/dev/null || true
    else
      wait "${pid[$p]}" 2>/dev/null || { echo "run-sim: hrl-$p ended with an error: $(tail -n 1 "$out/$p.log")" >&2; status=1; }
    fi
  done
elif [ "$first" = logger ]; then
  lrc=$rc; [ $lrc -gt 128 ] && lrc="signal $((lrc - 128))"
  echo "run-sim: lcm-logger died ($lrc): the log ends there, the run is stopped: $(tail -n 2 "$out/logger.log" 2>/dev/null | tr '\n' ' ')" >&2
  status=1
else
  echo "run-sim: hrl-$first died first (exit $rc): $(tail -n 2 "$out/$first.log" 2>/dev/null | tr '\n' ' ')" >&2
  status=1
fi
if [ $log = 1 ] && [ "$first" != logger ] && ! kill -0 "${pid[logger]}" 2>/dev/null; then
  echo "run-sim: lcm-logger died before the stack stopped: the log is incomplete" >&2
  status=1
fi
stop_all
finish_run $status
