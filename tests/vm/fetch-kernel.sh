#!/usr/bin/env bash
# Fetches the Debian kernel the VM test boots: the linux-image-<version>-amd64 that linux-image-amd64
# depends on in this machine's apt sources, downloaded with apt-get download (cached as a .deb) and
# unpacked with dpkg-deb -x. Prints the unpacked directory on stdout.
# Usage: tests/vm/fetch-kernel.sh DIR      (exit 2: the package cannot be had; the caller skips)
set -euo pipefail
dir=${1:?usage: fetch-kernel.sh DIR}
mkdir -p "$dir/cache"
dir=$(cd "$dir" && pwd)
pkg_name() { apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9].*-amd64\)$/\1/p' | head -1; }
pkg=$(pkg_name || true)
if [ -z "$pkg" ] && [ "$(id -u)" -eq 0 ]; then
  apt-get update -qq >/dev/null 2>&1 || true   # a machine whose package lists were never fetched
  pkg=$(pkg_name || true)
fi
[ -n "$pkg" ] || { echo "fetch-kernel: apt-cache knows no linux-image-amd64 (no package lists?)" >&2; exit 2; }
deb=$(ls "$dir/cache/${pkg}_"*.deb 2>/dev/null | head -1 || true)
if [ -z "$deb" ]; then
  (cd "$dir/cache" && apt-get download "$pkg" >/dev/null 2>"$dir/cache/download.err") || {
    echo "fetch-kernel: apt-get download $pkg failed: $(tail -1 "$dir/cache/download.err")" >&2; exit 2; }
  deb=$(ls "$dir/cache/${pkg}_"*.deb | head -1)
fi
out="$dir/kernel"
if [ ! -f "$out/.from" ] || [ "$(cat "$out/.from")" != "$(basename "$deb")" ]; then
  rm -rf "$out"; mkdir -p "$out"
  dpkg-deb -x "$deb" "$out"
  basename "$deb" >"$out/.from"
fi
echo "$out"
