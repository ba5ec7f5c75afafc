# Helpers for bench/bench_*.sh scripts. Each script prints one Markdown section on stdout;
# plots go to bench/plots/ (committed with REPORT.md) and are linked from the section.
PLOTS=${LUX_PLOTS:-bench/plots}
mkdir -p "$PLOTS" bench/out

# plot_lines PNG TITLE XLABEL YLABEL LOGX(0|1) LOGY(0|1) DATAFILE "COL:TITLE" ...
# DATAFILE is whitespace-separated with x in column 1; each "COL:TITLE" draws one line.
plot_lines() {
  png=$1 title=$2 xl=$3 yl=$4 lx=$5 ly=$6 data=$7
  shift 7
  cmd="set terminal pngcairo size 800,500 noenhanced; set output '$png'; set title '$title';"
  cmd="$cmd set xlabel '$xl'; set ylabel '$yl'; set grid; set key top left;"
  [ "$lx" = 1 ] && cmd="$cmd set logscale x;"
  [ "$ly" = 1 ] && cmd="$cmd set logscale y;"
  plots=""
  for spec in "$@"; do
    col=${spec%%:*} t=${spec#*:}
    plots="$plots${plots:+, }'$data' using 1:$col with linespoints lw 2 title '$t'"
  done
  if command -v gnuplot >/dev/null 2>&1; then
    gnuplot -e "$cmd plot $plots" 2>/dev/null || gnuplot -e "$(echo "$cmd" | sed 's/pngcairo/png/') plot $plots"
  fi
}
