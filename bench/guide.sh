#!/bin/sh
# The closing section of bench/REPORT.md: what accuracy costs in time, as a plot, and the
# draft / normal / final settings picked from the rows measured in this very run.
# Usage: bench/guide.sh REPORT_SO_FAR.md   (prints Markdown on stdout)
set -eu
report=$1
. bench/lib.sh
d=bench/out/guide
mkdir -p "$d"
# rows of the luxbake variation table: | varied | value | time s | error all | ... |
awk -F'|' -v d="$d" '
  function trim(s) { gsub(/^ +| +$/, "", s); return s }
  /^## luxbake/             { on = 1 }
  /^###? / && !/^## luxbake/ { on = 0 }
  !on                       { next }
  /^\| rays \| [0-9]/       { print trim($4), trim($5), trim($3) > (d "/rays.dat") }
  /^\| spacing m \(/        { print trim($4), trim($5), trim($3) > (d "/spacing.dat") }
  /^\| bounces \| [0-9a]/   { v = trim($3); sub(/ .*/, "", v); if (v == "auto") v = 999;
                              print trim($4), trim($5), v > (d "/bounces.dat") }
' "$report"
for f in rays spacing bounces; do [ -s "$d/$f.dat" ] || { echo "guide: no $f rows in $report" >&2; exit 0; }; done
sort -n "$d/rays.dat" -o "$d/rays.dat"
sort -n "$d/spacing.dat" -o "$d/spacing.dat"
sort -n -k3 "$d/bounces.dat" -o "$d/bounces.dat"
if command -v gnuplot >/dev/null 2>&1; then
  gnuplot -e "set terminal pngcairo size 800,500 noenhanced; set output '$PLOTS/bake_cost.png';
    set title 'luxbake, office: error against bake time, one setting varied at a time';
    set xlabel 'bake time, s'; set ylabel 'relative error'; set logscale y; set grid;
    plot '$d/rays.dat' using 1:2 with linespoints lw 2 title 'rays per cache (64..2000)',
         '$d/spacing.dat' using 1:2 with linespoints lw 2 title 'cache spacing (0.35..0.14 m)',
         '$d/bounces.dat' using 1:2 with linespoints lw 2 title 'bounces (0..auto)'" 2>/dev/null || true
fi
# pick: the cheapest row whose error is within a bound (the last row when none is)
pick() { # file bound -> "value time error"
  awk -v b="$2" '{ if (!found && $2 <= b) { print $3, $1, $2; found = 1 } last = $3 " " $1 " " $2 }
                 END { if (!found) print last }' "$1"
}
pick_coarsest() { # spacing rows sorted by time: the cheapest within the bound
  pick "$1" "$2"
}
set -- $(pick "$d/rays.dat" 0.01);    dr=$1 drt=$2 dre=$3
set -- $(pick "$d/rays.dat" 0.003);   nr=$1 nrt=$2 nre=$3
set -- $(pick "$d/rays.dat" 0.0012);  fr=$1 frt=$2 fre=$3
set -- $(pick_coarsest "$d/spacing.dat" 0.1);   ds=$1 dst=$2 dse=$3
set -- $(pick_coarsest "$d/spacing.dat" 0.06);  ns=$1 nst=$2 nse=$3
set -- $(pick_coarsest "$d/spacing.dat" 0.047); fs=$1 fst=$2 fse=$3
set -- $(awk '$3 == 0 { t0 = $1; e0 = $2 } $3 == 999 { t1 = $1; e1 = $2 }
             END { print t0, e0, t1, e1 }' "$d/bounces.dat"); b0t=$1 b0e=$2 bat=$3 bae=$4
cat <<MD
## What accuracy costs: settings for draft, normal and final

![error against bake time](plots/bake_cost.png)

Each line varies one setting of the office bake above and leaves the rest at the
defaults; the points are the rows of that table. Reading it from this run:

- **Bounces** are the cheapest accuracy there is: 0 bounces took $b0t s with error $b0e,
  \`auto\` took $bat s with error $bae. Always leave \`bounces = auto\`; luxbake stops by
  itself once a bounce adds less than 0.1 %.
- **Rays per cache** buy accuracy slowly: halving the error costs about twice the gather
  time.
- **Cache spacing** is where the remaining error is: it blurs beam edges and shadows, and
  a finer spacing costs time in the bake, memory in the .lpv and frame time in previews.

| use | spacing | rays | bounces | bake time here (s) | error from rays | error from spacing |
|---|---|---|---|---|---|---|
| draft (blocking out a look, minutes per re-bake matter) | $ds m | $dr | auto | $dst + $drt | $dre | $dse |
| normal (plotting the show) | $ns m | $nr | auto | $nst + $nrt | $nre | $nse |
| final (the numbers you sign off in lux) | $fs m | $fr | auto | $fst + $frt | $fre | $fse |

The rows are picked by this script from the table above: the cheapest rays setting within
1 %, 0.3 % and 0.12 % error, and the coarsest spacing within 10 %, 6 % and 4.7 % (the
spacing error is against a 0.11 m reference bake; scale the spacing with the room: the
office is about 5 x 10 m). The two bake times add up only roughly (each row varies one
setting). Keep S at 16 bits with no drop for all three (the "S drop/bits" rows: dropping
entries saves little and empties dim caches). While painting, previews at
\`--size 640x360\` shade a quarter of the pixels of the default 1280x720; render final
pictures at full size.
MD
