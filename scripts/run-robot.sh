#!/usr/bin/env bash
# Starts the hardware stack on the robot's RT-Linux computer (hrl-can, hrl-servo clocked, hrl-learner,
# hrl-planner waiting for the operator, lcm-logger), each with its SCHED_FIFO priority and CPU from
# config, learning resumed from a simulated run's checkpoints (paper Section 4). It first checks
# what it needs and says exactly what is missing. If any process dies the others are stopped (the
# servo first: zero torque; then hrl-can: zero torque, motors out of motor mode) and it says which
# died and why; Ctrl-C stops everything the same way. Runs on the robot's (host) network.
#
# Usage: scripts/run-robot.sh --resume DIR [-i IFACE] [-c FILE] [--set SEC.KEY=VAL ...] [-o DIR]
#                             [--continue] [--dry-run]
#   --resume DIR  learner.ckpt and planner.ckpt to start from: a run folder or its checkpoints/;
#                 the hardware run keeps the learned state and counts its trials from zero
#   --continue    count on from the checkpoint's trials instead (an interrupted hardware run)
#   -i IFACE      CAN interface (default: [can] interface of the config, can0), or unix:PATH
#   -c FILE       the hardware config (default config/robot-hw.ini); [rt] <proc>_priority and
#                 <proc>_cpu (proc: can servo learner planner logger) are this script's keys
#   --set S.K=V   override a config value (the script's [rt] keys here, the rest for every process)
#   -o DIR        run folder (default runs/robot-YYYYmmdd-HHMMSS)
#   --dry-run     run the checks, print the commands it would run, exit 0
#   --env-file F  for the systemd units (deploy/, docs/operating.md section 8): run the checks,
#                 make the run folder and its stack.ini, write F (the session, URL, interface,
#                 run folder and checkpoint each node's unit starts with) and exit 0; start nothing
#   env BIN=dir where the programs are (default build/bin); LCM_URL overrides [lcm] url;
#   HRL_SESSION=N the session token (default: a new random one each start), given to hrl-servo
#   and hrl-can: the driver obeys no JOINT_COMMAND of another session (docs/security.md)
#   Then place the robot lying flat and start each trial with `hrl-ctl start` (docs/operating.md).
#   Installed (make install): `hrl-run-robot ARGS` is this script with the installed programs and
#   PREFIX/share/hrl/config/robot-hw.ini; its run folders then go to ./runs/ of the current folder.
set -euo pipefail
argv=("$0" "$@") # the command, for the run folder's record
prog=run-robot
here=$(cd "$(dirname "$0")/.." && pwd)
usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; }
# the source tree (its Makefile) or an installed tree (PREFIX/share/hrl, the programs in PREFIX/bin)
if [ -f "$here/Makefile" ]; then
  BIN=${BIN:-$here/build/bin}; runs=$here/runs
else
  BIN=${BIN:-$(cd "$here/../../bin" 2>/dev/null && pwd)}; runs=$PWD/runs
fi
cfg=$here/config/robot-hw.ini
env_file=""
iface=""
continue_run=0
sets=()
resume=""
out=""
dry=0
die() { echo "$prog: $*" >&2; exit 1; }
need_arg() { [ $# -ge 2 ] && [ -n "$2" ] || die "$1 needs a value (see -h)"; }
while [ $# -gt 0 ]; do
  case "$1" in
    -i) need_arg "$@"; iface=$2; shift 2 ;;
    -c) need_arg "$@"; cfg=$2; shift 2 ;;
    --set) need_arg "$@"; sets+=("$2"); shift 2 ;;
    --resume) need_arg "$@"; resume=$2; shift 2 ;;
    --continue) continue_run=1; shift ;;
    -o) need_arg "$@"; out=$2; shift 2 ;;
    --dry-run) dry=1; shift ;;
    --env-file) need_arg "$@"; env_file=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see -h)" ;;
  esac
done

# ---- config: read as inih does; this script's own [rt] <proc>_priority/_cpu keys
# shellcheck source=scripts/lib/stack-config.sh
. "$here/scripts/lib/stack-config.sh"
check_sets
draw_session

# ---- checks: every problem found is listed, one line each, before giving up
problems=()
problem() { problems+=("$*"); }

cfg_ok=0
if [ ! -f "$cfg" ] || [ ! -r "$cfg" ]; then
  problem "config $cfg is missing (-c FILE; the template is config/robot-hw.ini)"
else
  cfg=$(cd "$(dirname "$cfg")" && pwd)/$(basename "$cfg")
  cfg_lines=$(flatten "$cfg" 0)
  script_lines=$(own_file_keys "$cfg")
  cfg_ok=1
fi

nproc=$(nproc 2>/dev/null || echo 1)
declare -A prio cpu
for p in can servo learner planner logger; do
  prio[$p]=$(cfg_get rt "${p}_priority" 0)
  cpu[$p]=$(cfg_get rt "${p}_cpu" -1)
  lo=0; [ $p = can ] || [ $p = servo ] && lo=1
  [ $cfg_ok = 1 ] || continue # its keys are unknown, not wrong
  if ! [[ ${prio[$p]} =~ ^[0-9]+$ ]] || [ "${prio[$p]}" -lt $lo ] || [ "${prio[$p]}" -gt 89 ]; then
    problem "[rt] ${p}_priority = '${prio[$p]}': expected $lo..89"
  fi
  if ! [[ ${cpu[$p]} =~ ^-?[0-9]+$ ]] || [ "${cpu[$p]}" -lt -1 ]; then
    problem "[rt] ${p}_cpu = '${cpu[$p]}': expected a CPU number or -1 (any)"
  elif [ "${cpu[$p]}" -ge "$nproc" ]; then
    problem "[rt] ${p}_cpu = ${cpu[$p]}: this machine has CPUs 0..$((nproc - 1))"
  fi
done

for p in hrl-can hrl-servo hrl-learner hrl-planner; do
  [ -x "$BIN/$p" ] || problem "$BIN/$p is missing: run make (or set BIN=dir)"
done
for t in lcm-logger chrt taskset setsid ip; do
  command -v "$t" >/dev/null 2>&1 || problem "$t is not installed (scripts/install-deps.sh)"
done

if [ -z "$resume" ]; then
  problem "no checkpoint to resume from: --resume DIR (a simulated run's folder or its checkpoints/, e.g. runs/sim-a/checkpoints)"
else
  ckpt=$resume
  [ -f "$ckpt/checkpoints/learner.ckpt" ] && ckpt=$ckpt/checkpoints
  for f in learner.ckpt planner.ckpt; do
    [ -r "$ckpt/$f" ] || problem "--resume $resume: $ckpt/$f is missing"
  done
  [ -d "$ckpt" ] && ckpt=$(cd "$ckpt" && pwd)
  # With --continue the planner counts on from the checkpoint's trials and successes: a run that
  # already used its limits would stop at once. Its summary.ini, when there, tells.
  for sum in "$ckpt/summary.ini" "$ckpt/../summary.ini"; do
    [ $continue_run = 1 ] || break
    [ -r "$sum" ] || continue
    done_trials=$(sed -n 's/^trials = \([0-9]*\)$/\1/p' "$sum" | tail -n 1)
    done_succ=$(sed -n 's/^successes = \([0-9]*\)$/\1/p' "$sum" | tail -n 1)
    max_trials=$(cfg_get run max_trials 1000)
    want_succ=$(cfg_get run successes 10)
    if [ -n "$done_trials" ] && [ "$done_trials" -ge "$max_trials" ] 2>/dev/null; then
      problem "the checkpoint's run has $done_trials trials and the planner counts them against [run] max_trials = $max_trials: it would stop at once; --set run.max_trials=$((done_trials + max_trials)) for $max_trials more"
    fi
    if [ -n "$done_succ" ] && [ "$done_succ" -ge "$want_succ" ] 2>/dev/null; then
      problem "the checkpoint's run has $done_succ successes and the planner counts them against [run] successes = $want_succ: it would stop at once; --set run.successes=$((done_succ + want_succ)) for $want_succ more"
    fi
    break
  done
fi

if chrt -f 1 true 2>/dev/null; then :; else
  problem "no permission for real-time scheduling (chrt -f 1 true failed): run as root, or give the user rtprio (/etc/security/limits.conf: @realtime - rtprio 89) or CAP_SYS_NICE"
fi

[ -n "$iface" ] || iface=$(cfg_get can interface can0)
check_can() {
  local dev=$1 info
  if [ "${HRL_ROBOT_SKIP_CAN_CHECK:-0}" = 1 ]; then
    echo "# $prog: HRL_ROBOT_SKIP_CAN_CHECK=1: the CAN interface $dev is not checked (tests only)"
    return 0
  fi
  case "$dev" in
    unix:*) [ -S "${dev#unix:}" ] || problem "virtual robot socket ${dev#unix:} does not exist: start hrl-vrobot first"; return 0 ;;
  esac
  if ! info=$(ip -details link show "$dev" 2>&1); then
    local ns=""
    [ "${HRL_IN_NETNS:-0}" = 1 ] && ns=" (this is a private network namespace: run on the host network, not in netns-run.sh)"
    problem "CAN interface $dev does not exist: plug in the adapter / load its driver, or -i IFACE ('ip -br link' lists them)$ns"
    return 0
  fi
  if ! grep -q 'link/can' <<<"$info"; then
    problem "$dev is not a CAN interface ($(grep -o 'link/[a-z0-9]*' <<<"$info" | head -n 1)); -i names the CAN one"
    return 0
  fi
  local flags state bitrate
  flags=$(sed -n '1s/^[^<]*<\([^>]*\)>.*/\1/p' <<<"$info")
  state=$(sed -n 's/.*can state \([A-Z-]*\).*/\1/p' <<<"$info" | head -n 1)
  bitrate=$(sed -n 's/.*bitrate \([0-9]*\).*/\1/p' <<<"$info" | head -n 1)
  local setup="ip link set $dev down; ip link set $dev type can bitrate 1000000 restart-ms 100; ip link set $dev up"
  if ! [[ ,$flags, == *,UP,* ]]; then
    problem "CAN interface $dev is down: $setup"
  elif [ "$state" != ERROR-ACTIVE ]; then
    problem "CAN interface $dev is in state ${state:-unknown}, not ERROR-ACTIVE: check wiring, 120 ohm termination and motor power (ip -s -d link show $dev)"
  fi
  if [ "$bitrate" != 1000000 ]; then
    problem "CAN interface $dev has bitrate ${bitrate:-unset}, the motors need 1000000: $setup"
  fi
}
check_can "$iface"

if [ ${#problems[@]} -gt 0 ]; then
  for m in "${problems[@]}"; do echo "$prog: $m" >&2; done
  exit 1
fi

# ---- the commands
url=${LCM_URL:-$(cfg_get lcm url "udpm://239.255.76.67:7667?ttl=0")}
[ -z "$out" ] && out=$runs/robot-$(date +%Y%m%d-%H%M%S)
case "$out" in /*) ;; *) out=$PWD/$out ;; esac
stack_cfg=$out/stack.ini # the config without this script's keys, which the processes would refuse
fwd=()
for s in "${sets[@]}"; do
  k=${s%%=*}
  is_script_key "${k%%.*}" "${k#*.}" || fwd+=(--set "$s")
done
common=(-c "$stack_cfg" --lcm "$url" "${fwd[@]}")
sched() { # sched PROC: its prefix, into the array named by PROC: setsid [taskset -c N] [chrt -f N]
  local -n c=cmd_$1
  c=(setsid)
  [ "${cpu[$1]}" -ge 0 ] && c+=(taskset -c "${cpu[$1]}")
  [ "${prio[$1]}" -gt 0 ] && c+=(chrt -f "${prio[$1]}")
  return 0
}
sep='?'; case "$url" in *\?*) sep='&' ;; esac
order=(logger can servo learner planner) # started in this order
for p in "${order[@]}"; do sched "$p"; done
cmd_logger+=(lcm-logger -q -f "--lcm-url=${url}${sep}recv_buf_size=4194304" "$out/log.lcm")
# -v: every state and watchdog change, with a fault's cause, goes to can.log
cmd_can+=("$BIN/hrl-can" "${common[@]}" -i "$iface" --realtime --priority "${prio[can]}"
  --set can.session="$session" -v)
cmd_servo+=("$BIN/hrl-servo" "${common[@]}" --mode clocked --realtime --priority "${prio[servo]}"
  --cpu "${cpu[servo]}" --set servo.session="$session")
# a new run on the robot takes the simulated learned state with the hardware's learning parameters
learner_load=--transfer
[ $continue_run = 1 ] && learner_load=--resume
cmd_learner+=("$BIN/hrl-learner" "${common[@]}" -o "$out" "$learner_load" "$ckpt/learner.ckpt")
# --wait-for knows sim, servo and learner only: hrl-can's health is for the operator to read in
# `hrl-ctl status` (its CAN line) before the first start, which wait_operator waits for
# shellcheck disable=SC2054 # servo,learner is one argument
cmd_planner+=("$BIN/hrl-planner" "${common[@]}" -o "$out" --resume "$ckpt/planner.ckpt"
  --wait-for servo,learner --progress)
# a new run on the robot from the simulated learned state (Section 4), unless continuing one
[ $continue_run = 1 ] || cmd_planner+=(--new-run)
# shellcheck disable=SC2178 # c is a name reference to an array
show() { local -n c=cmd_$1; local q; printf -v q '%q ' "${c[@]}"; echo "${q% }"; }

if [ $dry = 1 ]; then
  echo "# $prog --dry-run: checks passed; LCM $url; CAN $iface; run folder $out"
  echo "# $stack_cfg will be $cfg without the [rt] *_priority/*_cpu keys, its includes made absolute"
  for p in "${order[@]}"; do show "$p"; done
  exit 0
fi

mkdir -p "$out"
write_stack_cfg "$cfg" "$stack_cfg"
for p in "${order[@]}"; do show "$p"; done >"$out/commands.txt"
record_run "$out" "${argv[@]}" # commit, command, and each process's configuration
for p in can servo learner planner; do
  declare -n rc_cmd=cmd_$p
  record_config "$out" "$p" "${rc_cmd[@]}"
done
unset -n rc_cmd
if [ -n "$env_file" ]; then
  # what the units of deploy/ start each node with (systemd's EnvironmentFile=: one KEY=VALUE a
  # line, none with a space: the paths come from the checks above)
  for v in "$out" "$url" "$iface" "$ckpt"; do [[ $v != *[[:space:]]* ]] || die "'$v' has a space: systemd units cannot take it"; done
  planner_args=""; [ $continue_run = 1 ] || planner_args=--new-run
  { echo "# written by $prog --env-file at $(date -u +%FT%TZ); read by the hrl-*.service units"
    echo "HRL_RUN_DIR=$out"
    echo "HRL_STACK_CFG=$stack_cfg"
    echo "HRL_LCM_URL=$url"
    echo "HRL_LOGGER_URL=${url}${sep}recv_buf_size=4194304"
    echo "HRL_CAN_IFACE=$iface"
    echo "HRL_SESSION=$session"
    echo "HRL_CKPT=$ckpt"
    echo "HRL_LEARNER_LOAD=$learner_load"
    echo "HRL_PLANNER_ARGS=$planner_args"
  } >"$env_file.tmp"
  mv "$env_file.tmp" "$env_file"
  echo "$prog: checks passed; $env_file written for the units; run folder $out" >&2
  exit 0
fi

declare -A pid
alive() { [ -n "${pid[$1]:-}" ] && kill -0 "${pid[$1]}" 2>/dev/null; }
stop_one() { # stop_one PROC SIGNAL SECONDS: signal it, wait for it to exit, kill it if it does not
  local p=$1 i
  alive "$p" || return 0
  kill -"$2" "${pid[$p]}" 2>/dev/null || true
  for ((i = 0; i < $3 * 10; i++)); do alive "$p" || return 0; sleep 0.1; done
  echo "$prog: hrl-$p did not exit within $3 s of SIG$2; killing it" >&2
  kill -KILL "${pid[$p]}" 2>/dev/null || true
}
stop_all() {
  # The servo first: its SIGTERM handler sends zero-torque commands. Then hrl-can, once the servo
  # is gone, so nothing commands torque after it: its SIGTERM zeroes the torque and takes the
  # motors out of motor mode. The learning side after, the logger last, to record all of it.
  stop_one servo TERM 2
  stop_one can TERM 2
  stop_one learner TERM 3
  stop_one planner TERM 3
  if alive logger; then sleep 0.3; stop_one logger INT 3; fi # what is still in flight reaches the log
  wait 2>/dev/null || true
}
why() { # why RC: how a process ended
  if [ "$1" -gt 128 ]; then echo "killed by SIG$(kill -l $(($1 - 128)) 2>/dev/null || echo $(($1 - 128)))"
  else echo "exit status $1"; fi
}
trap 'echo; echo "$prog: interrupted, stopping the stack (servo, hrl-can, learner, planner, logger)" >&2; stop_all; exit 130' INT TERM

start() { # start PROC: output into PROC.log, its own session so that a Ctrl-C reaches only us
  local p=$1
  # shellcheck disable=SC2178
  local -n c=cmd_$p
  if [ "$p" = planner ]; then
    # tee stays in our process group: it ignores the terminal's Ctrl-C, or the planner's next
    # progress line would meet a closed pipe before its turn to stop
    "${c[@]}" 2> >(trap '' INT; exec tee "$out/$p.log" >&2) &
  else
    "${c[@]}" >"$out/$p.log" 2>&1 &
  fi
  pid[$p]=$!
}
echo "$prog: run folder $out, LCM $url, CAN $iface, resuming from $ckpt" >&2
start logger
sleep 0.3
start can
start servo
start learner
start planner
echo "$prog: stack started; place the robot lying flat, then: $BIN/hrl-ctl --lcm '$url' start" >&2

# The first to end decides. The planner ending with 0 is the run's normal end (its trial limit or
# successes); the learner (and the servo) exit 0 on the TRIAL PHASE_DONE the planner sends just
# before it ends, so one of them ending 0 first is normal if the planner follows with 0.
set +e
wait -n -p ended "${pid[logger]}" "${pid[can]}" "${pid[servo]}" "${pid[learner]}" "${pid[planner]}"
rc=$?
set -e
first=""
for p in planner learner servo can logger; do [ "${pid[$p]}" = "${ended:-}" ] && first=$p; done
[ -n "$first" ] || for p in planner learner servo can logger; do alive $p || { first=$p; break; }; done
if [ "$rc" -eq 0 ] && [ -n "$first" ] && [ "$first" != planner ] && [ "$first" != can ] && [ "$first" != logger ]; then
  for _ in $(seq 50); do alive planner || break; sleep 0.1; done
  if ! alive planner; then set +e; wait "${pid[planner]}"; rc=$?; set -e; first=planner; fi
fi
status=0
if [ "$first" = planner ] && [ "$rc" -eq 0 ]; then
  echo "$prog: the run ended (hrl-planner exited 0); stopping the stack" >&2
else
  label=hrl-$first; [ "$first" = logger ] && label=lcm-logger
  echo "$prog: $label died first ($(why "$rc")): $(tail -n 2 "$out/$first.log" 2>/dev/null | tr '\n' ' ')" >&2
  echo "$prog: stopping the others: servo first (zero torque), then hrl-can (zero torque, motor mode off)" >&2
  status=1
fi
stop_all
if [ -x "$BIN/hrl-report" ] && [ -s "$out/log.lcm" ]; then
  "$BIN/hrl-report" -i "$out/log.lcm" -o "$out/report" --every 10 >"$out/report.log" 2>&1 \
    || echo "$prog: hrl-report failed (see $out/report.log)" >&2
fi
echo "Run folder: $out (log.lcm, checkpoints/, <process>.log, commands.txt, stack.ini)"
echo "Resume this run later with --resume $out/checkpoints"
exit $status
