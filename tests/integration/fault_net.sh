#!/usr/bin/env bash
# The LCM network lost for a while, in the lockstep stack (issue 9). Inside the private namespace
# the multicast route is what LCM needs: `ip route del 224.0.0.0/4 dev lo` (or lo down, which also
# drops the route) makes every publish fail at once (ENETUNREACH) and nothing arrives; putting it
# back restores both ways. Part 1: three outages in one run-sim.sh run (a random phase, 3 s; lo down
# while the servo waits on the learner, 3 s; 6 s, longer than the servo's lockstep_timeout_s, while
# nothing waits on a timeout): every process must recover by itself (the resend rules) and the run
# must end with trials.csv and both checkpoints byte-identical to hrl-train's. Part 2: an outage
# longer than lockstep_timeout_s while the servo waits: it sends zero torque and exits 1 naming the
# cause, run-sim stops the rest, and a resume from the checkpoints ends identical to hrl-train.
# Part 3: lcm-logger stopped (SIGSTOP) for a while, then continued: the stack must not notice
# (identical run), and the messages the log lost are counted. Prints the figures.
# Inside scripts/netns-run.sh (it changes the namespace's routes).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
BIN=$here/build/bin
seed=${SEED:-4}
trials=${TRIALS:-15}
tmo=${SERVO_TIMEOUT_S:-4}   # the servo's lockstep_timeout_s here (default config: 10 s)
cut_s=${CUT_S:-2}           # the short outages (shorter than tmo, with the 0.3 s hold before)
long_s=${LONG_CUT_S:-6}     # the long ones (longer than tmo)
stop_s=${LOGGER_STOP_S:-5}  # lcm-logger stopped this long
if [ "${HRL_IN_NETNS:-0}" != 1 ]; then
  echo "fault_net: run it inside scripts/netns-run.sh (it deletes the namespace's multicast route)" >&2
  exit 1
fi
work=$(mktemp -d)
pids=()
cleanup() {
  ip route replace 224.0.0.0/4 dev lo 2>/dev/null || true
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null || true; kill -KILL "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
pass=0
fail=0
ok() { echo "ok: $*"; pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
now_us() { date +%s%6N; }
lines() { [ -f "$1" ] && wc -l <"$1" || echo 0; }
# wait_lines FILE N SECONDS [PID]: until FILE has N lines; 1 on time-out or when PID has ended
wait_lines() {
  local i
  for i in $(seq $(($3 * 100))); do
    [ "$(lines "$1")" -ge "$2" ] && return 0
    [ -n "${4:-}" ] && ! kill -0 "$4" 2>/dev/null && return 1
    sleep 0.01
  done
  return 1
}
child_of() { pgrep -P "$1" -x "$2" | head -n 1; }
alive() { kill -0 "$1" 2>/dev/null; }
ms() { awk -v a="$1" -v b="$2" 'BEGIN{printf "%.0f", (b - a) / 1000}'; }

net_down() { # net_down route|link
  if [ "$1" = link ]; then ip link set lo down; else ip route del 224.0.0.0/4 dev lo; fi
}
net_up() {
  [ "$1" = link ] && ip link set lo up
  ip route replace 224.0.0.0/4 dev lo # lo down took the route with it
}
net_is_down() { ! ip route show 224.0.0.0/4 | grep -q dev; }

# logscan LOG MODE [ARGS]: reads lcm-logger's file (sync word, event number, receive time in us,
# channel and data lengths, channel, data; big-endian). ROBOT_STATE and JOINT_COMMAND begin with
# the type's fingerprint, utime, tick, trial.
#   after T_US...  for each time: ms from it to the first JOINT_COMMAND and the first ROBOT_STATE
#                  of a new tick logged after it, and the longest silence of the log around it
#   lost           per channel: (trial, tick) pairs missing inside each trial's range, repeats
logscan() {
  perl -e '
    use strict; use warnings;
    my ($file, $mode, @t) = @ARGV;
    open(my $f, "<", $file) or die "$file: $!"; binmode $f; local $/; my $d = <$f>; close $f;
    my ($p, $n, @ev) = (0, length $d);
    while ($p + 28 <= $n) {
      my ($sync, undef, $ts, $cl, $dl) = unpack("N Q> Q> N N", substr($d, $p, 28));
      last if $sync != 0xEDA1DA01 || $p + 28 + $cl + $dl > $n;
      my $ch = substr($d, $p + 28, $cl);
      my ($ut, $tick, $trial) = (-1, -1, -1);
      ($ut, $tick, $trial) = unpack("x8 q> q> l>", substr($d, $p + 28 + $cl, 28))
        if ($ch eq "ROBOT_STATE" || $ch eq "JOINT_COMMAND") && $dl >= 28;
      push @ev, [$ts, $ch, $trial, $tick, $ut];
      $p += 28 + $cl + $dl;
    }
    if ($mode eq "after") {
      for my $t (@t) {
        my ($cmd, $st, $gap, $last, $seen) = (-1, -1, 0, undef, -1);
        for my $e (@ev) {
          my ($ts, $ch, $tr, $tk) = @$e;
          if ($ts < $t) {
            $seen = $tr * 1e9 + $tk if $ch eq "ROBOT_STATE" && $tr * 1e9 + $tk > $seen;
          } else {
            $cmd = ($ts - $t) / 1000 if $cmd < 0 && $ch eq "JOINT_COMMAND";
            $st = ($ts - $t) / 1000 if $st < 0 && $ch eq "ROBOT_STATE" && $tr * 1e9 + $tk > $seen;
          }
          $gap = $ts - $last if defined $last && $ts - $last > $gap && $ts >= $t - 60e6 && $ts <= $t + 5e6;
          $last = $ts;
        }
        printf "%.0f %.0f %.0f\n", $cmd, $st, $gap / 1000;
      }
    } else {
      my $sent = 0;
      for my $c ("ROBOT_STATE", "JOINT_COMMAND") {
        my (%seen, %lo, %hi, $rep, $all);
        for my $e (@ev) {
          my (undef, $ch, $tr, $tk) = @$e;
          next if $ch ne $c;
          $all++;
          $rep++ if $seen{"$tr $tk"}++;
          $lo{$tr} = $tk if !defined $lo{$tr} || $tk < $lo{$tr};
          $hi{$tr} = $tk if !defined $hi{$tr} || $tk > $hi{$tr};
        }
        my $miss = 0;
        for my $tr (keys %lo) { for my $k ($lo{$tr} .. $hi{$tr}) { $miss++ unless $seen{"$tr $k"}; } }
        printf "%s logged %d missing %d repeated %d\n", $c, $all // 0, $miss, $rep // 0;
        $sent = ($all // 0) - ($rep // 0) + $miss if $c eq "ROBOT_STATE";
      }
      # the stack'"'"'s mean pace over the log'"'"'s wall time, stop included: states sent (logged or
      # not) per second
      # whole trials can be missing too: trials.csv gives each trial'"'"'s length, so its states
      # (ticks 0 .. duration / 1 ms) are known
      if (@t) {
        my %u;
        my ($exp, $have, $gone) = (0, 0, 0);
        for my $e (@ev) { $u{$e->[2]}{$e->[3]} = 1 if $e->[1] eq "ROBOT_STATE"; }
        open(my $c, "<", $t[0]) or die "$t[0]: $!";
        local $/ = "\n";
        while (<$c>) {
          my ($tr, undef, $dur) = split /,/;
          next unless defined $dur && $tr =~ /^\d+$/;
          my $k = int($dur * 1000 + 0.5) + 1;
          my $h = scalar keys %{$u{$tr} // {}};
          $exp += $k; $have += $h > $k ? $k : $h; $gone++ unless $h;
        }
        printf "states %d logged %d missing %d trials_unheard %d\n", $exp, $have, $exp - $have, $gone;
      }
      # with the time the logger was stopped: the states it still got that were sent while it was
      # stopped (its socket buffer: from the last one before the stop up to the largest jump in
      # simulated time, the utime of hrl-sim'"'"'s states, which the states lost leave)
      if (@t > 1) {
        my @st = grep { $_->[1] eq "ROBOT_STATE" } @ev;
        my $i0 = -1;
        for my $i (0 .. $#st) { $i0 = $i if $st[$i][0] < $t[1]; }
        my ($jump, $at) = (0, $#st);
        for my $i ($i0 + 1 .. $#st) {
          my $j = $st[$i][4] - $st[$i - 1][4];
          ($jump, $at) = ($j, $i) if $i > 0 && $j > $jump;
        }
        printf "held %d jump_ms %.0f\n", $at - $i0 - 1, $jump / 1000;
      }
    }' "$@"
}

echo "reference: hrl-train -s $seed, $trials trials"
"$BIN/hrl-train" -q -s "$seed" -o "$work/ref" --set run.max_trials="$trials"

same_as_ref() { # same_as_ref RUNDIR [resumed]: trials (the tail, for a resumed run) and checkpoints
  local d=$1 r=0 c
  if [ "${2:-}" = resumed ]; then
    # a resumed run's trials.csv starts with its header, then its own trials
    tail -n "$(($(lines "$d/trials.csv") - 1))" "$work/ref/trials.csv" | cmp -s - <(tail -n +2 "$d/trials.csv") || r=1
    head -n 1 "$d/trials.csv" | cmp -s - <(head -n 1 "$work/ref/trials.csv") || r=1
  else
    cmp -s "$d/trials.csv" "$work/ref/trials.csv" || r=1
  fi
  for c in learner planner; do cmp -s "$d/checkpoints/$c.ckpt" "$work/ref/checkpoints/$c.ckpt" || r=1; done
  return $r
}
resends() { # what each process said it resent, and its failed publishes
  local d=$1
  echo "  resent: sim $(sed -n 's/.*: \([0-9]*\) states resent.*/\1/p' "$d/sim.log" | tail -n 1)," \
    "servo $(sed -n 's/.* resent \([0-9]*\)$/\1/p' "$d/servo.log" | tail -n 1)," \
    "learner $(sed -n 's/.*: \([0-9]*\) answers resent.*/\1/p' "$d/learner.log" | tail -n 1)," \
    "planner $(sed -n 's/.*: \([0-9]*\) answers resent.*/\1/p' "$d/planner.log" | tail -n 1);" \
    "failed publishes: $(grep -h 'could not be published\|publishes failed' "$d"/{sim,servo,learner,planner}.log 2>/dev/null |
      sed 's/^\(hrl-[a-z]*\): warning: \([0-9]*\).*/\1 \2/' | tr '\n' ' ')"
}

# ---- Part 1: three outages in one run, each recovered -------------------------------------------
echo "Part 1: seed $seed, $trials trials, the servo's lockstep_timeout_s = $tmo"
d=$work/p1
"$here/scripts/run-sim.sh" -s "$seed" -o "$d" --set run.max_trials="$trials" \
  --set servo.lockstep_timeout_s="$tmo" --no-report >"$d.out" 2>&1 &
rs=$!
pids+=($rs)
backs=()
outage() { # outage AFTER_TRIALS route|link SECONDS none|learner|sim WHAT
  local at=$1 how=$2 secs=$3 hold=$4 what=$5 v="" t0 t1
  wait_lines "$d/trials.csv" $((at + 1)) 120 $rs || { bad "$what: the run did not get to trial $at"; return 1; }
  if [ "$hold" != none ]; then
    # stop one process for a moment so that the cut falls where we want: the learner stopped, the
    # servo soon waits on its ACTOR_OUTPUT; the sim stopped, every other process has answered and
    # waits on nothing with a timeout
    v=$(child_of $rs "hrl-$hold")
    kill -STOP "$v"
    pids+=("$v")
    sleep 0.3
  fi
  t0=$(now_us)
  net_down "$how"
  [ -n "$v" ] && kill -CONT "$v"
  sleep "$secs"
  net_up "$how"
  t1=$(now_us)
  backs+=("$t1")
  echo "  $what: network down $(ms "$t0" "$t1") ms ($how) at trial $(($(lines "$d/trials.csv") - 1))"
}
outage 3 route "$cut_s" none "outage 1, a random phase" || true
outage 6 link "$cut_s" learner "outage 2, lo down while the servo waits" || true
outage 9 route "$long_s" sim "outage 3, ${long_s} s > lockstep_timeout_s while nothing waits" || true
set +e
wait $rs
rc=$?
set -e
echo "  run-sim exit $rc after $(($(lines "$d/trials.csv") - 1)) trials"
resends "$d"
if [ $rc -eq 0 ] && [ ${#backs[@]} -eq 3 ]; then
  ok "part 1: the stack recovered from all three outages by itself and finished"
  i=0
  while read -r cmd st gap; do
    i=$((i + 1))
    echo "  outage $i: the log heard nothing for $gap ms; after the route came back: first JOINT_COMMAND in $cmd ms, first new ROBOT_STATE in $st ms"
    [ "$cmd" -ge 0 ] && [ "$st" -ge 0 ] || bad "outage $i: no traffic in the log after the network came back"
  done < <(logscan "$d/log.lcm" after "${backs[@]}")
else
  bad "part 1: run-sim exit $rc with ${#backs[@]} outages done: $(grep -m1 'died first' "$d.out" | cut -c1-200)"
fi
# not asserted: lcm-logger is outside the lockstep and drops what it cannot keep up with on a
# loaded machine (0 and 338 of 24725 states seen), whether or not the network went away
scan=$(logscan "$d/log.lcm" lost "$d/trials.csv")
echo "  log (lcm-logger, not part of the lockstep): $(grep '^states' <<<"$scan")"
if same_as_ref "$d"; then
  ok "part 1: trials.csv and both checkpoints identical to hrl-train's"
else
  bad "part 1: the run differs from hrl-train's"
fi

# ---- Part 2: longer than lockstep_timeout_s while the servo waits --------------------------------
echo "Part 2: ${long_s} s outage while the servo waits on the learner (lockstep_timeout_s = $tmo)"
d=$work/p2
"$here/scripts/run-sim.sh" -s "$seed" -o "$d" --set run.max_trials="$trials" \
  --set servo.lockstep_timeout_s="$tmo" --no-report >"$d.out" 2>&1 &
rs=$!
pids+=($rs)
if wait_lines "$d/trials.csv" 6 120 $rs; then
  lp=$(child_of $rs hrl-learner)
  sp=$(child_of $rs hrl-servo)
  kill -STOP "$lp"
  pids+=("$lp")
  t_stop=$(now_us)
  sleep 0.3
  t0=$(now_us)
  net_down route
  kill -CONT "$lp"
  t_exit=""
  while [ $(($(now_us) - t0)) -lt $((long_s * 1000000)) ]; do
    [ -z "$t_exit" ] && ! alive "$sp" && t_exit=$(now_us)
    sleep 0.01
  done
  t_rs=""
  alive $rs || t_rs=$(now_us)
  net_up route
  t1=$(now_us)
  set +e
  wait $rs
  rc=$?
  set -e
  echo "  network down $(ms "$t0" "$t1") ms; run-sim exit $rc: $(grep -m1 'died first' "$d.out" | cut -c1-160)"
  echo "  servo's last words: $(grep -v '^hrl-servo: lockstep' "$d/servo.log" | tr '\n' ' ' | cut -c1-300)"
  if [ -n "$t_exit" ]; then
    echo "  hrl-servo exited $(ms "$t_stop" "$t_exit") ms after it began to wait (the learner was stopped), $(ms "$t0" "$t_exit") ms into the outage"
  fi
  ended=$(($(lines "$d/trials.csv") - 1))
  grep -q "hrl-servo died first (exit 1)" "$d.out" && grep -q "no ACTOR_OUTPUT for tick" "$d/servo.log" &&
    [ -n "$t_exit" ] && [ -n "$t_rs" ] && [ $rc -ne 0 ] &&
    ok "part 2: the servo timed out (exit 1, 'no ACTOR_OUTPUT'), run-sim stopped the rest during the outage ($ended trials done)" ||
    bad "part 2: expected the servo to time out and run-sim to stop (rc $rc, servo exit seen: ${t_exit:+yes})"
  # its zero-torque commands could not go out (no route): in simulation nothing moves without a
  # command; on the robot hrl-can's own watchdog zeroes the torque (docs/reliability.md)
  grep -q "publishes failed" "$d/servo.log" && echo "  (its zero-torque commands could not be sent: $(grep -h 'publishes failed' "$d/servo.log"))"
  "$here/scripts/run-sim.sh" -s "$seed" -o "$d.b" --set run.max_trials="$trials" --no-report --no-log \
    --resume "$d/checkpoints" >"$d.resume.out" 2>&1 || bad "part 2: the resumed run failed: $(tail -n 3 "$d.resume.out")"
  if same_as_ref "$d.b" resumed; then
    ok "part 2: resumed from the checkpoints, $(lines "$d.b/trials.csv") more trials, final state identical to hrl-train's"
  else
    bad "part 2: the resumed run differs from hrl-train's"
  fi
else
  bad "part 2: no progress"
  kill -TERM $rs 2>/dev/null || true
fi

# ---- Part 3: lcm-logger stopped, its queue fills, then continued ---------------------------------
echo "Part 3: lcm-logger stopped for ${stop_s} s mid-run"
d=$work/p3
"$here/scripts/run-sim.sh" -s "$seed" -o "$d" --set run.max_trials="$trials" --no-report >"$d.out" 2>&1 &
rs=$!
pids+=($rs)
if wait_lines "$d/trials.csv" 4 120 $rs; then
  lg=$(child_of $rs lcm-logger)
  pids+=("$lg")
  n0=$(($(lines "$d/trials.csv") - 1))
  t_lstop=$(now_us)
  kill -STOP "$lg"
  sleep "$stop_s"
  n1=$(($(lines "$d/trials.csv") - 1))
  kill -CONT "$lg"
  set +e
  wait $rs
  rc=$?
  set -e
  echo "  the stack ran trials $n0 -> $n1 while the logger was stopped; run-sim exit $rc"
  scan=$(logscan "$d/log.lcm" lost "$d/trials.csv" "$t_lstop")
  sed 's/^/  log: /' <<<"$scan"
  lost_st=$(sed -n 's/^states .* missing \([0-9]*\).*/\1/p' <<<"$scan")
  held=$(sed -n 's/^held \([0-9]*\).*/\1/p' <<<"$scan")
  if [ -n "$lost_st" ] && [ -n "$held" ] && [ $((held + lost_st)) -gt 0 ]; then
    echo "  in the ${stop_s} s the stack sent about $((held + lost_st)) ROBOT_STATEs: the stopped logger's socket buffer kept the first $held (about $((held * stop_s * 1000 / (held + lost_st))) ms), $lost_st never reached the log"
  fi
  [ $rc -eq 0 ] && same_as_ref "$d" && [ "$n1" -gt "$n0" ] &&
    ok "part 3: the stack went on while the logger was stopped and ended identical to hrl-train's" ||
    bad "part 3: the stack was disturbed by the stopped logger (rc $rc, trials $n0 -> $n1)"
  if "$BIN/hrl-report" -i "$d/log.lcm" -o "$d/report" --no-plots >"$d/report.out" 2>&1; then
    ok "part 3: the log is whole after the gap (hrl-report reads it); ${lost_st:-?} ROBOT_STATEs missing"
  else
    bad "part 3: hrl-report cannot read the log: $(tail -n 2 "$d/report.out")"
  fi
else
  bad "part 3: no progress"
  kill -TERM $rs 2>/dev/null || true
fi

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
