#!/usr/bin/env bash
# Starts lcm-spy with the project's message classes (build/hrl_types.jar) on the stack's LCM
# network, so every channel shows decoded as its hrl type. `make spy` runs this.
# Usage: tools/spy.sh [--replay LOG [--loop] [--speed S]] [--join PID] [-h]
#   LCM_URL=URL      LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
#   HRL_NETNS=host   use this machine's own network (the robot's, on hardware)
#   otherwise the private network of the running stack: --join PID, $HRL_STACK_PID, or the newest
#   hrl-servo / hrl-sim / hrl-learner / hrl-planner / hrl-can process; with none
#   running, a new private network (scripts/netns-run.sh), where --replay LOG plays a log into it
set -euo pipefail
cd "$(dirname "$0")/.."
JAR=${HRL_TYPES_JAR:-$PWD/build/hrl_types.jar}
LCMJAR=/usr/share/java/lcm.jar
CHARTJAR=/usr/share/java/jchart2d.jar

usage() { sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; }
replay="" loop=0 speed=1 join=""
while [ $# -gt 0 ]; do
  case "$1" in
    --replay) replay=${2:?--replay needs a log file}; shift 2 ;;
    --loop) loop=1; shift ;;
    --speed) speed=${2:?--speed needs a number}; shift 2 ;;
    --join) join=${2:?--join needs a process id}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "spy.sh: unknown argument '$1' (see -h)" >&2; exit 1 ;;
  esac
done
[ -z "$replay" ] || [ -r "$replay" ] || { echo "spy.sh: cannot read log $replay" >&2; exit 1; }
[ -z "$replay" ] || replay=$(realpath "$replay")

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

# --- pick the network: host, the running stack's private one, or a new private one --------------
if [ "${HRL_SPY_INNER:-0}" != 1 ] && [ "${HRL_IN_NETNS:-0}" != 1 ] && [ "${HRL_NETNS:-private}" != host ]; then
  pid=${join:-${HRL_STACK_PID:-}}
  if [ -z "$pid" ]; then
    for name in hrl-servo hrl-sim hrl-learner hrl-planner hrl-can; do
      pid=$(pgrep -n -x "$name" || true)
      [ -n "$pid" ] && break
    done
  fi
  args=()
  [ -n "$replay" ] && args+=(--replay "$replay" --speed "$speed")
  [ "$loop" = 1 ] && args+=(--loop)
  if [ -n "$pid" ]; then
    [ -d "/proc/$pid" ] || { echo "spy.sh: no process $pid to join" >&2; exit 1; }
    ns=(--net)
    # the stack's namespace may sit in a user namespace of its own (unshare -r, when not root)
    [ "$(readlink "/proc/$pid/ns/user")" != "$(readlink /proc/self/ns/user)" ] && ns=(--user --net --preserve-credentials)
    echo "spy.sh: joining the network of process $pid ($(cat "/proc/$pid/comm"))"
    exec nsenter --target "$pid" "${ns[@]}" env HRL_SPY_INNER=1 "$0" "${args[@]}"
  fi
  echo "spy.sh: no stack running: lcm-spy in a new private network${replay:+, replaying $replay}"
  exec scripts/netns-run.sh env HRL_SPY_INNER=1 "$0" "${args[@]}"
fi

URL=${LCM_URL:-${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}}
player=""
if [ -n "$replay" ]; then
  ( sleep 3  # lcm-spy's window and subscription first
    while :; do lcm-logplayer -s "$speed" "$replay" -l "$URL" >/dev/null || exit 1; [ "$loop" = 1 ] || exit 0; done ) &
  player=$!
  trap '[ -n "$player" ] && kill "$player" 2>/dev/null; wait 2>/dev/null || true' EXIT
fi
# Debian's /usr/bin/lcm-spy passes -Xincgc, which Java 9 and later refuse, so Java runs here
# directly. lcm-spy finds message classes by scanning $CLASSPATH (lcm.util.ClassDiscoverer).
echo "spy.sh: lcm-spy on $URL with $(basename "$JAR")"
CLASSPATH="$JAR" java -Djava.net.preferIPv4Stack=true -Xmx256m \
  -cp "$LCMJAR:$CHARTJAR" lcm.spy.Spy --lcm-url="$URL"
