#!/usr/bin/env bash
# Installs every Debian package the project needs, idempotently, and says what it installed.
# Usage: scripts/install-deps.sh [--check] [--no-vm] [--with-slurm] [-h]
#   --check    only report what is missing (exit 1 if anything is), install nothing
#   --no-vm    leave out the packages of the SocketCAN VM test (qemu, busybox, cpio), which are
#              otherwise installed too
#   --with-slurm  add Slurm and munge (slurm-wlm, munge) for make test-slurm's one-node cluster;
#              not installed otherwise. On a machine whose init starts services (systemd), the
#              packages' own munge and slurmd services may start; make test-slurm never uses them.
#   Installing needs root or sudo; an unknown option is refused (exit 2).
set -euo pipefail

BUILD_PKGS=(
  build-essential pkg-config
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev
  libode-dev libeigen3-dev check libsubunit-dev libinih-dev
  default-jdk-headless
  gnuplot-nox can-utils iproute2 util-linux
)
VM_PKGS=(qemu-system-x86 busybox-static cpio)
BENCH_PKGS=(rt-tests stress-ng valgrind time) # time: /usr/bin/time in bench/train_speed.sh
# lcm-spy needs a full (not headless) Java runtime and jchart2d; its screenshot test Xvfb, xwd,
# xwininfo, xdotool and ImageMagick's convert (tools/, tests/integration/tools_spy_screenshot.sh);
# hrl-view GTK 3 and cairo (tools/view/, tests/integration/view_screenshot.sh); systemd-analyze the
# robot's units (deploy/, tests/integration/install_tree.sh)
TOOLS_PKGS=(default-jre libjchart2d-java xvfb x11-apps x11-utils xdotool imagemagick libgtk-3-dev systemd)
# make test-slurm (tests/slurm/test_slurm.sh): a one-node cluster of its own, only with --with-slurm
SLURM_PKGS=(slurm-wlm munge)

check_only=0 vm=1 slurm=0
for a in "$@"; do
  case "$a" in
    --check) check_only=1 ;;
    --no-vm) vm=0 ;;
    --with-slurm) slurm=1 ;;
    -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; exit 0 ;;
    *) echo "install-deps: unknown option '$a' (see -h)" >&2; exit 2 ;;
  esac
done
want=("${BUILD_PKGS[@]}" "${BENCH_PKGS[@]}" "${TOOLS_PKGS[@]}")
[ $vm -eq 0 ] || want+=("${VM_PKGS[@]}")
[ $slurm -eq 0 ] || want+=("${SLURM_PKGS[@]}")

missing=()
for p in "${want[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#want[@]} packages present"
  exit 0
fi
if [ $check_only -eq 1 ]; then
  echo "install-deps: missing: ${missing[*]}"
  exit 1
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: installed ${missing[*]}"
