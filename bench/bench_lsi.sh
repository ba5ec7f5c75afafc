#!/bin/sh
# Solve time with range targets (min / max / uniformity on a calculation grid: hard
# constraints, core/lsi via core/gsolve) against the same solve without (core/nnls), on
# synthetic rooms of closed-form photometry (bench/bench_lsi.c). Prints a Markdown section.
# Usage: bench/bench_lsi.sh BUILD_DIR
set -u
B=$1
prog=$B/bench/bench_lsi
echo "## Solve with range targets on grids (least squares with inequalities)"
echo
if [ ! -x "$prog" ]; then
  echo "bench_lsi is not built."; echo; exit 0
fi
echo "A floor of caches lit by isotropic points on a ceiling grid, a work plane at 0.75 m,"
echo "cache targets brighter in the middle; ranges are set from what the unconstrained look"
echo "gives (its darkest point, its brightest). \`missed\`: work-plane constraints the look"
echo "misses (the infeasible row misses them all, by the least uniform amount). Command:"
echo "\`$prog G N P R\` (G x G caches, N luminaires, P x P grid points, best of R)."
echo
for args in "40 64 20 3" "60 144 30 1"; do
  echo "\`bench_lsi $args\`:"
  echo
  # shellcheck disable=SC2086
  "$prog" $args || echo "(bench_lsi $args failed)"
  echo
done
echo "What the range targets cost: reducing the weighted system to its triangle R (about"
echo "2 m n^2 flops, once per solve) and one evaluation of every constraint per active-set"
echo "change; an infeasible set runs twice (phase 1, the least uniform miss, then the best fit"
echo "within it). Times are CPU time of the solve call (the machine is shared)."
echo

# The shipped venues with their grids: the targets as shipped, then the same plus a range on
# a grid (the meeting room's work plane at 420 lx at least, where the plain solve leaves
# 392; the black box's performer band between 150 and 600 lx, where it leaves 35 to 600+).
LP=$B/bin/luxpaint LB=$B/bin/luxbake
if [ -x "$LB" ] && [ -x "$LP" ]; then
  tmp=$(mktemp -d /tmp/lxlsi.XXXXXX)
  echo "The shipped venues, \`luxpaint solve\` with the targets as shipped and with a range"
  echo "added (time_ms: the solver call; Emin/Emax: \`measure --grid\` of the look written):"
  echo
  echo "| venue | range added | solve ms without | solve ms with | LSI iterations | constraints | met | Emin lx | Emax lx |"
  echo "|---|---|---|---|---|---|---|---|---|"
  for v in "meeting workplane min=420" "blackbox performers min=150,max=600"; do
    set -- $v
    sc=$1 grid=$2 range=$3
    [ -f "scenes/$sc/venue.ini" ] || continue
    "$LB" "scenes/$sc/venue.ini" -o "$tmp/$sc.lpv" --threads 2 >/dev/null 2>&1 || {
      echo "| $sc | bake failed | | | | | | | |"; continue; }
    { cat "scenes/$sc/targets.ini"; printf '\n[target range]\ngrid = %s\n' "$grid"
      echo "$range" | tr ',' '\n' | sed 's/=/ = /'; } >"$tmp/t1.ini"
    "$LP" solve "$tmp/$sc.lpv" --targets "scenes/$sc/targets.ini" -o "$tmp/l0.ini" \
      --state none >"$tmp/s0" 2>&1
    "$LP" solve "$tmp/$sc.lpv" --targets "$tmp/t1.ini" -o "$tmp/l1.ini" --state none \
      >"$tmp/s1" 2>&1
    "$LP" measure "$tmp/$sc.lpv" --look "$tmp/l1.ini" --grid "$grid" >"$tmp/m1" 2>&1
    k() { sed -n "s/^$1 //p" "$2" | head -n 1; }
    echo "| $sc | $grid $range | $(k time_ms "$tmp/s0") | $(k time_ms "$tmp/s1") |" \
      "$(k lsi_iterations "$tmp/s1") | $(k constraints "$tmp/s1") |" \
      "$(k constraints_met "$tmp/s1") | $(k emin_lux "$tmp/m1") | $(k emax_lux "$tmp/m1") |"
  done
  echo
  rm -rf "$tmp"
fi
