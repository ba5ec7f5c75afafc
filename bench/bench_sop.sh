#!/bin/sh
# Solve on a low-rank S (issue 17): runtime memory and solve time of a synthetic venue of
# the size (27,000 caches x 3 channels, 2,000 candidate luminaires, bounce rank
# 48), low-rank against dense where the dense copy fits. Prints a Markdown section.
# Usage: bench/bench_sop.sh BUILD_DIR
set -u
B=$1
prog=$B/bench/bench_sop
echo "## Solve on a low-rank S (issue 17)"
echo
if [ ! -x "$prog" ]; then
  echo "bench_sop is not built."; echo; exit 0
fi
echo "Synthetic venue (bench/bench_sop.c): caches on a 180-wide floor grid, 3 channels;"
echo "each candidate lights a 2 % disc of the floor directly (the sparse part), the bounce a"
echo "smooth positive rank-k basis. Targets: a band of 20 % of the caches painted at 1.5x the"
echo "mean light of a 40-luminaire starting look, the rest keeping that look at importance"
echo "0.05; the stroke retargets 30 painted caches (weights unchanged, so the low-rank engine"
echo "re-solves from its free set: nnls_resolve). Through the engine (engine_start_venue,"
echo "budget 256 MiB; dense runs at 1024 MiB). \`B/entry\`: (S + solver + problem bytes) /"
echo "(m n). Times: wall ms (CPU ms); the machine is shared, load is given below the table."
echo "Command: \`$prog CACHES LUMINAIRES RANK FORM [BUDGET_MIB]\`."
echo
echo "| form | caches | luminaires | rank | S MiB | solver MiB | arena MiB | nfree bound | B/entry | start s | cold ms (cpu) | cold iter / free / free after | warm ms (cpu) | warm iter | status cold, warm |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for args in "27000 2000 48 lowrank" "27000 500 48 lowrank" "27000 500 48 dense 1024" \
            "6000 500 24 lowrank" "6000 500 24 dense 1024"; do
  # shellcheck disable=SC2086
  nice "$prog" $args || echo "| $args | failed |"
done
echo
echo "Load: $(uptime | sed 's/.*load average/load average/')."
echo
echo "At the free-set bound (192 free luminaires for a low-rank venue, ENGINE_FREE_MAX, or"
echo "fewer when the budget is smaller) no more luminaires enter: the solve returns the best"
echo "feasible look so far with \"did not converge\" (LUX_ENOCONV, nnls_result.free_capped)."
echo
