#!/usr/bin/env bash
# Benchmark of hrl-servo's 1 kHz clocked loop inside the private network (make bench wraps it in
# scripts/netns-run.sh): wake-up latency p50/p99/max and overruns, idle and then with both cores
# loaded (stress-ng --cpu 2), each beside cyclictest run the same way (SCHED_FIFO at the same
# priority, 1 ms interval), printed as the ratio servo p99 / cyclictest p99; plus the state-to-
# command latency through LCM measured by servo_peer, in clocked and in lockstep mode.
# Figures only, no assertion on time. SERVO_BENCH_S=5 for a short run (default 30 s per phase).
set -euo pipefail
cd "$(dirname "$0")/.."
[ "${HRL_IN_NETNS:-0}" = 1 ] || { echo "run me through scripts/netns-run.sh" >&2; exit 1; }
S=${SERVO_BENCH_S:-30}
PRIO=${SERVO_BENCH_PRIO:-80}
for t in cyclictest stress-ng; do
  command -v $t >/dev/null || { echo "servo_latency: $t missing (scripts/install-deps.sh)"; exit 1; }
done
tmp=$(mktemp -d); pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"; }
trap cleanup EXIT
field() { sed -n "s/.* $1 \([-0-9.]*\).*/\1/p" "$2" | head -1; }
# the peer (the plant) runs SCHED_FIFO just below the servo when that is allowed, so that under
# load it is the servo, not a starved state source, that is measured
peer_rt=(); chrt -f $((PRIO - 10)) true 2>/dev/null && peer_rt=(chrt -f $((PRIO - 10)))

# cyclictest's histogram (1 us bins to 20 ms, overflows beyond) -> "p50 p99 max"
cyclic_stats() {
  awk '/^[0-9]+[ \t]+[0-9]+/ { c[$1 + 0] += $2; n += $2 }
       /Histogram Overflows/ { split($0, a, ":"); o = a[2] + 0; n += o }
       /Max Latencies/ { split($0, a, ":"); mx = a[2] + 0 }
       END { if (n == 0) { print "0 0 0"; exit }
             r50 = n * 0.50; r99 = n * 0.99; cum = 0; p50 = -1; p99 = -1
             for (i = 0; i < 20000; i++) { cum += c[i]
               if (p50 < 0 && cum >= r50) p50 = i; if (p99 < 0 && cum >= r99) p99 = i }
             if (p50 < 0) p50 = mx; if (p99 < 0) p99 = mx; print p50, p99, mx }' "$1"
}

declare -A R
phase() { # name
  local name=$1
  build/bin/hrl-servo --mode clocked --realtime --priority $PRIO >"$tmp/servo.$name" 2>"$tmp/servo.err.$name" &
  local sv=$!; pids+=($sv)
  "${peer_rt[@]}" build/tests/servo_peer --mode clocked --rate 1000 --states $((S * 1000)) \
    --tag peer --kill $sv >"$tmp/peer.$name" 2>"$tmp/peer.err.$name" || true
  wait $sv || true
  cyclictest -q -m -p $PRIO -i 1000 -t 1 -D ${S}s -h 20000 >"$tmp/cyc.$name" 2>"$tmp/cyc.err.$name" || true
  read -r c50 c99 cmax < <(cyclic_stats "$tmp/cyc.$name")
  local f="$tmp/servo.$name"
  R[$name]="$(field periods "$f") $(field overruns "$f") $(field missed "$f") $(field p50 "$f") \
$(field p99 "$f") $(field max "$f") $c50 $c99 $cmax $(field p50 "$tmp/peer.$name") \
$(field p99 "$tmp/peer.$name") $(field fifo "$f") $(field states_answered "$tmp/peer.$name")"
  grep -h "warning" "$tmp/servo.err.$name" | head -1 || true
}

echo "servo_latency: ${S} s per phase, SCHED_FIFO priority $PRIO, 1 kHz; peer: ${peer_rt[*]:-SCHED_OTHER}"
phase idle
stress-ng --cpu 2 --timeout $((2 * S + 30))s >/dev/null 2>&1 &
pids+=($!); stress=$!
sleep 1
phase loaded
kill $stress 2>/dev/null || true; wait $stress 2>/dev/null || true

# lockstep: the pure round trip ROBOT_STATE -> JOINT_COMMAND (learner answered at once on 10th ticks)
build/bin/hrl-servo --mode lockstep >"$tmp/servo.ls" 2>&1 &
sv=$!; pids+=($sv)
ticks=$(( S * 200 + 1 ))
build/tests/servo_peer --mode lockstep --trials 5 --ticks $ticks --holdoff-ms 0 --tag peer \
  >"$tmp/peer.ls" 2>&1 || true
wait $sv || true

printf '\n%-7s %8s %8s %6s | %-22s | %-22s | %6s | %-17s\n' phase periods overruns missed \
  "servo wake p50/p99/max" "cyclictest p50/p99/max" "p99 x" "state->cmd p50/p99"
for name in idle loaded; do
  read -r per ovr mis s50 s99 smax c50 c99 cmax l50 l99 fifo ans <<<"${R[$name]}"
  ratio=$(awk -v a="${s99:-0}" -v b="${c99:-0}" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "n/a" }')
  printf '%-7s %8s %8s %6s | %6s %6s %8s us | %6s %6s %8s us | %6s | %6s %6s us\n' $name "$per" "$ovr" \
    "$mis" "$s50" "$s99" "$smax" "$c50" "$c99" "$cmax" "$ratio" "$l50" "$l99"
  [ "${fifo:-0}" = 1 ] || echo "  ($name: the servo ran without SCHED_FIFO; see the warning above)"
done
echo "lockstep state->cmd round trip: p50 $(field p50 "$tmp/peer.ls") us, p99 $(field p99 "$tmp/peer.ls") us," \
  "max $(field max "$tmp/peer.ls") us over $(field states_answered "$tmp/peer.ls") ticks"
echo "(clocked state->cmd includes waiting for the servo's next period: up to 1 ms by design)"
