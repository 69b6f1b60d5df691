#!/usr/bin/env bash
# hrl-report --info and --extract on logs whose content is known:
#   1. --info on a demo log with messages taken out of it here (a filter in perl below, which
#      reads the log format on its own: five ROBOT_STATE ticks of trial 2, trial 3's TRIAL
#      PHASE_END, trial 4's PHASE_START) names each loss, and on the whole log says there is none;
#      --compare of the two names the first lost message;
#   2. a truncated log and a file that is no log are refused, one line and exit 1;
#   3. --trial 3 --extract gives a log of trial 3 alone: read back (perl, independent of
#      hrl-report), every message that carries a trial number carries 3, it has trial 3's
#      ROBOT_STATEs (as many as the whole log has of trial 3), its START and END, no
#      LCM_SELF_TEST; lcm-logplayer plays it and lcm-logger records the same channels and
#      payloads again.
source "$(dirname "$0")/tools_lib.sh"
R="$B/hrl-report"

"$R" --demo-log "$T/good.lcm" --demo-trials 5 --demo-seconds 0.5 >/dev/null

# lcm_events FILE: one line per event: channel trial tick phase (trial/tick/phase "-" where the
# message has no such field: OPERATOR, CAN_STATUS and VERSION, whose payload has no trial at byte 24)
lcm_events() {
  perl -e '
    open(my $f, "<:raw", $ARGV[0]) or die "$ARGV[0]: $!";
    while (read($f, my $h, 28) == 28) {
      my ($magic, $n, $ts, $cl, $dl) = unpack("N Q> Q> N N", $h);
      die "bad magic\n" unless $magic == 0xEDA1DA01;
      read($f, my $ch, $cl); read($f, my $d, $dl);
      if ($ch =~ /^(OPERATOR|CAN_STATUS|VERSION|LCM_SELF_TEST)$/ || $dl < 29) { print "$ch - - -\n"; next }
      my ($tick, $trial, $phase) = unpack("x16 q> l> c", $d);
      print "$ch $trial $tick $phase\n";
    }' "$1"
}
# lcm_drop IN OUT PERL-CONDITION: copies the log without the events for which the condition on
# $ch, $trial, $tick, $phase holds
lcm_drop() {
  perl -e '
    open(my $f, "<:raw", $ARGV[0]) or die; open(my $o, ">:raw", $ARGV[1]) or die;
    my $cond = $ARGV[2];
    while (read($f, my $h, 28) == 28) {
      my (undef, undef, undef, $cl, $dl) = unpack("N Q> Q> N N", $h);
      read($f, my $ch, $cl); read($f, my $d, $dl);
      my ($tick, $trial, $phase) = (-1, -1, -1);
      ($tick, $trial, $phase) = unpack("x16 q> l> c", $d) if $ch !~ /^(OPERATOR|CAN_STATUS|VERSION)$/ && $dl >= 29;
      next if eval $cond;
      print $o $h, $ch, $d;
    }' "$1" "$2" "$3"
}

# 1. losses named
lcm_drop "$T/good.lcm" "$T/lossy.lcm" \
  '($ch eq "ROBOT_STATE" && $trial == 2 && $tick >= 100 && $tick <= 104) || ($ch eq "TRIAL" && $trial == 3 && $phase == 2) || ($ch eq "TRIAL" && $trial == 4 && $phase == 1)'
"$R" --info "$T/good.lcm" >"$T/good.info" 2>&1 || true
check "--info on a whole log: 5 trials, nothing lost" \
  grep -q "^lost: *none" "$T/good.info"
check "--info lists the channels with their rates" \
  grep -Eq "^ +ROBOT_STATE +robot_state_t +2505 +1000\.0 " "$T/good.info"
check "--info counts the outcomes" grep -q "^trials: *5 (2 success, 3 fall," "$T/good.info"
set +e; "$R" --info "$T/lossy.lcm" >"$T/lossy.info" 2>"$T/lossy.err"; rc=$?; set -e
check "--info on a log with losses: exit 0" [ "$rc" = 0 ]
check "the gap is named: trial 2, ticks 100-104" \
  grep -q "ROBOT_STATE of trial 2: ticks 100-104 missing (5 states)" "$T/lossy.info"
check "the dropped END is named: trial 3" \
  grep -q "TRIAL PHASE_END of trial 3 missing" "$T/lossy.info"
check "the dropped START is named: trial 4" \
  grep -q "TRIAL PHASE_START of trial 4 missing" "$T/lossy.info"
check "three losses and no more" bash -c "[ \$(grep -c '; seen at event' '$T/lossy.info') = 3 ]"
check "--compare of the two names the lost state and the log that lacks it" \
  bash -c "'$R' --compare '$T/good.lcm' '$T/lossy.lcm' | grep -q 'lossy.lcm lacks 1 message that .*good.lcm has, the first ROBOT_STATE trial 2 tick 100 '"

# 2. refusals
size=$(stat -c %s "$T/good.lcm")
head -c $((size - 7)) "$T/good.lcm" >"$T/cut.lcm"
refused() { # FILE WORD
  set +e; timeout -k 2 10 "$R" --info "$1" >"$T/r.out" 2>"$T/r.err"; local rc=$?; set -e
  [ $rc -eq 1 ] && [ "$(wc -l <"$T/r.err")" -eq 1 ] && grep -q -- "$2" "$T/r.err" && [ ! -s "$T/r.out" ] ||
    { echo "  rc=$rc: $(head -c 300 "$T/r.err")"; return 1; }
}
check "--info refuses a truncated log" refused "$T/cut.lcm" truncated
check "--info refuses a file that is no log" refused README.md "not an LCM log"
set +e; "$R" -i "$T/cut.lcm" --trial 3 --extract "$T/x.lcm" 2>"$T/x.err"; rc=$?; set -e
check "--extract refuses a truncated log and writes nothing" \
  bash -c "[ $rc = 1 ] && grep -q truncated '$T/x.err' && [ ! -e '$T/x.lcm' ] && [ ! -e '$T/x.lcm.part' ]"
set +e; "$R" -i "$T/good.lcm" --trial 9 --extract "$T/x.lcm" 2>"$T/x9.err"; rc=$?; set -e
check "--extract of a trial not in the log: exit 1, nothing written" \
  bash -c "[ $rc = 1 ] && grep -q 'trial 9 is not in' '$T/x9.err' && [ ! -e '$T/x.lcm' ]"

# 3. one trial extracted, read back, replayed
check "--trial 3 --extract writes a log" "$R" -i "$T/good.lcm" --trial 3 --extract "$T/t3.lcm"
[ -f "$T/t3.lcm" ] || : >"$T/t3.lcm"
lcm_events "$T/good.lcm" >"$T/good.ev"
lcm_events "$T/t3.lcm" >"$T/t3.ev"
check "every message in it that carries a trial carries trial 3" \
  bash -c "! awk '\$2 != \"-\" && \$2 != 3' '$T/t3.ev' | grep -q ."
want=$(awk '$1 == "ROBOT_STATE" && $2 == 3' "$T/good.ev" | wc -l)
got=$(awk '$1 == "ROBOT_STATE" && $2 == 3' "$T/t3.ev" | wc -l)
check "it has all $want ROBOT_STATEs of trial 3 ($got)" [ "$want" = "$got" -a "$got" -gt 0 ]
want=$(awk '$2 == 3' "$T/good.ev" | wc -l)
got=$(awk '$2 == 3' "$T/t3.ev" | wc -l)
check "it has every message of trial 3 ($got of $want)" [ "$want" = "$got" ]
check "it starts with trial 3's START and has its END" \
  bash -c "head -n 1 '$T/t3.ev' | grep -q '^TRIAL 3 0 1\$' && grep -q '^TRIAL 3 [0-9]* 2\$' '$T/t3.ev'"
check "it is smaller than the whole log" [ "$(stat -c %s "$T/t3.lcm")" -lt $((size / 3)) ]
check "no LCM_SELF_TEST in it" bash -c "! grep -q '^LCM_SELF_TEST' '$T/t3.ev'"
"$R" --info "$T/t3.lcm" >"$T/t3.info" 2>&1 || true
check "--info of it: one trial, trial 3, nothing lost" \
  bash -c "grep -q '^trials: *1 ' '$T/t3.info' && grep -Eq '^ +3 +0\.000 ' '$T/t3.info' && grep -q '^lost: *none' '$T/t3.info'"

start_logger "$T/t3-replayed.lcm"
if lcm-logplayer -s 1 "$T/t3.lcm" >"$T/player.out" 2>&1; then ok "lcm-logplayer plays the extracted log"
else fail "lcm-logplayer plays the extracted log: $(cat "$T/player.out")"; fi
stop_logger
# lcm-logger may drop under load (see tools_replay.sh): one more replay then
if ! "$R" --compare "$T/t3.lcm" "$T/t3-replayed.lcm" >"$T/cmp.out" 2>&1; then
  echo "  first replay: $(cat "$T/cmp.out"); replaying once more"
  start_logger "$T/t3-replayed2.lcm"
  lcm-logplayer -s 1 "$T/t3.lcm" >/dev/null 2>&1 || true
  stop_logger
  cp "$T/t3-replayed2.lcm" "$T/t3-replayed.lcm"
fi
check "what lcm-logger heard of the replay is the extracted log" \
  "$R" --compare "$T/t3.lcm" "$T/t3-replayed.lcm"
finish
