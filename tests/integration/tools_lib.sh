# Shared by the tools_*.sh integration tests (sourced, not run): re-enter the private network,
# a temp folder, background processes stopped on exit, and pass/fail counting with the plain
# closing line "N passed, M failed".
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${HRL_IN_NETNS:-0}" != 1 ] && [ "${HRL_NETNS:-private}" != host ]; then
  exec scripts/netns-run.sh "$0" "$@"
fi
B=${B:-build/bin}
T=$(mktemp -d /tmp/hrl-tools-test.XXXXXX)
PIDS=()
PASSED=0
FAILED=0
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do wait "$p" 2>/dev/null || true; done
  if [ "${KEEP_TMP:-0}" = 1 ]; then echo "kept $T"; else rm -rf "$T"; fi
}
trap cleanup EXIT
ok() { PASSED=$((PASSED + 1)); echo "ok - $*"; }
fail() { FAILED=$((FAILED + 1)); echo "FAIL - $*"; }
# check "what" command...: passes when the command succeeds
check() { local what=$1; shift; if "$@"; then ok "$what"; else fail "$what"; fi; }
finish() {
  echo "$(basename "$0"): $PASSED passed, $FAILED failed"
  [ "$FAILED" -eq 0 ]
}
PRIO=""
chrt -f 20 true 2>/dev/null && PRIO="chrt -f 20"
# Receivers get a larger socket buffer than Linux's default (capped by net.core.rmem_max), so a
# busy machine delays the 2 kHz replay instead of dropping datagrams.
RX_URL="${HRL_TEST_LCM_URL:-udpm://239.255.76.67:7667?ttl=0}&recv_buf_size=2097152"
# Starts lcm-logger on FILE in the background and returns once it records: it has written the
# LCM_SELF_TEST probe that a throw-away hrl-ctl publishes on opening LCM.
start_logger() {
  # lcm-logger drops what does not fit its 30-message queue: on a busy machine it must not wait
  # for the CPU, so it runs SCHED_FIFO where allowed (root, as in CI), else as it is
  $PRIO lcm-logger --lcm-url="$RX_URL" -f "$1" >"$T/logger.out" 2>&1 &
  LOGGER_PID=$!
  PIDS+=("$LOGGER_PID")
  for _ in $(seq 100); do
    [ -e "$1" ] && "$B/hrl-ctl" status --wait 0 >/dev/null 2>&1 || true
    [ -s "$1" ] && return 0
    sleep 0.1
  done
  echo "lcm-logger did not start: $(cat "$T/logger.out")" >&2
  return 1
}
# Waits until a live hrl-report has subscribed (it says "listening on" once it has).
wait_listening() {
  for _ in $(seq 100); do grep -q "listening on" "$1" 2>/dev/null && return 0; sleep 0.1; done
  echo "hrl-report --live did not start: $(cat "$1")" >&2
  return 1
}
stop_logger() {
  sleep 0.3
  kill -INT "$LOGGER_PID"
  wait "$LOGGER_PID" || true
}
