#!/bin/sh
# S dense against S low-rank (issue 17) on Sibenik (../shared) with five ceiling bars of
# 100, 500 and 2,000 candidate spots: bake time (and its bounce part), the runtime's
# memory (`luxpaint info`), a cold solve and a warm re-solve after one stroke
# (bench_lowrank: engine_solve as serve calls it), and the accuracy each form costs.
# Usage: bench/bench_lowrank.sh BUILD_DIR [COUNTS...] (Markdown on stdout)
set -eu
B=$1; shift
counts=${*:-100 500 2000}
out=bench/out/lowrank
mkdir -p "$out"
shared=${LUX_SHARED:-../shared}
echo "## S dense against low-rank: thousands of candidates (issue 17)"
echo
if [ ! -f "$shared/scenes/sibenik/sibenik_geometry_only.obj" ]; then
  echo "Skipped: $shared/scenes/sibenik is absent."; echo; exit 0
fi
if [ ! -x "$B/bench/bench_lowrank" ]; then
  echo "Skipped: $B/bench/bench_lowrank not built (make bench-progs)."; echo; exit 0
fi
key() { sed -n "s/^$1 //p" "$2" | head -n 1; }
echo "Sibenik cathedral (bench/lowrank_venue.sh: spacing 1.0 m, 128 rays, bounces auto, 256 MiB"
echo "budget), five bars of spots 8 m above the nave floor. Bake: \`nice luxbake\` with 2"
echo "threads (bake CPU s: all threads, luxbake's cpu_ms); memory: \`luxpaint info\`"
echo "arena_bytes and s_bytes; solve: \`bench_lowrank\`"
echo "(every third floor cache painted 300 lx, cold solve; one stroke of 40 caches at 450 lx,"
echo "warm re-solve). Accuracy: the low-rank bake's recorded error of the bounced part, and"
echo "the painted region's mean illuminance of the solved look against the dense one."
echo "Load (uptime) at the start: $(uptime | sed 's/.*load average: //')."
echo
echo "| candidates | form | caches | bake s | bake CPU s | bounces s | rank | recorded error | arena MiB | S MiB | cold solve ms | warm ms | warm CPU ms | warm path | mean lux (vs dense) | load |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for n in $counts; do
  for form in dense lowrank; do
    ini=$out/s$n-$form.ini lpv=$out/s$n-$form.lpv
    sh bench/lowrank_venue.sh "$shared" "$n" "$form" "$ini"
    t0=$(date +%s%N)
    if ! timeout 1800 nice "$B/bin/luxbake" "$ini" -o "$lpv" >"$out/s$n-$form.bake" 2>"$out/s$n-$form.err"; then
      echo "| $n | $form | | bake failed: $(tail -c 160 "$out/s$n-$form.err" | tr '\r\n|' '   ') | | | | | | | | | | | | |"
      continue
    fi
    t1=$(date +%s%N)
    b=$out/s$n-$form.bake
    ld=$(uptime | sed 's/.*load average: //; s/,.*//')
    "$B/bin/luxpaint" info "$lpv" >"$out/s$n-$form.info" 2>&1 || true
    i=$out/s$n-$form.info
    r=$out/s$n-$form.solve
    nice "$B/bench/bench_lowrank" "$lpv" >"$r" 2>&1 || true
    mean=$(key cold_mean_lux "$r")
    [ "$form" = dense ] && dmean=$mean
    rel=""
    [ "$form" = lowrank ] && [ -n "${dmean:-}" ] && [ -n "$mean" ] &&
      rel=" ($(awk -v a="$mean" -v b="$dmean" 'BEGIN { printf "%+.2g %%", 100 * (a - b) / b }'))"
    cold=$(key cold_ms "$r"); warm=$(key warm_ms "$r"); wcpu=$(key warm_cpu_ms "$r")
    case "$(key warm_fast "$r")" in
      1) path="fast (free set kept)" ;; 2) path="fast, polish on a QR" ;;
      3) path="Gram steps" ;; 4) path="Gram steps, polish on a QR" ;;
      0) path="QR active set" ;; "") path="" ;; *) path="refused, QR" ;;
    esac
    [ -z "$cold" ] && cold="refused: $(head -n 1 "$r" | cut -c 1-80)"
    echo "| $n | $form | $(key caches "$b") | $(awk "BEGIN { printf \"%.1f\", ($t1 - $t0) / 1e9 }") | $(awk -v m="$(key cpu_ms "$b")" 'BEGIN { printf "%.1f", m / 1000 }') | $(awk -v m="$(key time_bounces_ms "$b")" 'BEGIN { printf "%.1f", m / 1000 }') | $(key s_rank "$b") | $(key s_rank_error "$b") | $(awk -v a="$(key arena_bytes "$i")" 'BEGIN { printf "%.1f", a / 1048576 }') | $(awk -v a="$(key s_bytes "$i")" 'BEGIN { printf "%.1f", a / 1048576 }') | $cold | $warm | $wcpu | $path | $mean$rel | $ld |"
  done
done
echo
echo "Goals: 2,000 candidates bake in at most 60 s, their runtime fits in 256 MiB, a cold solve"
echo "takes at most 2 s and a warm re-solve after one stroke at most 100 ms."
echo
