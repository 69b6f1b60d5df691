#!/usr/bin/env bash
# A log replayed by lcm-logplayer and recorded again by lcm-logger holds the same channels and
# payloads in the same order; hrl-report listening live to the same replay writes the same CSVs
# and tables as hrl-report reading the file. Runs in the private network (make test does that).
source "$(dirname "$0")/tools_lib.sh"

# two trials of 1 s: about 4300 events, every message type, 2 s of real-time playback
"$B/hrl-report" --demo-log "$T/orig.lcm" --demo-trials 2 --demo-seconds 1 >/dev/null
"$B/hrl-report" -i "$T/orig.lcm" -o "$T/from_file" --no-plots 2>/dev/null

start_logger "$T/replayed.lcm"
"$B/hrl-report" --live --lcm "$RX_URL" --idle-exit 1.5 -o "$T/live" --no-plots 2>"$T/live.err" &
LIVE=$!
PIDS+=("$LIVE")
wait_listening "$T/live.err"
if lcm-logplayer -s 1 "$T/orig.lcm" >"$T/player.out" 2>&1; then ok "lcm-logplayer replays the log"
else fail "lcm-logplayer replays the log: $(cat "$T/player.out")"; fi
stop_logger
check "live hrl-report stops after the replay and succeeds" wait "$LIVE"

# lcm-logger drops what does not fit its queue (tools_lib.sh), which a loaded machine has made it do
# once in a while (a missing event shows as the next channel at its place): one more replay then,
# said in the output; two losses in a row fail
if ! "$B/hrl-report" --compare "$T/orig.lcm" "$T/replayed.lcm" >"$T/cmp1.out" 2>&1; then
  echo "  first replay: $(cat "$T/cmp1.out"); replaying once more"
  start_logger "$T/replayed2.lcm"
  lcm-logplayer -s 1 "$T/orig.lcm" >"$T/player2.out" 2>&1 || true
  stop_logger
  cp "$T/replayed2.lcm" "$T/replayed.lcm"
fi
check "the re-recorded log has the same channels and payloads in the same order" \
  "$B/hrl-report" --compare "$T/orig.lcm" "$T/replayed.lcm"
n_orig=$(grep '^events:' "$T/from_file/summary.txt" | awk '{print $2}')
n_live=$(grep '^events:' "$T/live/summary.txt" | awk '{print $2}')
check "live report heard every event ($n_live of $n_orig)" [ "$n_live" = "$n_orig" ]
same_outputs() {
  local f rc=0
  for f in "$T"/from_file/*.csv; do
    cmp -s "$f" "$T/live/$(basename "$f")" || { echo "  differs: $(basename "$f")"; rc=1; }
  done
  [ "$(ls "$T"/from_file/*.csv | wc -l)" -ge 15 ] || { echo "  too few CSVs"; rc=1; }
  return $rc
}
check "live and file reports write identical CSVs and tables" same_outputs

# the comparison itself can fail: a log of other content is told apart, with where
"$B/hrl-report" --demo-log "$T/other.lcm" --demo-trials 3 --demo-seconds 1 >/dev/null
if out=$("$B/hrl-report" --compare "$T/orig.lcm" "$T/other.lcm"); then
  fail "a different log compares as different"
else
  check "a different log compares as different, naming the event ($out)" \
    grep -q "event" <<<"$out"
fi
finish
