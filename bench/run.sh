#!/bin/sh
# make bench: measure time, memory and error and write bench/REPORT.md.
# Usage: bench/run.sh BUILD_DIR. Each bench/bench_*.sh adds a section.
set -eu
B=$1
report=bench/REPORT.md
tmp=$(mktemp)
{
  echo "# luxpaint benchmark report"
  echo
  echo "Measured $(date -u '+%Y-%m-%d %H:%M UTC') on: $(uname -m), $(nproc) cores, " \
       "$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'), " \
       "$(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo)."
  echo
} >"$tmp"
n=0
for s in bench/bench_*.sh; do
  [ -f "$s" ] || continue
  echo "bench: $s" >&2
  sh "$s" "$B" >>"$tmp"
  n=$((n + 1))
done
[ "$n" -gt 0 ] || echo "No benchmarks are built yet." >>"$tmp"
sh bench/guide.sh "$tmp" >"$tmp.guide" && cat "$tmp.guide" >>"$tmp"
rm -f "$tmp.guide"
mv "$tmp" "$report"
cat "$report"
echo "bench: wrote $report" >&2
