#!/bin/sh
# Run one build's tests: every tests/test_* binary in BUILD/tests and every tests/it_*.sh
# script. Each prints a closing "N passed, N failed[, N skipped]" line; this sums them and
# closes with the same line for the whole suite. Exit 1 if anything failed or crashed.
# Usage: tests/run.sh BUILD_DIR      (MODE=arm runs the binaries under qemu-aarch64)
set -u
B=$1
MODE=${MODE:-host}
root=$(pwd)

if [ "$MODE" = arm ]; then
  RUNNER="qemu-aarch64 -L /usr/aarch64-linux-gnu"
  export QEMU_LD_PREFIX=/usr/aarch64-linux-gnu
  # The :arm64 libraries live in the multiarch folders, outside the -L prefix.
  export LD_LIBRARY_PATH=/usr/lib/aarch64-linux-gnu:/lib/aarch64-linux-gnu
  # libola and libprotobuf for arm64 are unpacked there (tools/arm_sysroot.sh, Makefile)
  LD_LIBRARY_PATH=$LD_LIBRARY_PATH:$root/build/sysroot-arm/usr/lib/aarch64-linux-gnu
  export GALLIUM_DRIVER=softpipe
  LUXBAKE="$root/build/host/bin/luxbake"
else
  RUNNER=""
  LUXBAKE="$root/$B/bin/luxbake"
  export GALLIUM_DRIVER=${GALLIUM_DRIVER:-llvmpipe}
fi
if [ "$MODE" = asan ]; then
  # Mesa and libmodbus keep internal allocations until exit; our own leaks still fail
  # through the suppression file naming only those libraries.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}
  export LSAN_OPTIONS="suppressions=$root/tests/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
fi
LUXPAINT="$RUNNER $root/$B/bin/luxpaint"
export LUXPAINT LUXBAKE RUNNER MODE
export LUX_ROOT="$root"
export LUX_SHARED=${LUX_SHARED:-$root/../shared}
export LUX_TMP=${LUX_TMP:-$(mktemp -d /tmp/luxtest.XXXXXX)}

tp=0; tf=0; ts=0; crashed=""
run_one() { # name, command...
  name=$1; shift
  out="$LUX_TMP/$(basename "$name").out"
  "$@" >"$out" 2>&1
  rc=$?
  last=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$out" | tail -n 1)
  if [ -z "$last" ]; then
    echo "CRASH $name (exit $rc, no closing line)"; tail -n 20 "$out"
    tf=$((tf + 1)); crashed="$crashed $name"; return
  fi
  p=$(echo "$last" | sed -E 's/^([0-9]+) passed.*/\1/')
  f=$(echo "$last" | sed -E 's/^[0-9]+ passed, ([0-9]+) failed.*/\1/')
  s=$(echo "$last" | sed -nE 's/.*, ([0-9]+) skipped.*/\1/p'); s=${s:-0}
  if [ "$f" -ne 0 ] || [ "$rc" -ne 0 ]; then
    echo "FAIL $name: $last (exit $rc)"; grep -vE '^[0-9]+ passed' "$out" | tail -n 40
    [ "$f" -eq 0 ] && f=1
  else
    echo "ok   $name: $last"
    grep -E 'skipped:' "$out" | sed 's/^/     /'
  fi
  tp=$((tp + p)); tf=$((tf + f)); ts=$((ts + s))
}

for t in "$B"/tests/test_*; do
  [ -x "$t" ] || continue
  # shellcheck disable=SC2086
  run_one "$MODE/$(basename "$t")" $RUNNER "$t"
done
for s in tests/it_*.sh; do
  [ -f "$s" ] || continue
  run_one "$MODE/$(basename "$s")" sh "$s"
done

echo "suite $MODE:"
echo "$tp passed, $tf failed, $ts skipped"
[ "$tf" -eq 0 ]
