#!/usr/bin/env bash
# Starts lcm-spy with the project's message classes (build/hrl_types.jar) on an LCM network, so
# every channel shows decoded as its hrl type. `make spy` runs this.
# Usage: tools/spy.sh [--join RUN_DIR|PID | --replay LOG [--loop] [--speed S]] [--print-network] [-h]
#   --join RUN_DIR   the network of the stack that scripts/run-sim.sh runs for that run folder (its
#                    RUN_DIR/stack.pid); --join PID: the network of that process. Named exactly:
#                    nothing is guessed from process names ($HRL_STACK_PID: --join PID, but never
#                    for a replay)
#   --replay LOG     play LOG (lcm-logplayer) into a new private network of its own, with lcm-spy;
#                    never into a running stack's network, never on the host's (HRL_NETNS=host)
#   --print-network  say which network would be used, and exit
#   neither: HRL_NETNS=host the machine's own network (the robot's); inside a private network
#   already (scripts/netns-run.sh) that one; otherwise a new, empty private network
#   LCM_URL=URL      LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd) # not cd: relative --replay and --join paths are the caller's
JAR=${HRL_TYPES_JAR:-$root/build/hrl_types.jar}
LCMJAR=/usr/share/java/lcm.jar
CHARTJAR=/usr/share/java/jchart2d.jar

usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; }
die() { echo "spy.sh: $*" >&2; exit 1; }
replay="" loop=0 speed=1 join="" print=0
while [ $# -gt 0 ]; do
  case "$1" in
    --replay) replay=${2:?--replay needs a log file}; shift 2 ;;
    --loop) loop=1; shift ;;
    --speed) speed=${2:?--speed needs a number}; shift 2 ;;
    --join) join=${2:?--join needs a run folder or a process id}; shift 2 ;;
    --print-network) print=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see -h)" ;;
  esac
done
[ -z "$replay" ] || [ -z "$join" ] || die "--replay goes into a network of its own: not with --join"
# $HRL_STACK_PID names a stack to join, never a place for a replay
[ "${HRL_SPY_INNER:-0}" = 1 ] || [ -n "$replay" ] || join=${join:-${HRL_STACK_PID:-}}
[ -z "$replay" ] || [ "${HRL_NETNS:-private}" != host ] || [ "${HRL_SPY_INNER:-0}" = 1 ] ||
  die "--replay is never played on the host's network (HRL_NETNS=host): it would reach the robot's stack"
if [ -n "$replay" ]; then
  [ -f "$replay" ] && [ -r "$replay" ] || die "cannot read log $replay"
  replay=$(realpath "$replay")
fi

# --join: a run folder (its stack.pid, written by scripts/run-sim.sh while the stack runs) or a pid
pid=""
if [ -n "$join" ] && [ "${HRL_SPY_INNER:-0}" != 1 ]; then
  if [[ $join =~ ^[0-9]+$ ]]; then
    pid=$join
  else
    [ -d "$join" ] || die "--join $join: no such run folder (or give a process id)"
    [ -f "$join/stack.pid" ] || die "--join $join: no stack.pid there: its stack is not running (or was not started by scripts/run-sim.sh)"
    pid=$(cat "$join/stack.pid")
    [[ $pid =~ ^[0-9]+$ ]] || die "--join $join: stack.pid holds '$pid', not a pid"
    # a pid left from a stack that ended may since belong to another process
    tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null | grep -q "run-sim.sh" ||
      die "--join $join: process $pid of its stack.pid is not that run's run-sim.sh (the stack has ended)"
    # each simulated stack has its own LCM URL (run-sim.sh writes it): listen on that one
    [ -n "${LCM_URL:-}" ] || [ ! -r "$join/lcm_url" ] || export LCM_URL="$(cat "$join/lcm_url")"
  fi
  [ -d "/proc/$pid" ] || die "--join: no process $pid"
fi

if [ "$print" = 1 ]; then
  if [ -n "$replay" ]; then echo "a new private network, replaying $replay"
  elif [ -n "$pid" ]; then echo "the network of process $pid ($(cat "/proc/$pid/comm"))"
  elif [ "${HRL_NETNS:-private}" = host ]; then echo "this machine's network"
  elif [ "${HRL_IN_NETNS:-0}" = 1 ]; then echo "this private network"
  else echo "a new private network (empty)"; fi
  exit 0
fi

missing=()
[ -f "$JAR" ] || { echo "spy.sh: $JAR is missing: run make first" >&2; exit 1; }
for f in "$LCMJAR" "$CHARTJAR"; do [ -f "$f" ] || missing+=("$f"); done
command -v java >/dev/null || missing+=("java")
if [ ${#missing[@]} -gt 0 ]; then
  echo "spy.sh: missing ${missing[*]} (scripts/install-deps.sh installs liblcm-java, libjchart2d-java, default-jre)" >&2
  exit 1
fi
if [ -z "${DISPLAY:-}" ]; then
  echo "spy.sh: no DISPLAY: lcm-spy is a window (use ssh -X, or Xvfb as in tests/integration/tools_spy_screenshot.sh)" >&2
  exit 1
fi

# --- pick the network: a new private one for a replay, the named stack's, the host's, or this one
if [ "${HRL_SPY_INNER:-0}" != 1 ]; then
  args=()
  [ "$loop" = 1 ] && args+=(--loop)
  if [ -n "$replay" ]; then
    echo "spy.sh: lcm-spy in a new private network, replaying $replay"
    # a new namespace even when this one is already private (HRL_IN_NETNS): it may be a stack's
    exec env -u HRL_IN_NETNS HRL_NETNS=private "$root/scripts/netns-run.sh" env HRL_SPY_INNER=1 "$0" --replay "$replay" --speed "$speed" "${args[@]}"
  fi
  if [ -n "$pid" ]; then
    ns=(--net)
    # the stack's namespace may sit in a user namespace of its own (unshare -r, when not root)
    [ "$(readlink "/proc/$pid/ns/user")" != "$(readlink /proc/self/ns/user)" ] && ns=(--user --net --preserve-credentials)
    echo "spy.sh: joining the network of process $pid ($(cat "/proc/$pid/comm"))"
    exec nsenter --target "$pid" "${ns[@]}" env HRL_SPY_INNER=1 "$0"
  fi
  if [ "${HRL_NETNS:-private}" != host ] && [ "${HRL_IN_NETNS:-0}" != 1 ]; then
    echo "spy.sh: lcm-spy in a new, empty private network (--join RUN_DIR for a running stack, --replay LOG for a log)"
    exec "$root/scripts/netns-run.sh" env HRL_SPY_INNER=1 "$0"
  fi
fi

URL=${LCM_URL:-${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}}
player=""
if [ -n "$replay" ]; then
  ( sleep 3  # lcm-spy's window and subscription first
    while :; do lcm-logplayer -s "$speed" "$replay" -l "$URL" >/dev/null || exit 1; [ "$loop" = 1 ] || exit 0; done ) &
  player=$!
  trap 'kill "$player" 2>/dev/null || true; wait 2>/dev/null || true' EXIT
fi
# Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 9 and later refuse, so Java runs here
# directly. lcm-spy finds message classes by scanning $CLASSPATH (lcm.util.ClassDiscoverer).
echo "spy.sh: lcm-spy on $URL with $(basename "$JAR")"
CLASSPATH="$JAR" java -Djava.net.preferIPv4Stack=true -Xmx256m \
  -cp "$LCMJAR:$CHARTJAR" lcm.spy.Spy --lcm-url="$URL"
