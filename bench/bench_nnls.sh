#!/bin/sh
# NNLS speed against SciPy, side by side in one run (see bench/nnls_bench.py), and a plot
# of solve time against size. Usage: bench/bench_nnls.sh BUILD_DIR (prints Markdown)
set -eu
B=$1
. bench/lib.sh
if ! /usr/bin/python3 -c 'import scipy, numpy' 2>/dev/null; then
  echo "## NNLS solver vs SciPy"; echo; echo "Skipped: /usr/bin/python3 has no scipy (tools/deps.sh bench)."; echo
  exit 0
fi
dat=bench/out/nnls_sweep.dat
/usr/bin/python3 bench/nnls_bench.py "$B/bin/luxpaint" bench/out "$dat"
plot_lines "$PLOTS/nnls_scaling.png" "NNLS solve time, all columns free, m = 1.1 n" \
  "columns n" "seconds" 1 1 "$dat" "2:luxpaint nnls" "3:scipy.optimize.nnls"
echo "Solve time against size (all columns free at the solution, m = 1.1 n; data in $dat):"
echo
awk 'NR > 1 { printf "n = %d: luxpaint %.4f s, SciPy %.4f s (%.1fx)\n", $1, $2, $3, $3 / $2 }' "$dat" |
  sed 's/^/- /'
echo
[ -f "$PLOTS/nnls_scaling.png" ] && echo "![NNLS solve time against size](plots/nnls_scaling.png)" && echo
exit 0
