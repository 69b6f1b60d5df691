#!/usr/bin/env bash
# The command-line conventions of every program (issue 22 items 3-4, issue 17 item 10): a usage
# error (a bad option, a bad value, a stray argument) exits 2 with one line on stderr that names the
# program without its path and the bad value and says "try 'PROG -h'"; seeds are strict decimal;
# --version gives "PROG VERSION (commit HASH)" with the commit built from; -h has an exit-status
# section; --print-config prints INI that the program reads back; an LCM URL with ttl > 1 is warned
# about; `hrl-ctl status --watch | head -1` ends; a run-sim.sh run folder records the commit, the
# command and every process's configuration, and its log each process's VERSION. Inside
# scripts/netns-run.sh.
source "$(dirname "$0")/tools_lib.sh"
PROGS=(hrl-servo hrl-can hrl-can-probe hrl-learner hrl-planner hrl-sim hrl-vrobot hrl-ctl
  hrl-report hrl-train hrl-view)
for p in "${PROGS[@]}"; do [ -x "$B/$p" ] || { echo "missing $B/$p: run make" >&2; exit 1; }; done
commit=$(sed -n 's/^#define HRL_COMMIT "\(.*\)"$/\1/p' build/gen/hrl_version.h)
version=$(cat VERSION)

# usage_error PROG WANT ARGS...: status 2, nothing on stdout, one line on stderr that starts with
# "PROG: " (no path), names WANT and ends "try 'PROG -h'"
usage_error() {
  local p=$1 want=$2; shift 2
  set +e; timeout -k 2 10 "$B/$p" "$@" >"$T/out" 2>"$T/err" </dev/null; local rc=$?; set -e
  local line; line=$(head -n 1 "$T/err")
  if [ $rc -eq 2 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ ! -s "$T/out" ] &&
    [[ $line == "$p: "* ]] && [[ $line == *"try '$p -h'" ]] && grep -qF -- "$want" "$T/err"; then
    return 0
  fi
  echo "  $p $*: rc=$rc, stderr $(wc -l <"$T/err") lines: $(head -c 300 "$T/err")"
  return 1
}

for p in "${PROGS[@]}"; do
  check "$p: an unknown long option" usage_error "$p" "'--no-such-option'" --no-such-option
  check "$p: an unknown short option" usage_error "$p" "'-Z'" -Z
  check "$p: a value to an option that takes none" usage_error "$p" "'--help'" --help=yes
  check "$p: --lcm without its value" usage_error "$p" "'--lcm'" --lcm
  set +e; out=$(timeout 10 "$B/$p" --version 2>"$T/verr"); rc=$?; set -e
  check "$p --version: '$out'" bash -c "[ $rc -eq 0 ] && [ '$out' = '$p $version (commit $commit)' ] && [ ! -s '$T/verr' ]"
  "$B/$p" -h >"$T/help" 2>&1 || true
  check "$p -h: an exit-status section with the usage error" \
    bash -c "grep -q '^Exit status' '$T/help' && grep -q '2 on a usage error' '$T/help'"
  check "$p -h lists --version and --print-config" \
    bash -c "grep -q -- '--version' '$T/help' && grep -q -- '--print-config' '$T/help'"
done
check "hrl-ctl: a stray second command" usage_error hrl-ctl "'stop'" start stop
check "hrl-ctl: an unknown command" usage_error hrl-ctl "'jump'" jump
check "hrl-sim: a stray argument" usage_error hrl-sim "'extra'" extra
check "hrl-train: a stray argument" usage_error hrl-train "'extra'" extra

# seeds: decimal digits only, no sign, no overflow (strtoull made -1 18446744073709551615, 0x10 16)
for p in hrl-learner hrl-planner hrl-train; do
  for s in -1 0x10 18446744073709551616 ' 5' 5x 010 ''; do
    check "$p -s '$s' is refused" usage_error "$p" "'$s'" -s "$s"
    check "$p --seed='$s' is refused" usage_error "$p" "'$s'" --seed="$s"
  done
done
for w in inf nan -1 0 1e999 x; do
  check "hrl-planner --wait-s $w is refused" usage_error hrl-planner "'$w'" --wait-s "$w"
done
check "hrl-servo --mode clokced names --mode" usage_error hrl-servo "--mode 'clokced'" --mode clokced
check "hrl-servo --mode clokced: not as --set" bash -c "! grep -q -- '--set' '$T/err'"
check "hrl-servo --priority 90" usage_error hrl-servo "--priority '90'" --priority 90
check "hrl-servo --cpu x" usage_error hrl-servo "--cpu 'x'" --cpu x
check "hrl-can --priority 0x10" usage_error hrl-can "--priority '0x10'" --priority 0x10
check "hrl-can-probe --wait-ms 5x" usage_error hrl-can-probe "'5x'" --wait-ms 5x
check "hrl-ctl --period x" usage_error hrl-ctl "'x'" --period x status
check "hrl-report --every 0" usage_error hrl-report "'0'" -i x --every 0
check "hrl-train --log-every 1.5" usage_error hrl-train "'1.5'" --log-every 1.5
check "hrl-view --size 10" usage_error hrl-view "'10'" --size 10

# --print-config: INI on stdout, exit 0, read back by the same program as its only config
base_cfg() { # the config a program cannot start without (the motors' ranges)
  case $1 in hrl-can | hrl-can-probe) echo config/can.ini ;; hrl-vrobot) echo config/vrobot.ini ;; esac
}
for p in "${PROGS[@]}"; do
  c=(); [ -n "$(base_cfg "$p")" ] && c=(-c "$(base_cfg "$p")")
  set +e; timeout 10 "$B/$p" "${c[@]}" --print-config >"$T/$p.ini" 2>"$T/$p.perr" </dev/null; rc=$?; set -e
  check "$p --print-config: exit 0, INI on stdout ($(grep -c '^\[' "$T/$p.ini") sections)" bash -c \
    "[ $rc -eq 0 ] && grep -q '^\[' '$T/$p.ini' && ! grep -qv '^\(\[[a-z0-9_]*\]\|[A-Za-z0-9_]* = .*\|\)$' '$T/$p.ini'" ||
    head -n 2 "$T/$p.perr"
  set +e; timeout 10 "$B/$p" -c "$T/$p.ini" --print-config >"$T/$p.2.ini" 2>"$T/$p.perr2" </dev/null; rc=$?; set -e
  check "$p: its printed config read back gives the same config" \
    bash -c "[ $rc -eq 0 ] && cmp -s '$T/$p.ini' '$T/$p.2.ini'" || head -n 3 "$T/$p.perr2"
done
"$B/hrl-servo" --mode clocked --set servo.k_deg=2.5 --print-config >"$T/servo-o.ini" || true
check "hrl-servo --print-config shows --mode and --set" \
  bash -c "grep -qx 'mode = clocked' '$T/servo-o.ini' && grep -qx 'k_deg = 2.5' '$T/servo-o.ini'"

# ttl above 1: one warning line naming the URL, from every process that talks LCM
url='udpm://239.255.76.67:7667?ttl=2'
for p in hrl-servo hrl-sim hrl-learner hrl-planner hrl-can hrl-vrobot hrl-ctl hrl-report hrl-view; do
  args=(--lcm "$url")
  [ -n "$(base_cfg "$p")" ] && args+=(-c "$(base_cfg "$p")")
  case $p in
  hrl-can) args+=(-i unix:/nonexistent) ;;
  hrl-ctl) args+=(--wait 0.2 status) ;;
  hrl-report) args+=(--live --idle-exit 0.3 -o "$T/live") ;;
  hrl-view) args+=(--screenshot "$T/v.png" --timeout 0.3) ;;
  hrl-vrobot) args+=(--auto-place -i "unix:$T/vr.sock") ;;
  esac
  set +e; timeout -s TERM -k 2 2 "$B/$p" "${args[@]}" >/dev/null 2>"$T/ttl.err" </dev/null; set -e
  check "$p warns of ttl=2 on one line naming the URL" \
    bash -c "[ \$(grep -c 'warning: .*$url.*ttl' '$T/ttl.err') -eq 1 ]" || head -n 3 "$T/ttl.err"
done
set +e; timeout -k 2 5 "$B/hrl-ctl" --lcm 'udpm://239.255.76.67:7667?ttl=1' --wait 0.2 status >/dev/null 2>"$T/ttl1.err"; set -e
check "ttl=1 gives no warning" bash -c "! grep -q warning '$T/ttl1.err'"

# hrl-ctl status --watch into a pipe that closes: it ends (SIGPIPE / EPIPE), not a hang
set +e
timeout -k 2 15 bash -c "'$B/hrl-ctl' status --watch --period 0.05 | head -n 1 >'$T/watch1'"; rc=$?
set -e
check "hrl-ctl status --watch | head -1 ends (rc $rc) with one line" \
  bash -c "[ $rc -ne 124 ] && [ $rc -ne 137 ] && [ \$(wc -l <'$T/watch1') -eq 1 ]"

# run folder provenance: a 1-trial run-sim.sh
set +e
timeout -k 5 300 scripts/run-sim.sh -o "$T/run" --set run.max_trials=1 --no-report >"$T/run.out" 2>&1; rc=$?
set -e
check "a 1-trial run-sim.sh ends (rc $rc)" [ $rc -eq 0 ] || tail -n 5 "$T/run.out"
check "the run folder names the commit" grep -qx "$commit" "$T/run/commit"
check "the run folder has the command" grep -qF -- "run-sim.sh -o $T/run --set run.max_trials=1 --no-report" "$T/run/command"
for p in sim servo learner planner; do
  check "the run folder has hrl-$p's configuration" bash -c "grep -q '^\[' '$T/run/config-$p.ini'"
done
check "hrl-servo's configuration has its session and mode" \
  bash -c "grep -q '^mode = lockstep' '$T/run/config-servo.ini' && grep -q '^session = [1-9]' '$T/run/config-servo.ini'"
set +e; "$B/hrl-train" -s 1 -o "$T/train" --set run.max_trials=1 -q >/dev/null 2>"$T/train.err"; rc=$?; set -e
check "hrl-train's run folder names the commit and the command (rc $rc)" \
  bash -c "grep -qx '$commit' '$T/train/commit' && grep -qxF -- '$B/hrl-train -s 1 -o $T/train --set run.max_trials=1 -q' '$T/train/command'"
check "the processes said their version at start" \
  bash -c "for p in sim servo learner planner; do grep -qx \"hrl-\$p $version (commit $commit)\" '$T/run/'\$p.log || exit 1; done"
# the log records them too: each process's version_t on VERSION as it started
"$B/hrl-report" -i "$T/run/log.lcm" -o "$T/rep" --no-plots >/dev/null 2>&1 || true
for p in sim servo learner planner; do
  check "the run's log has hrl-$p's VERSION with the commit" \
    grep -q ",\"hrl-$p\",\"$version\",\"$commit\"$" "$T/rep/VERSION.csv"
done
finish
