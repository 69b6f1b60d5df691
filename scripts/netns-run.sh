#!/usr/bin/env bash
# Runs a command inside a private network namespace: only a loopback interface, up, with the
# multicast range routed on it. LCM's udpm:// traffic of tests, benchmarks and demos stays there and
# never reaches the machine's own network.
# Usage: scripts/netns-run.sh COMMAND [ARGS...]
#   HRL_NETNS=host  run COMMAND directly on the machine's network (real hardware only)
set -euo pipefail

if [ $# -eq 0 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; exit $(( $# == 0 ? 2 : 0 ))
fi

if [ "${HRL_NETNS:-private}" = "host" ]; then
  exec "$@"
fi

if [ "${HRL_IN_NETNS:-0}" = "1" ]; then
  exec "$@"   # already inside one (nested call from a script we started)
fi

# unshare -r maps us to root in a new user namespace, so no privilege is needed; -n gives the new
# network namespace. When user namespaces are off but we are root, -n alone works.
flags=(-n)
[ "$(id -u)" -ne 0 ] && flags=(-r -n)
exec unshare "${flags[@]}" env HRL_IN_NETNS=1 bash -c '
  set -e
  ip link set lo up
  ip route add 224.0.0.0/4 dev lo
  # refuse to run if anything but lo exists: the guarantee is that multicast cannot leave
  if ip -o link show | grep -v ": lo:" | grep -q .; then
    echo "netns-run: unexpected interface in the private namespace" >&2; exit 1
  fi
  exec "$@"
' netns-run "$@"
