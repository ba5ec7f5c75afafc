#!/bin/sh
# NNLS speed against SciPy, side by side in one run (see bench/nnls_bench.py).
# Usage: bench/bench_nnls.sh BUILD_DIR   (prints a Markdown section)
set -eu
B=$1
if ! /usr/bin/python3 -c 'import scipy, numpy' 2>/dev/null; then
  echo "## NNLS solver vs SciPy"; echo; echo "Skipped: /usr/bin/python3 has no scipy (tools/deps.sh bench)."; echo
  exit 0
fi
/usr/bin/python3 bench/nnls_bench.py "$B/bin/luxpaint" bench/out
