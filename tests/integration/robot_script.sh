#!/usr/bin/env bash
# scripts/run-robot.sh without a robot (this machine has no CAN): -h, its checks and their one-line
# errors, --dry-run's commands with each process's priority and CPU from config, the config copy the
# real programs accept, and the supervision with stand-in programs: one dies, the others are
# stopped servo first, then hrl-can, and the dead one is named; Ctrl-C stops all in the same order.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${HRL_IN_NETNS:-0}" != 1 ] && [ "${HRL_NETNS:-private}" != host ]; then
  exec scripts/netns-run.sh "$0" "$@"
fi
S=${S:-scripts/run-robot.sh}
B=${B:-build/bin}
T=$(mktemp -d /tmp/hrl-robot-test.XXXXXX)
PASSED=0
FAILED=0
SPID=""
cleanup() {
  [ -n "$SPID" ] && kill -KILL "$SPID" 2>/dev/null || true
  pkill -KILL -P $$ 2>/dev/null || true
  if [ "${KEEP_TMP:-0}" = 1 ]; then echo "kept $T"; else rm -rf "$T"; fi
}
trap cleanup EXIT
ok() { PASSED=$((PASSED + 1)); echo "ok - $*"; }
fail() { FAILED=$((FAILED + 1)); echo "FAIL - $*"; }
check() { local what=$1; shift; if "$@"; then ok "$what"; else fail "$what"; fi; }

# A checkpoint folder to resume from (the script checks the files exist; the stand-ins ignore them)
mkdir -p "$T/sim/checkpoints"
echo stand-in >"$T/sim/checkpoints/learner.ckpt"
echo stand-in >"$T/sim/checkpoints/planner.ckpt"

# Stand-ins for chrt and taskset that record how they were called and run the rest, so the test
# sees the priorities and CPUs actually used whatever this machine permits; FAKE_CHRT_FAIL=1 is a
# machine without real-time permission. ip is the real one unless FAKE_IP names a file to print.
mkdir -p "$T/path"
cat >"$T/path/chrt" <<'EOF'
#!/bin/bash
[ "${FAKE_CHRT_FAIL:-0}" = 1 ] && { echo "chrt: failed to set pid 0's policy: Operation not permitted" >&2; exit 1; }
[ "$1" = -f ] || exit 2
[ -n "${RECORD:-}" ] && echo "chrt $1 $2 ${3##*/}" >>"$RECORD"
shift 2; exec "$@"
EOF
cat >"$T/path/taskset" <<'EOF'
#!/bin/bash
[ "$1" = -c ] || exit 2
p=$3; [ "$p" = chrt ] && p=$6
[ -n "${RECORD:-}" ] && echo "taskset $1 $2 ${p##*/}" >>"$RECORD"
shift 2; exec "$@"
EOF
REAL_IP=$(command -v ip)
cat >"$T/path/ip" <<EOF
#!/bin/bash
if [ -n "\${FAKE_IP:-}" ]; then cat "\$FAKE_IP"; exit 0; fi
exec $REAL_IP "\$@"
EOF
# the programs: each logs its arguments and the signal that stops it; $T/dies names the one that
# exits 1 after a second. Perl, not bash: a background job of a script starts with SIGINT ignored,
# which a bash trap cannot undo (the real programs install their own handlers, as perl does here).
export FAKE_DIR=$T
cat >"$T/fake.pl" <<'EOF'
#!/usr/bin/perl
use File::Basename;
my $n = basename($0);
my $t = $ENV{FAKE_DIR};
sub note { open(my $f, ">>", $_[0]) or die "$_[0]: $!"; print $f "$_[1]\n"; close $f; }
# the run folder's record asks each program its version and configuration
if (@ARGV && $ARGV[-1] eq "--version") { print "$n 0 (commit stand-in)\n"; exit 0; }
if (@ARGV && $ARGV[-1] eq "--print-config") { print "[stand_in]\n"; exit 0; }
note("$t/args", "$n @ARGV");
$SIG{TERM} = sub { note("$t/order", "$n TERM"); exit 0; };
$SIG{INT} = sub { note("$t/order", "$n INT"); exit 0; };
my $dies = "";
if (open(my $d, "<", "$t/dies")) { $dies = <$d> // ""; chomp $dies; }
if ($dies eq $n) { sleep 1; print STDERR "$n: motor 2 reply timeout (stand-in failure)\n"; exit 1; }
if ($dies eq "$n:0") { sleep 1; print STDERR "$n: run over\n"; exit 0; }
sleep 1 for 1 .. 30;
exit 3;
EOF
mkdir -p "$T/bin" "$T/partial"
for p in hrl-can hrl-servo hrl-learner hrl-planner; do cp "$T/fake.pl" "$T/bin/$p"; done
for p in hrl-servo hrl-learner hrl-planner; do cp "$T/fake.pl" "$T/partial/$p"; done
cp "$T/fake.pl" "$T/path/lcm-logger"
chmod +x "$T/bin/"* "$T/partial/"* "$T/path/"*
FPATH="$T/path:$PATH"

one_line_error() { # one_line_error TEXT CMD...: status 1 and one line on stderr holding TEXT
  local want=$1; shift
  set +e; "$@" >"$T/out" 2>"$T/err"; local rc=$?; set -e
  [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && grep -qF -- "$want" "$T/err" ||
    { echo "  rc=$rc: $(cat "$T/err")"; return 1; }
}
run() { env PATH="$FPATH" BIN="$T/bin" "$@"; }

check "-h prints the usage and exits 0" bash -c "'$S' -h | grep -q 'Usage: scripts/run-robot.sh'"
check "an unknown option: one-line error" one_line_error "unknown argument '--jump'" run "$S" --jump
check "a missing CAN interface: one-line error, status 1" one_line_error \
  "CAN interface hrlcan9 does not exist" run "$S" -i hrlcan9 --resume "$T/sim" --dry-run
check "no --resume: one-line error naming the checkpoint" one_line_error \
  "no checkpoint to resume from" run env HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" --dry-run
mkdir -p "$T/half"
cp "$T/sim/checkpoints/learner.ckpt" "$T/half/"
check "a folder without planner.ckpt: named" one_line_error "$T/half/planner.ckpt is missing" \
  run env HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" --resume "$T/half" --dry-run
check "no real-time permission: says so" one_line_error "no permission for real-time scheduling" \
  run env FAKE_CHRT_FAIL=1 HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" --resume "$T/sim" --dry-run
check "a missing binary: named" one_line_error "$T/partial/hrl-can is missing" \
  env PATH="$FPATH" BIN="$T/partial" HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" --resume "$T/sim" --dry-run
mkdir -p "$T/done/checkpoints"
cp "$T/sim/checkpoints/"*.ckpt "$T/done/checkpoints/"
printf '[summary]\ntrials = 300\nsuccesses = 4\n' >"$T/done/summary.ini"
check "--continue from a checkpoint past [run] max_trials (the planner would stop at once): said, with the fix" \
  one_line_error "has 300 trials and the planner counts them against [run] max_trials = 200: it would stop at once; --set run.max_trials=500" \
  run env HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" --resume "$T/done" --continue --dry-run
check "a missing config: named" one_line_error "config $T/no.ini is missing" \
  run env HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" -c "$T/no.ini" --resume "$T/sim" --dry-run
check "a CPU this machine lacks: named" one_line_error "[rt] servo_cpu = 64: this machine has CPUs" \
  run env HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" --resume "$T/sim" --set rt.servo_cpu=64 --dry-run

# what ip -details says of a CAN interface, read by the check
can_ip() { # can_ip FLAGS STATE BITRATE
  printf '5: can0: <%s> mtu 16 qdisc pfifo_fast state UP mode DEFAULT group default qlen 1000\n    link/can  promiscuity 0 allmulti 0 minmtu 0 maxmtu 0\n    can state %s (berr-counter tx 0 rx 0) restart-ms 100\n\t  bitrate %s sample-point 0.875\n' "$1" "$2" "$3" >"$T/ip.txt"
}
can_ip NOARP,ECHO ERROR-ACTIVE 1000000
check "a CAN interface down: says how to bring it up" one_line_error "CAN interface can0 is down: ip link set can0 down" \
  run env FAKE_IP="$T/ip.txt" "$S" -i can0 --resume "$T/sim" --dry-run
can_ip NOARP,UP,LOWER_UP,ECHO BUS-OFF 1000000
check "a CAN interface bus-off: named" one_line_error "is in state BUS-OFF, not ERROR-ACTIVE" \
  run env FAKE_IP="$T/ip.txt" "$S" -i can0 --resume "$T/sim" --dry-run
can_ip NOARP,UP,LOWER_UP,ECHO ERROR-ACTIVE 500000
check "a wrong bitrate: named" one_line_error "has bitrate 500000, the motors need 1000000" \
  run env FAKE_IP="$T/ip.txt" "$S" -i can0 --resume "$T/sim" --dry-run
can_ip NOARP,UP,LOWER_UP,ECHO ERROR-ACTIVE 1000000
set +e; run env FAKE_IP="$T/ip.txt" "$S" -i can0 --resume "$T/sim" --dry-run >"$T/ok.out" 2>"$T/ok.err"; rc=$?; set -e
check "a CAN interface up at 1 Mbit/s passes (rc $rc: $(cat "$T/ok.err"))" [ $rc -eq 0 ]

# --dry-run: every command, with the config's priorities and CPUs (and a --set of one of them)
cp config/robot-hw.ini "$T/hw.ini"
sed -i "s#^include = can.ini#include = $PWD/config/can.ini#" "$T/hw.ini"
sed -i 's/^learner_priority = .*/learner_priority = 55/; s/^planner_cpu = .*/planner_cpu = -1/; s/^logger_priority = .*/logger_priority = 0/' "$T/hw.ini"
set +e
run env HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" -c "$T/hw.ini" -i vcan7 --resume "$T/sim" -o "$T/dry" \
  --set rt.can_priority=88 --set lower.alpha_c=0.04 --dry-run >"$T/dry.out" 2>"$T/dry.err"
rc=$?
set -e
check "--dry-run exits 0 (rc $rc: $(head -c 300 "$T/dry.err"))" [ $rc -eq 0 ]
check "--dry-run starts nothing and creates no run folder" bash -c "[ ! -e '$T/dry' ] && [ ! -s '$T/args' ]"
has() { grep -- "$1" "$T/dry.out" | grep -q -- "$2" || { echo "  no line with '$1' and '$2':"; sed 's/^/    /' "$T/dry.out"; return 1; }; }
check "hrl-can: CPU 1, SCHED_FIFO 88 (--set), --realtime, -i vcan7" \
  has "^setsid taskset -c 1 chrt -f 88 $T/bin/hrl-can " "-i vcan7 --realtime --priority 88"
check "hrl-servo: CPU 1, SCHED_FIFO 80, clocked, --cpu 1" \
  has "^setsid taskset -c 1 chrt -f 80 $T/bin/hrl-servo " "--mode clocked --realtime --priority 80 --cpu 1"
check "hrl-learner: CPU 0, SCHED_FIFO 55, resumed" \
  has "^setsid taskset -c 0 chrt -f 55 $T/bin/hrl-learner " "--transfer $T/sim/checkpoints/learner.ckpt"
check "hrl-planner: any CPU (no taskset), SCHED_FIFO 40, resumed, waits for servo and learner" \
  has "^setsid chrt -f 40 $T/bin/hrl-planner " "--resume $T/sim/checkpoints/planner.ckpt --wait-for servo\\\\,learner"
check "lcm-logger: CPU 0, not real-time (priority 0), into the run folder" \
  has "^setsid taskset -c 0 lcm-logger " " $T/dry/log.lcm\$"
check "one LCM URL, the config's ttl=1, for all five" \
  [ "$(grep -c 'udpm://239.255.76.67:7667\\?ttl=1' "$T/dry.out")" -eq 5 ]
check "the other --set goes to every program, the script's own does not" \
  [ "$(grep -c -- '--set lower.alpha_c=0.04' "$T/dry.out")" -eq 4 -a "$(grep -c 'can_priority' "$T/dry.out")" -eq 0 ]

# supervision: the learner dies after 1 s
echo hrl-learner >"$T/dies"
: >"$T/order"; : >"$T/args"
set +e
run env HRL_ROBOT_SKIP_CAN_CHECK=1 RECORD="$T/sched" "$S" -i can0 --resume "$T/sim" -o "$T/run1" \
  >"$T/run1.out" 2>"$T/run1.err"
rc=$?
set -e
check "a process dying: the script exits 1 (rc $rc)" [ $rc -eq 1 ]
check "it names hrl-learner, its exit status and its last words" \
  grep -q "hrl-learner died first (exit status 1): hrl-learner: motor 2 reply timeout" "$T/run1.err"
printf 'hrl-servo TERM\nhrl-can TERM\nhrl-planner TERM\nlcm-logger INT\n' >"$T/order.want"
check "the others stopped: servo, then hrl-can, then planner, the logger last ($(tr '\n' ',' <"$T/order"))" \
  cmp -s "$T/order" "$T/order.want"
check "the processes ran with the config's CPUs and priorities" bash -c "
  grep -qx 'taskset -c 1 hrl-can' '$T/sched' && grep -qx 'chrt -f 85 hrl-can' '$T/sched' &&
  grep -qx 'taskset -c 1 hrl-servo' '$T/sched' && grep -qx 'chrt -f 80 hrl-servo' '$T/sched' &&
  grep -qx 'chrt -f 60 hrl-learner' '$T/sched' && grep -qx 'chrt -f 40 hrl-planner' '$T/sched' &&
  grep -qx 'chrt -f 30 lcm-logger' '$T/sched'"
check "run folder: stack.ini without the script's keys, commands.txt, each process's log" bash -c "
  [ -s '$T/run1/commands.txt' ] && [ -f '$T/run1/learner.log' ] && [ -f '$T/run1/can.log' ] &&
  grep -q '^wait_operator = true' '$T/run1/stack.ini' && ! grep -q '_priority' '$T/run1/stack.ini' &&
  grep -q '^include = /.*/config/can.ini' '$T/run1/stack.ini'"
check "nothing left running" bash -c "! pgrep -f '$T/bi[n]/' >/dev/null"

# the normal end: the planner exits 0 (trial limit, successes or hrl-ctl quit)
echo hrl-planner:0 >"$T/dies"
: >"$T/order"
set +e
run env HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" -i can0 --resume "$T/sim" -o "$T/run3" >"$T/run3.out" 2>"$T/run3.err"
rc=$?
set -e
check "the planner ending with 0: the run ended, status 0 (rc $rc)" \
  bash -c "[ $rc -eq 0 ] && grep -q 'the run ended (hrl-planner exited 0)' '$T/run3.err' && ! grep -q 'died' '$T/run3.err'"
printf 'hrl-servo TERM\nhrl-can TERM\nhrl-learner TERM\nlcm-logger INT\n' >"$T/order.want"
check "then servo, hrl-can, learner, the logger last ($(tr '\n' ',' <"$T/order"))" cmp -s "$T/order" "$T/order.want"

# the real programs accept the copy of config/robot-hw.ini the script gives them
cfgok() { # cfgok PROG ARGS...: the program reads the config and runs for 1.5 s without a config error
  local p=$1; shift
  set +e; timeout -s TERM 1.5 "$B/$p" -c "$T/run1/stack.ini" "$@" >"$T/$p.out" 2>&1; local rc=$?; set -e
  if grep -qi 'unknown\|config\|invalid\|expected' "$T/$p.out" || { [ $rc -ne 0 ] && [ $rc -ne 124 ]; }; then
    echo "  $p rc=$rc: $(head -n 3 "$T/$p.out")"; return 1
  fi
}
if [ -x "$B/hrl-planner" ]; then
  check "hrl-servo accepts stack.ini (clocked)" cfgok hrl-servo --mode clocked
  check "hrl-learner accepts stack.ini" cfgok hrl-learner
  check "hrl-planner accepts stack.ini" cfgok hrl-planner --wait-for none
  check "hrl-can accepts stack.ini (up to opening the bus)" bash -c "
    '$B/hrl-can' -c '$T/run1/stack.ini' -i unix:$T/no-socket >'$T/can.out' 2>&1; rc=\$?
    [ \$rc -eq 1 ] && ! grep -qi 'unknown\|config' '$T/can.out' || { cat '$T/can.out'; exit 1; }"
fi

# Ctrl-C: nobody dies; SIGINT to the script stops all, servo first, and it exits 130
: >"$T/dies"; : >"$T/order"; : >"$T/args"
set -m # the script in its own process group, so that SIGINT is not ignored in it (env execs it)
# --default-signal: a test started from a background job inherits SIGINT ignored, which bash
# cannot trap; the operator's Ctrl-C comes to a script that has it
env --default-signal=INT PATH="$FPATH" BIN="$T/bin" HRL_ROBOT_SKIP_CAN_CHECK=1 "$S" -i can0 --resume "$T/sim" -o "$T/run2" >"$T/run2.out" 2>"$T/run2.err" &
SPID=$!
set +m
# all five started (the logger last): up to 30 s, a loaded machine has taken more than 5
for _ in $(seq 300); do [ "$(grep -c . "$T/args")" -ge 5 ] && break; sleep 0.1; done
sleep 0.3
kill -INT "$SPID"
set +e; wait "$SPID"; rc=$?; set -e
SPID=""
check "Ctrl-C: the script exits 130 (rc $rc)" [ $rc -eq 130 ]
printf 'hrl-servo TERM\nhrl-can TERM\nhrl-learner TERM\nhrl-planner TERM\nlcm-logger INT\n' >"$T/order.want"
check "Ctrl-C: servo, hrl-can, learner, planner, the logger last ($(tr '\n' ',' <"$T/order"))" \
  cmp -s "$T/order" "$T/order.want"
check "Ctrl-C: nothing left running" bash -c "! pgrep -f '$T/bi[n]/' >/dev/null"

echo "$(basename "$0"): $PASSED passed, $FAILED failed"
[ "$FAILED" -eq 0 ]
