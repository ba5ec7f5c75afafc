#!/bin/sh
# Render and paint speed (issue 7): frames per second at 1280x720 with llvmpipe on two
# threads, for an in-memory box of ~5000 caches, the shipped venues and the shared Sibenik
# scene (baked here when luxbake is available), and time per stroke (G-buffer read-back +
# stroke relighting). Prints a Markdown section for bench/REPORT.md.
# Usage: bench/bench_render.sh BUILD_DIR
set -u
B=$1
prog=$B/bench/bench_render
export LP_NUM_THREADS=${LP_NUM_THREADS:-2}
export GALLIUM_DRIVER=${GALLIUM_DRIVER:-llvmpipe}
tmp=$(mktemp -d /tmp/lxbench.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

echo "## Preview rendering and painting"
echo
if [ ! -x "$prog" ]; then
  echo "bench_render is not built."
  exit 0
fi

venues=""
if [ -x "$B/bin/luxbake" ]; then
  for ini in scenes/*/venue.ini; do
    [ -f "$ini" ] || continue
    name=$(basename "$(dirname "$ini")")
    if timeout 300 "$B/bin/luxbake" "$ini" -o "$tmp/$name.lpv" >"$tmp/$name.bake" 2>&1; then
      venues="$venues $tmp/$name.lpv"
    else
      echo "- $name: not measured, luxbake failed: $(tail -n 1 "$tmp/$name.bake")"
    fi
  done
  shared=${LUX_SHARED:-../shared}
  obj=$shared/scenes/sibenik/sibenik_geometry_only.obj
  if [ -f "$obj" ]; then
    obj_abs=$(cd "$(dirname "$obj")" && pwd)/$(basename "$obj")
    cat >"$tmp/sibenik.ini" <<INI
[venue]
name = Sibenik cathedral
model = $obj_abs
unit = m
up = y
memory = 512M

[bake]
spacing = 0.6
rays = 256
bounces = auto

[luminaire nave1]
type = isotropic
position = -8, -8, 0
intensity = 20000

[luminaire nave2]
type = isotropic
position = 8, -8, 0
intensity = 20000

[luminaire altar]
type = spot
position = 0, 0, 0
aim = 16, -14, 0
intensity = 50000
beam = 30

[view nave]
eye = -17, -11, 0
target = 12, -12, 0
fov = 60
INI
    if timeout 600 "$B/bin/luxbake" "$tmp/sibenik.ini" -o "$tmp/sibenik.lpv" \
        >"$tmp/sibenik.bake" 2>&1; then
      venues="$venues $tmp/sibenik.lpv"
    else
      echo "- sibenik: not measured, luxbake failed: $(tail -n 1 "$tmp/sibenik.bake")"
    fi
  else
    echo "- sibenik: not measured, $obj is absent"
  fi
else
  echo "- shipped venues and Sibenik: not measured, luxbake is not built"
fi
echo

# shellcheck disable=SC2086
"$prog" --size 1280x720 --caches 5000 --frames 20 $venues >"$tmp/out" 2>"$tmp/err"
rc=$?
echo "Frames per second (whole frame: G-buffer, cache shading, read-back, tone mapping),"
echo "llvmpipe with LP_NUM_THREADS=$LP_NUM_THREADS on $(nproc) cores; goal >= 10 at 1280x720"
echo "with about 5000 caches. Command: \`LP_NUM_THREADS=2 $prog\`."
echo
echo "The CPU column is the process's CPU time (all threads) per lit frame; the fps in"
echo "brackets assumes both cores were free for it (perfect two-thread scaling)."
echo
echo "| scene | size | caches | lit fps | lit CPU per frame | error fps | albedo fps |"
echo "|---|---|---|---|---|---|---|"
grep -v '^STROKE' "$tmp/out"
echo
echo "Time per stroke as \`paint\` spends it (G-buffer pass, read-back of the rows the disc spans,"
echo "relighting of the caches under the stroke):"
echo
echo "| scene | size | radius | samples | caches | ms per stroke |"
echo "|---|---|---|---|---|---|"
grep '^STROKE' "$tmp/out" | sed 's/^STROKE//'
echo
echo "Where a frame's time goes (last lit frame of each scene):"
echo
grep -E 'view [0-9]+: ' "$tmp/err" | sed 's/^/- /'
[ "$rc" -eq 0 ] || echo "bench_render exited $rc: $(tail -n 3 "$tmp/err")"
echo "- load average while measuring: $(cut -d' ' -f1-3 /proc/loadavg) (other work on the machine slows llvmpipe)"
echo
