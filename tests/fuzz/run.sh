#!/usr/bin/env bash
# Runs the libFuzzer targets for S seconds each from a seed corpus (config files, real checkpoints
# from a short hrl-train run, a few encoded message records). Corpora grow in build/fuzz/corpus/;
# a crash leaves its input in build/fuzz/crash-*/ and fails the run.
# Usage: tests/fuzz/run.sh SECONDS TARGET...   (make fuzz-short, make fuzz-long, make soak)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
secs=${1:?seconds}
shift
fz=$here/build/fuzz
mkdir -p "$fz/corpus"
seed_ckpt() { # learner and planner checkpoints of a 5-trial run, whole and split at the first block
  local c=$fz/corpus/fuzz_ckpt d
  [ -d "$c" ] && return 0
  mkdir -p "$c"
  d=$(mktemp -d)
  "$here/build/bin/hrl-train" -q -s 1 -o "$d" --no-log --set run.max_trials=5 >/dev/null
  python3 - "$d/checkpoints" "$c" <<'PY'
import struct, sys, os
src, out = sys.argv[1], sys.argv[2]
def rest(b):  # what follows the first framed block: magic, version, u64 length, payload, crc32
    n = struct.unpack_from('<Q', b, 8)[0]
    return b[16 + n + 4:]
ln = open(os.path.join(src, 'learner.ckpt'), 'rb').read()
pl = open(os.path.join(src, 'planner.ckpt'), 'rb').read()
for name, sel, body in [('lower', 0, rest(ln)), ('ql', 1, rest(pl)), ('learner', 2, ln), ('planner', 3, pl)]:
    open(os.path.join(out, name), 'wb').write(bytes([sel]) + body)
PY
  rm -rf "$d"
}
seed_config() {
  local c=$fz/corpus/fuzz_config
  [ -d "$c" ] && return 0
  mkdir -p "$c"
  for f in "$here"/config/*.ini "$here"/config/experiments/*.ini; do
    [ -f "$f" ] && { cat "$f"; printf '\0sim.step_s=0.001\0servo.k_deg=nan\0[x]=1'; } >"$c/$(basename "$f")"
  done
}
seed_nodes() {
  local c=$fz/corpus/fuzz_nodes
  [ -d "$c" ] && return 0
  mkdir -p "$c"
  # an empty input runs the stack's own first trial; a few records of each type
  : >"$c/empty"
  local k
  for k in 0 1 2 3 4 5 6; do printf "\\x0$k\\x40%064d" 0 >"$c/zero$k"; done
}
seed_can() { # servo-driven periods, an e-stop and its clear, garbage frames, a link cut
  local c=$fz/corpus/fuzz_can
  [ -d "$c" ] && return 0
  mkdir -p "$c"
  : >"$c/empty"
  printf '\x00\x1f\x03\x80\x80\x80\x80\x00\x1f\x03\x81\x00\x7f\x00' >"$c/periods"
  printf '\x00\x1f\x03\x80\x80\x80\x80\x06\x02\x00\x1f\x03\x90\x00\x70\x00\x06\x04\x00\x1f\x00\x80\x80\x80\x80' >"$c/estop"
  printf '\x00\x10\x03\x80\x80\x80\x80\x03\x10\x08\x01\x02\x03\x04\x05\x06\x07\x08\x04\x00\x00\x80\x80\x00\x01\x00\x00\x02\x00' >"$c/frames"
  printf '\x00\x10\x03\x80\x80\x80\x80\x07\x00\x02\x3f\x07\x01\x06\x05\x0b\xa5' >"$c/link"
}
seed_lcm() { # one real message of each type (from a 2-trial hrl-train log), cut and whole
  local c=$fz/corpus/fuzz_lcm d
  [ -d "$c" ] && return 0
  mkdir -p "$c"
  d=$(mktemp -d)
  "$here/build/bin/hrl-train" -q -s 1 -o "$d" --set run.max_trials=2 >/dev/null
  python3 - "$d/log.lcm" "$c" "$fz/corpus/fuzz_report" <<'PY'
import struct, sys, os
log, out, rep = sys.argv[1], sys.argv[2], sys.argv[3]
types = {'ACTOR_OUTPUT': 0, 'CAN_STATUS': 1, 'JOINT_COMMAND': 2, 'LEARNER_STATUS': 3, 'LOWER_EVENT': 4,
         'OPERATOR': 5, 'ROBOT_STATE': 6, 'SERVO_STATUS': 7, 'SIM_STATUS': 8, 'SUBGOAL': 9, 'TRIAL': 10}
b = open(log, 'rb').read()
o, seen, n = 0, {}, 0
while o + 28 <= len(b):
    sync, ev, ts, cl, dl = struct.unpack_from('>IQQII', b, o)
    if sync != 0xEDA1DA01: break
    ch = b[o + 28:o + 28 + cl].decode(errors='replace'); data = b[o + 28 + cl:o + 28 + cl + dl]
    o += 28 + cl + dl; n += 1
    if ch in types and seen.get(ch, 0) < 2:
        seen[ch] = seen.get(ch, 0) + 1
        open(os.path.join(out, '%s.%d' % (ch, seen[ch])), 'wb').write(bytes([types[ch]]) + data)
    if o > 60000 and len(seen) >= 6: break
os.makedirs(rep, exist_ok=True)
open(os.path.join(rep, 'head'), 'wb').write(b[:o])
open(os.path.join(rep, 'cut'), 'wb').write(b[:o - 3])
PY
  rm -rf "$d"
}
fail=0
for t in "$@"; do
  case $t in
  fuzz_ckpt) seed_ckpt ;; fuzz_config) seed_config ;; fuzz_nodes) seed_nodes ;; fuzz_can) seed_can ;;
  fuzz_lcm | fuzz_report) seed_lcm ;;
  esac
  mkdir -p "$fz/corpus/$t"
  # the checked-in seeds (tests/fuzz/corpus/TARGET): cases found by hand, kept in every corpus
  for f in "$here/tests/fuzz/corpus/$t"/*; do if [ -f "$f" ]; then cp -n "$f" "$fz/corpus/$t"/; fi; done
  mkdir -p "$fz/crash-$t"
  out=$fz/$t.log
  set +e
  # fuzz_ckpt's seeds are whole checkpoints (16-40 kB): its inputs must be able to hold them
  case $t in fuzz_ckpt | fuzz_report) maxlen=65536 ;; fuzz_config) maxlen=16384 ;; *) maxlen=4096 ;; esac
  (cd "$fz/crash-$t" && "$fz/$t" -max_total_time="$secs" -timeout=20 -rss_limit_mb=2048 -max_len=$maxlen \
    -print_final_stats=1 "$fz/corpus/$t" >"$out" 2>&1)
  rc=$?
  set -e
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out")
  cov=$(grep -o 'cov: [0-9]*' "$out" | tail -n 1 || true)
  ft=$(grep -o 'ft: [0-9]*' "$out" | tail -n 1 || true)
  echo "$t: ${secs} s, ${runs:-?} runs, ${cov:-cov: ?}, ${ft:-ft: ?}, corpus $(ls "$fz/corpus/$t" | wc -l), exit $rc"
  if [ $rc -ne 0 ]; then
    fail=1
    grep -m 3 -E "ERROR|runtime error|bad JOINT_COMMAND|SUMMARY" "$out" || tail -n 5 "$out"
  fi
done
exit $fail
