#!/usr/bin/env bash
# Builds the VM test's initramfs (gzip cpio): busybox-static, the project's binaries and the shared
# libraries they need (from ldd), iproute2's ip (busybox's cannot make a vxcan pair), candump and
# lcm-logger, the config, the kernel modules the test needs with their dependencies in load order,
# and tests/vm/guest-init.sh as /init.
# For the trial through the whole robot stack also bash, scripts/run-robot.sh and its library,
# hrl-learner, hrl-planner, hrl-ctl, and the checkpoints to resume from (CKPT_DIR, as /hrl/ckpt).
# Usage: tests/vm/build-initramfs.sh KERNEL_DIR OUT.cpio.gz [CKPT_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
kdir=${1:?usage: build-initramfs.sh KERNEL_DIR OUT}; out=${2:?usage: build-initramfs.sh KERNEL_DIR OUT}
ckpt=${3:-}
root=$(mktemp -d); trap 'rm -rf "$root"' EXIT
mkdir -p "$root"/{bin,sbin,usr/bin,usr/sbin,proc,sys,dev,tmp,out,modules,hrl/bin,etc}

busybox=$(command -v busybox)
if ldd "$busybox" >/dev/null 2>&1; then echo "build-initramfs: $busybox is not static (install busybox-static)" >&2; exit 1; fi
cp "$busybox" "$root/bin/busybox"
ln -s busybox "$root/bin/sh"   # /init runs before busybox --install

bins=(build/bin/hrl-can build/bin/hrl-vrobot build/bin/hrl-servo build/tests/can_vmtool
      build/bin/hrl-learner build/bin/hrl-planner build/bin/hrl-ctl)
tools=("$(command -v candump)" "$(command -v lcm-logger)" "$(readlink -f "$(command -v ip)")"
       "$(readlink -f "$(command -v bash)")" "$(readlink -f "$(command -v chrt)")"
       "$(readlink -f "$(command -v taskset)")" "$(readlink -f "$(command -v setsid)")")
for b in "${bins[@]}"; do [ -x "$b" ] || { echo "build-initramfs: $b not built" >&2; exit 1; }; cp "$b" "$root/hrl/bin/"; done
cp "${tools[0]}" "${tools[1]}" "$root/usr/bin/"
cp "${tools[2]}" "$root/hrl/bin/ip-full"   # a name busybox --install leaves alone
cp "${tools[3]}" "$root/hrl/bin/bash"      # run-robot.sh is bash, busybox's sh is not
for t in chrt taskset setsid; do cp "$(readlink -f "$(command -v $t)")" "$root/hrl/bin/"; done # util-linux's
mkdir -p "$root/hrl/scripts/lib"
cp scripts/run-robot.sh "$root/hrl/scripts/"
cp scripts/lib/stack-config.sh "$root/hrl/scripts/lib/"
if [ -n "$ckpt" ]; then
  mkdir -p "$root/hrl/ckpt"
  cp "$ckpt"/learner.ckpt "$ckpt"/planner.ckpt "$root/hrl/ckpt/"
fi
# every library at the path ldd names, so the loader finds it as on the host
for f in "${bins[@]}" "${tools[@]}"; do
  ldd "$f" | awk '/=> \// {print $3} /^\t\/.*ld-linux/ {print $1}'
done | sort -u | while read -r lib; do
  mkdir -p "$root$(dirname "$lib")"
  cp -L "$lib" "$root$lib"
done
cp -r config "$root/hrl/config"
echo "root:x:0:0:root:/:/bin/sh" >"$root/etc/passwd"

# modules: the wanted ones and what they depend on (the .modinfo depends= field), in load order
kver=$(ls "$kdir/lib/modules" | head -1)
mroot="$kdir/lib/modules/$kver/kernel"
declare -A path seen
while read -r p; do n=$(basename "$p" .ko); path[$n]=$p; path[${n//-/_}]=$p; done < <(find "$mroot" -name '*.ko')
order=()
add() {
  local n=$1 p=${path[$1]:-}
  [ -n "$p" ] || { echo "build-initramfs: no module $1 in $kver" >&2; exit 1; }
  [ -z "${seen[$n]:-}" ] || return 0
  seen[$n]=1
  local deps
  deps=$(objcopy -O binary --only-section=.modinfo "$p" /dev/stdout | tr '\0' '\n' | sed -n 's/^depends=//p' | tr ',' ' ')
  for d in $deps; do add "$d"; done
  order+=("$(basename "$p" .ko)")
  cp "$p" "$root/modules/"
}
for m in virtio_pci virtio_blk can can-raw can-dev vcan vxcan; do add "$m"; done
printf '%s\n' "${order[@]}" >"$root/modules/order"

cp tests/vm/guest-init.sh "$root/init"
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet) | gzip -1 >"$out"
echo "build-initramfs: $out ($(du -h "$out" | cut -f1); modules: ${order[*]})" >&2
