#!/bin/sh
# DMX output through OLA: how fast a push can send whole universes to a real olad (started
# here as the tests start it, tools/ola_dummy.sh: Dummy output only, nothing on the
# network), at the default tick and at ticks far above what DMX512 can carry (44 Hz for a
# full universe on the wire), and what each frame costs (one SendDMX acknowledged by olad).
# Also the photometry loaders on every file of ../shared/photometry (time per file).
# Usage: bench/bench_dmx.sh BUILD_DIR
set -eu
B=$1
root=$(pwd)
. tools/ola_dummy.sh
out=bench/out/dmx
mkdir -p "$out"
echo "## DMX output through OLA"
echo
if ! ola_start || ! ola_patch_dummy 1; then
  echo "Skipped: ${ola_why:-could not patch the Dummy port}."
  echo
  ola_stop
  exit 0
fi
trap 'ola_stop' EXIT
. tests/room.sh
write_room "$out" 4 3 4 0.3 0.6
{
  printf '[venue]\nname = dmxbench\nmodel = room.obj\n[bake]\nspacing = 0.8\nrays = 8\nbounces = 0\n'
  for i in $(seq 1 64); do
    printf '[luminaire L%d]\ntype = isotropic\nposition = 2, 2.9, 2\nintensity = 100\n' "$i"
    printf 'universe = 1\naddress = %d\n' $((2 * i - 1))
    [ $((i % 2)) -eq 0 ] && printf 'address_fine = %d\n' $((2 * i))
  done
} >"$out/venue.ini"
"$B/bin/luxbake" "$out/venue.ini" -o "$out/venue.lpv" >/dev/null 2>&1
{ echo "[look]"; for i in $(seq 1 64); do echo "L$i = 0.$((i % 10))"; done; } >"$out/look.ini"
echo "64 luminaires on universe 1 (32 8-bit, 32 16-bit), a 2 s fade; \`frames\` are the"
echo "frames olad acknowledged, \`skipped\` those dropped to keep time."
echo
echo "| tick Hz | frames planned | frames sent | skipped | push ms | ms between frames |"
echo "|---:|---:|---:|---:|---:|---:|"
for tick in 25 44 200 1000; do
  "$B/bin/luxpaint" push "$out/look.ini" --venue "$out/venue.lpv" --to "ola://127.0.0.1:$ola_rpc/1" \
    --fade 2 --tick "$tick" >"$out/push.$tick" 2>&1 || true
  awk -v t="$tick" '$1 == "dmx_frames" {f = $2} $1 == "dmx_frames_planned" {p = $2}
    $1 == "dmx_frames_skipped" {s = $2} $1 == "dmx_time_ms" {ms = $2}
    END {printf "| %s | %s | %s | %s | %s | %.2f |\n", t, p, f, s, ms, f ? ms / f : 0}' "$out/push.$tick"
done
echo
echo "Command: \`bench/bench_dmx.sh build/host\` (olad $(olad --version 2>&1 | head -n 1 | awk '{print $NF}'))."
echo
echo "## Photometry loaders"
echo
sh=${LUX_SHARED:-../shared}/photometry
if [ ! -d "$sh" ]; then
  echo "Skipped: $sh absent."; echo; exit 0
fi
echo "\`ies_load\` (the bake's loader: read, detect the format, size, parse) on each file,"
echo "the mean of 200 loads."
echo
echo "| file | format | values | load us |"
echo "|---|---|---:|---:|"
cat >"$out/load.c" <<'C'
#include "core/ies.h"
#include <stdio.h>
#include <time.h>
int main(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        struct timespec a, b;
        lux_ies t;
        lux_diag d;
        clock_gettime(CLOCK_MONOTONIC, &a);
        lux_status s = LUX_OK;
        for (int k = 0; k < 200 && s == LUX_OK; k++)
            if ((s = ies_load(argv[i], &t, &d)) == LUX_OK && k < 199)
                ies_free(&t);
        clock_gettime(CLOCK_MONOTONIC, &b);
        const char *n = argv[i];
        for (const char *p = argv[i]; *p; p++)
            if (*p == '/')
                n = p + 1;
        if (s != LUX_OK) {
            printf("| %s | refused (line %d) | - | - |\n", n, d.line);
            continue;
        }
        printf("| %s | %s | %d | %.0f |\n", n, ies_format_name(t.format), t.nv * t.nh,
               ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / 200 / 1e3);
        ies_free(&t);
    }
    return 0;
}
C
cc -O2 -I"$root" "$out/load.c" "$B/lib/libluxrt.a" -lm -o "$out/load"
"$out/load" "$sh"/*.ies "$sh"/*.IES "$sh"/*.ldt
echo
