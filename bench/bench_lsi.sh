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
