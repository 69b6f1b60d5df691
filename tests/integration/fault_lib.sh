# Shared by fault_garbage.sh and fault_flood.sh: the lockstep stack (run-sim.sh, seed 3) on the
# shared default URL while build/tests/fault_garbage sends its messages and watches the servo's
# commands. Source it after setting `here` (the tree) and `work` (a folder), then
#   fault_run TRIALS WATCHER_ARGS...
# which leaves rc (the stack's exit, 124 when it hung), wrc (the watcher's), line (the watcher's
# summary), elapsed (s) and the run in $work/run; get KEY reads KEY=N from the summary.

# the stack on the shared default URL, where the garbage tool talks (run-sim.sh would otherwise
# give it its own, derived from its session)
export LCM_URL=udpm://239.255.76.67:7667?ttl=0

fault_run() {
  local trials=$1 tool=$here/build/tests/fault_garbage wpid t0
  shift
  [ -x "$tool" ] || { echo "FAIL: $tool missing (make unit-tests)"; exit 1; }
  "$tool" --watch 600 "$@" >"$work/watch.out" 2>"$work/watch.err" &
  wpid=$!
  t0=$(date +%s)
  set +e
  timeout 300 "$here/scripts/run-sim.sh" -s 3 -o "$work/run" --set run.max_trials="$trials" --no-report \
    >"$work/stack.out" 2>&1
  rc=$?
  set -e
  elapsed=$(($(date +%s) - t0 + 1))
  sleep 0.5
  kill -TERM $wpid 2>/dev/null || true
  set +e; wait $wpid; wrc=$?; set -e
  line=$(cat "$work/watch.out")
  echo "stack exit $rc; $line"
}
get() { sed -n "s/.* $1=\([0-9]*\).*/\1/p" <<<" $line"; }
