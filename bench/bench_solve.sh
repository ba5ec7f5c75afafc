#!/bin/sh
# luxpaint solve on the sample venues: arena size against the budget, solve time, quality
# of the answer (E_SNR, worst miss, quantisation error), the time of a 21-point mu sweep,
# and the blackbox L-curve with its knee. Usage: bench/bench_solve.sh BUILD_DIR (Markdown)
set -eu
B=$1
. bench/lib.sh
LP="$B/bin/luxpaint"
LB="$B/bin/luxbake"
out=bench/out/solve
mkdir -p "$out"
echo "## luxpaint solve on the sample venues"
echo
if [ ! -x "$LB" ] || [ ! -x "$LP" ]; then
  echo "Skipped: $LB or $LP not built."; echo; exit 0
fi
key() { sed -n "s/^$1 //p" "$2" | head -n 1; }
ms_of() { # wall milliseconds of a command, its stdout into $out/last.txt
  t0=$(date +%s%N); "$@" >"$out/last.txt" 2>"$out/last.err" || true; t1=$(date +%s%N)
  echo $(((t1 - t0) / 1000000))
}
echo "Each venue baked with its own venue.ini, then \`luxpaint solve VENUE.lpv --targets"
echo "targets.ini -o LOOK.ini\` (the targets' own mu) and the same with \`--mu-sweep\`."
echo "time_ms is the solver call alone; wall times include start-up (load, convert S)."
echo
echo "| venue | caches x ch | luminaires | arena MiB / budget | solve ms | wall ms | sweep wall ms | iterations | used | E_SNR | worst miss lx | quantisation lx |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
for sc in meeting gallery blackbox; do
  ini=scenes/$sc/venue.ini
  [ -f "$ini" ] || continue
  "$LB" "$ini" -o "$out/$sc.lpv" >/dev/null 2>&1 || { echo "| $sc | bake failed | | | | | | | | | | |"; continue; }
  "$LP" info "$out/$sc.lpv" >"$out/$sc.info"
  cp "scenes/$sc/targets.ini" "$out/$sc-targets.ini"
  wall=$(ms_of "$LP" solve "$out/$sc.lpv" --targets "$out/$sc-targets.ini" -o "$out/$sc-look.ini" --state none)
  cp "$out/last.txt" "$out/$sc.solve"
  swall=$(ms_of "$LP" solve "$out/$sc.lpv" --targets "$out/$sc-targets.ini" -o "$out/$sc-sweep.ini" --state none --mu-sweep)
  cp "$out/last.txt" "$out/$sc.sweep"
  f=$out/$sc.solve i=$out/$sc.info
  arena=$(awk '/^arena_bytes/ {a=$2} /^memory_budget/ {b=$2} END {printf "%.1f / %.0f", a/1048576, b/1048576}' "$i")
  echo "| $sc | $(key caches "$i") x $(key channels "$i") | $(key luminaires "$i") | $arena | $(key time_ms "$f") | $wall | $swall | $(key iterations "$f") | $(key luminaires_used "$f") | $(key e_snr "$f") | $(key worst_miss_lux "$f") | $(key quantisation_max_lux "$f") |"
done
echo
if [ -f "$out/blackbox.sweep" ]; then
  dat=$out/blackbox_lcurve.dat
  awk '/^sweep / {print $3, $4, $2}' "$out/blackbox.sweep" >"$dat"
  plot_lines "$PLOTS/solve_lcurve.png" "blackbox L-curve over mu (21 points)" \
    "weighted residual ||W(Ax-b)||, lux" "solution norm ||x||" 0 0 "$dat" "2:solution norm"
  echo "The blackbox trade-off the sweep prints (knee: $(key knee_mu "$out/blackbox.sweep")); columns residual, norm, mu in $dat:"
  echo
  [ -f "$PLOTS/solve_lcurve.png" ] && echo "![blackbox mu sweep](plots/solve_lcurve.png)" && echo
fi
exit 0
