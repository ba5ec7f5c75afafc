#!/bin/sh
# Write a venue.ini for ../shared/scenes/sibenik with five ceiling bars of candidate spots
# along the nave (y up; bars 8 m above the nave floor), N candidates in all.
# Usage: bench/lowrank_venue.sh SHARED_DIR N TRANSFER OUT.ini
set -eu
shared=$1; n=$2; form=$3; out=$4
obj=$(cd "$shared/scenes/sibenik" && pwd)/sibenik_geometry_only.obj
per=$((n / 5))
sp=$(awk "BEGIN { printf \"%.5f\", 32 / ($per - 1) }")
{
  printf '[venue]\nname = Sibenik with %s candidates\nmodel = %s\nunit = m\nup = y\n' "$n" "$obj"
  printf 'memory = 256M\n'
  printf '[bake]\nspacing = 1.0\nrays = 128\nbounces = auto\ntransfer = %s\n' "$form"
  for z in -5 -2.5 0 2.5 5; do
    printf '[candidates bar%s]\nline = -16,-4,%s 16,-4,%s\nspacing = %s\n' "$z" "$z" "$z" "$sp"
    printf 'type = spot\naim = down\nintensity = 20000\nbeam = 30\nmax = 1000\n'
  done
  printf '[view nave]\neye = -18, -8, 0\ntarget = 12, -12, 0\nfov = 60\n'
} >"$out"
