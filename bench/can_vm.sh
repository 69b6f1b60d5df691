#!/usr/bin/env bash
# make bench: the VM figures of the real SocketCAN path (command-to-bus and bus-to-state latency
# p50/p99, the watchdog's time to zero torque on the bus), from a run of the VM test. TCG emulation:
# the figures describe that VM, not the host. Skips when the VM test skips.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(tests/vm/can_vm.sh 2>&1) || { echo "$out" | tail -20; exit 1; }
echo "$out" | grep -E 'SKIP|latency|time to zero|watchdog after|VM ran|candump log|LCM log' | sed 's/^vm: //'
