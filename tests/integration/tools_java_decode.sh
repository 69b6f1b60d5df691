#!/usr/bin/env bash
# The project's Java message classes (build/hrl_types.jar, what lcm-spy uses) decode every event of
# a log: tools/java/DecodeLog.java reads it with lcm.logging.Log, decodes each event with the hrl
# class of its fingerprint, re-encodes it to the same bytes, and fails on anything it cannot decode.
source "$(dirname "$0")/tools_lib.sh"
JAR=build/hrl_types.jar
LCMJAR=/usr/share/java/lcm.jar
CLS=build/tools-java
[ -f "$JAR" ] || { echo "missing $JAR (run make)"; exit 1; }
if [ ! -f "$CLS/DecodeLog.class" ] || [ tools/java/DecodeLog.java -nt "$CLS/DecodeLog.class" ] ||
   [ "$JAR" -nt "$CLS/DecodeLog.class" ]; then
  mkdir -p "$CLS"
  javac -nowarn -cp "$LCMJAR:$JAR" -d "$CLS" tools/java/DecodeLog.java
fi
decode() { java -cp "$LCMJAR:$JAR:$CLS" DecodeLog "$@"; }

"$B/hrl-report" --demo-log "$T/run.lcm" --demo-trials 3 --demo-seconds 0.5 >/dev/null
decode "$T/run.lcm" >"$T/decode.out" 2>&1 && rc=0 || rc=$?
check "every event of a run log decodes with the jar's classes" [ $rc -eq 0 ]
check "all 12 message types on their 12 channels" \
  grep -q "on 12 channels, 12 types, 0 undecodable" "$T/decode.out"
n_c=$(grep '^events:' <("$B/hrl-report" -i "$T/run.lcm" -o "$T/rep" --no-plots 2>/dev/null; cat "$T/rep/summary.txt") | awk '{print $2}')
check "Java and C read the same number of events ($n_c)" grep -q "DecodeLog: $n_c events" "$T/decode.out"

# LCM log event: sync word, event number, timestamp, channel length, data length (big-endian),
# then channel and data
append_event() { # FILE CHANNEL DATA_FILE
  local n; n=$(stat -c %s "$3")
  { printf '\xed\xa1\xda\x01'; printf '\x00%.0s' {1..7}; printf '\x63'; printf '\x00%.0s' {1..8}
    printf "$(printf '\\x%02x\\x%02x\\x%02x\\x%02x' 0 0 0 ${#2})"
    printf "$(printf '\\x%02x\\x%02x\\x%02x\\x%02x' $((n >> 24 & 255)) $((n >> 16 & 255)) $((n >> 8 & 255)) $((n & 255)))"
    printf '%s' "$2"; cat "$3"; } >>"$1"
}
# an unknown type
cp "$T/run.lcm" "$T/bad1.lcm"
printf 'not an hrl message' >"$T/junk"
append_event "$T/bad1.lcm" JUNK "$T/junk"
decode -q "$T/bad1.lcm" >"$T/bad1.out" 2>&1 && rc=0 || rc=$?
check "an event of unknown type fails the check, named" \
  bash -c "[ $rc -eq 1 ] && grep -q 'on JUNK: unknown fingerprint' '$T/bad1.out'"
# a known fingerprint (the first event's, operator_t) with a cut payload
cp "$T/run.lcm" "$T/bad2.lcm"
# the first event: a 28-byte header, the channel "OPERATOR" (8 bytes), its payload
dd if="$T/run.lcm" of="$T/cut" bs=1 skip=36 count=12 status=none
append_event "$T/bad2.lcm" OPERATOR "$T/cut"
decode -q "$T/bad2.lcm" >"$T/bad2.out" 2>&1 && rc=0 || rc=$?
check "a payload that does not decode fails the check, named" \
  bash -c "[ $rc -eq 1 ] && grep -q 'on OPERATOR: operator_t' '$T/bad2.out'"
# a known type on another type's channel
cp "$T/run.lcm" "$T/bad3.lcm"
dlen=$(od -An -tu1 -j24 -N4 "$T/run.lcm" | awk '{print $1*16777216+$2*65536+$3*256+$4}')
dd if="$T/run.lcm" of="$T/op" bs=1 skip=36 count="$dlen" status=none
append_event "$T/bad3.lcm" ROBOT_STATE "$T/op"
decode -q "$T/bad3.lcm" >"$T/bad3.out" 2>&1 && rc=0 || rc=$?
check "a message on the wrong channel fails the check, named" \
  bash -c "[ $rc -eq 1 ] && grep -q 'channel ROBOT_STATE carries operator_t' '$T/bad3.out'"
finish
