#!/bin/sh
# Install the Debian packages luxpaint needs; idempotent: does nothing when all are present.
# Usage: tools/deps.sh [host|arm|test|bench|all]   (default: all; test = the browser set)
# Works as root or through sudo. Called by make when a stamp or a header is missing.
set -eu

what=${1:-all}

host_pkgs="build-essential pkg-config libembree-dev libassimp-dev libosmesa6-dev libmodbus-dev \
libinih-dev libpng-dev libzstd-dev zlib1g-dev mbpoll libwebsockets-dev python3 g++ ola libola-dev curl \
libjpeg62-turbo-dev"
# mbpoll: tests/it_rack.sh reads the rack; libwebsockets-dev, libjpeg62-turbo-dev: luxpaint
# serve (HTTP/WebSocket, JPEG frames); ola: olad for
# tests/it_ola.sh, curl reads it back
# the browser that tests serve's page (tests/browser_serve.py) and the report
# (tests/it_report.sh), and times serve (bench)
browser_pkgs="chromium chromium-driver python3-selenium python3-pil python3-websocket"
# python3-pil decodes serve's JPEG frames, python3-websocket is the tests' WebSocket client
arm_pkgs="gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user libmodbus-dev:arm64 \
libinih-dev:arm64 libpng-dev:arm64 libzstd-dev:arm64 zlib1g-dev:arm64 libosmesa6-dev:arm64 \
libc6:arm64 libwebsockets17:arm64 g++-aarch64-linux-gnu libjpeg62-turbo-dev:arm64 \
libssl-dev:arm64"   # libwebsockets-dev:arm64 and
# libola-dev:arm64 cannot sit beside their amd64 twins: tools/arm_sysroot.sh unpacks them
# (the Makefile's arm path); the arm64 libwebsockets.h includes OpenSSL's headers, whose
# opensslconf.h is per architecture: libssl-dev:arm64 (multi-arch) sits beside the amd64 one
bench_pkgs="python3-scipy python3-numpy gnuplot-nox mbpoll"
demo_pkgs="mbpoll ola curl"

case "$what" in
  host) pkgs="$host_pkgs" ;;
  demo) pkgs="$host_pkgs $demo_pkgs" ;;
  arm) pkgs="$arm_pkgs" ;;
  test) pkgs="$browser_pkgs" ;;
  bench) pkgs="$host_pkgs $bench_pkgs $browser_pkgs" ;;
  all) pkgs="$host_pkgs $arm_pkgs $bench_pkgs $browser_pkgs" ;;
  *) echo "deps.sh: unknown set '$what' (host|demo|arm|test|bench|all)" >&2; exit 1 ;;
esac

native=$(dpkg --print-architecture)
missing=""
for p in $pkgs; do
  # dpkg-query prints "install ok installed" only for a fully installed package. Once arm64
  # is a foreign architecture a bare name is ambiguous, so ask for the native one first;
  # architecture-independent packages answer only to the bare name.
  case "$p" in *:*) q=$p ;; *) q=$p:$native ;; esac
  st=$(dpkg-query -W -f='${Status}' "$q" 2>/dev/null) ||
    st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null) || st=""
  [ "$st" = "install ok installed" ] || missing="$missing $p"
done
[ -z "$missing" ] && exit 0

if [ "$(id -u)" -eq 0 ]; then SUDO=""; else
  command -v sudo >/dev/null 2>&1 || { echo "deps.sh: need root or sudo to install:$missing" >&2; exit 1; }
  SUDO="sudo"
fi

echo "deps.sh: installing:$missing" >&2
case "$missing" in
  *:arm64*)
    if ! dpkg --print-foreign-architectures | grep -qx arm64; then
      $SUDO dpkg --add-architecture arm64
    fi ;;
esac
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q >&2
# shellcheck disable=SC2086
$SUDO apt-get install -y -q --no-install-recommends $missing >&2
