#!/bin/sh
# Unpack arm64 packages that cannot be installed beside their amd64 twins (a -dev package
# whose headers differ per architecture, or one that drags in an arm64 daemon) into a
# folder of the build, for the aarch64 cross build only: -I/-L point there, nothing is
# installed. Idempotent: one stamp per package.
# Usage: tools/arm_sysroot.sh PKG...      (folder: $ARM_SYSROOT, default build/sysroot-arm)
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
dest=${ARM_SYSROOT:-$root/build/sysroot-arm}
mkdir -p "$dest/.stamps" "$dest/.debs"
for p in "$@"; do
  [ -f "$dest/.stamps/$p" ] && continue
  rm -f "$dest/.debs/${p}_"*_arm64.deb
  if ! (cd "$dest/.debs" && apt-get download -q "$p:arm64" >/dev/null 2>&1); then
    # A fresh machine may not know arm64 yet, or have stale lists.
    if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
    dpkg --print-foreign-architectures | grep -qx arm64 || $SUDO dpkg --add-architecture arm64
    $SUDO apt-get update -q >&2
    (cd "$dest/.debs" && apt-get download -q "$p:arm64" >&2) ||
      { echo "arm_sysroot.sh: cannot download $p:arm64" >&2; exit 1; }
  fi
  dpkg-deb -x "$dest/.debs/${p}_"*_arm64.deb "$dest"
  touch "$dest/.stamps/$p"
done
