#!/bin/sh
# Settings, sizes, speed and solution quality per venue in the form of the thesis' Table
# 5.2: the shipped venues (two with a candidate grid on the ceiling) and the shared scenes
# (skipped when ../shared is absent; venue files are generated into bench/out, the models
# stay where they are). Every cell comes from the key-value lines of luxbake, `luxpaint
# info` and `luxpaint solve`; a key a tool does not print yet is n/a.
# Usage: bench/bench_plan.sh BUILD_DIR
set -eu
B=$1
. bench/lib.sh
shared=${LUX_SHARED:-../shared}
out=bench/out/plan
mkdir -p "$out"
root=$(pwd)

# key FILE NAME: the value of the first "NAME value" line, or n/a
key() { v=$(awk -v k="$2" '$1 == k { $1 = ""; sub(/^ /, ""); print; exit }' "$1" 2>/dev/null)
        [ -n "$v" ] && echo "$v" || echo n/a; }
num() { case $1 in n/a|"") echo n/a ;; *) awk -v x="$1" "BEGIN { printf \"$2\", x }" ;; esac; }

# venue copies with absolute model and IES paths, optionally with extra sections
shipped() { # NAME DIR EXTRA
  sed -e "s|^model = |model = $root/$2/|" -e "s|^ies = |ies = $root/$2/|" \
      -e 's|^memory = .*|memory = 256M|' "$2/venue.ini" >"$out/$1.ini"
  printf '%b' "$3" >>"$out/$1.ini"
  cp "$2/targets.ini" "$out/$1.targets.ini"
}
grid='\n[candidates grid]\nsurface = ceiling\nspacing = 0.6\ntype = spot\nintensity = 4000\nbeam = 36\naim = down\nwatts = 60\n'
names="gallery meeting blackbox"
shipped gallery scenes/gallery "$grid"
shipped meeting scenes/meeting "$grid"
shipped blackbox scenes/blackbox ""

if [ -f "$shared/scenes/cornell-box-mcguire/CornellBox-Original.obj" ]; then
  m=$(cd "$shared/scenes/cornell-box-mcguire" && pwd)/CornellBox-Original.obj
  printf '[venue]\nname = Cornell box (emissive light + ceiling grid)\nmodel = %s\nup = y\nmemory = 256M\nemissive = luminaires\n[bake]\nspacing = 0.08\nrays = 256\n%b' \
    "$m" "$(echo "$grid" | sed 's/spacing = 0.6/spacing = 0.15/')" >"$out/cornell.ini"
  printf '[target floor]\nsurface = floor\nilluminance = 30\nimportance = 1\n[target boxes]\nsurface = tallBox, shortBox\nilluminance = 60\nimportance = 1\n' >"$out/cornell.targets.ini"
  names="$names cornell"
fi
if [ -f "$shared/scenes/classroom-renderpark/classroom.obj" ]; then
  m=$(cd "$shared/scenes/classroom-renderpark" && pwd)/classroom.obj
  printf '[venue]\nname = classroom (24 emissive TL luminaires)\nmodel = %s\nup = z\nmemory = 256M\nemissive = luminaires\n[bake]\nspacing = 0.35\nrays = 256\n' "$m" >"$out/classroom.ini"
  printf '[target desks]\nsurface = tafelbladwit\nilluminance = 500\nimportance = 1\n[target board]\nsurface = bordgroen\nilluminance = 300\nimportance = 1\n' >"$out/classroom.targets.ini"
  names="$names classroom"
fi
if [ -f "$shared/scenes/office-renderpark/office2.obj" ]; then
  bench/office_venue.sh "$shared" "$out/office.ini"
  sed -i -e 's/^spacing = .*/spacing = 0.3/' -e 's/^rays = .*/rays = 256/' "$out/office.ini"
  printf '[target desks]\nsurface = tafelbladwit\nilluminance = 500\nimportance = 1\n' >"$out/office.targets.ini"
  names="$names office"
fi

echo "## Venues in the form of the thesis' Table 5.2"
echo
echo "Per venue: luxbake (threads 2), then \`luxpaint info\` and \`luxpaint solve\` at the"
echo "targets' own mu. Candidates: generated luminaires (candidate sets and emitters of"
echo "emissive materials). S raw = channels x caches x luminaires x 4 bytes. n/a: the tool"
echo "does not print that key (yet), or the step failed (then the cell says which)."
echo
hdr="| property |"; sep="|---|"
for n in $names; do hdr="$hdr $n |"; sep="$sep---|"; done
echo "$hdr"; echo "$sep"

rows="spacing caches luminaires candidates channels cond sparse raw stored bake solve iter esnr resw res norm used"
for n in $names; do
  ini=$out/$n.ini; lpv=$out/$n.lpv
  if "$B/bin/luxbake" "$ini" -o "$lpv" --threads 2 >"$out/$n.bake" 2>"$out/$n.bake.err"; then
    "$B/bin/luxpaint" info "$lpv" >"$out/$n.info" 2>&1 || true
    "$B/bin/luxpaint" solve "$lpv" --targets "$out/$n.targets.ini" -o "$out/$n.look.ini" \
      --state none >"$out/$n.solve" 2>&1 || true
  else
    : >"$out/$n.info"; : >"$out/$n.solve"
  fi
done
cell() { # ROW NAME
  b=$out/$2.bake i=$out/$2.info s=$out/$2.solve
  case $1 in
    spacing) num "$(key "$b" spacing)" "%g m" ;;
    caches) key "$b" caches ;;
    luminaires) key "$b" luminaires ;;
    candidates) echo "$(key "$b" candidates) / $(key "$b" emitters)" ;;
    channels) key "$b" channels ;;
    cond) num "$(key "$i" cond_estimate)" "%.4g" ;;
    sparse) num "$(key "$i" s_density)" "%.3f" ;;
    raw) r=$(key "$i" s_raw_bytes) c=$(key "$b" caches) l=$(key "$b" luminaires) ch=$(key "$b" channels)
         if [ "$r" != n/a ]; then awk "BEGIN { printf \"%.2f MiB\", $r / 1048576 }"
         elif [ "$c" = n/a ]; then echo n/a
         else awk "BEGIN { printf \"%.2f MiB\", 4 * $ch * $c * $l / 1048576 }"; fi ;;
    stored) num "$(key "$i" s_stored_bytes)" "%.0f" | awk '{ if ($1 == "n/a") print; else printf "%.2f MiB\n", $1 / 1048576 }' ;;
    bake) num "$(key "$b" time_ms)" "%.0f ms" ;;
    solve) num "$(key "$s" time_ms)" "%.1f ms" ;;
    iter) key "$s" iterations ;;
    esnr) num "$(key "$s" e_snr)" "%.3g" ;;
    resw) num "$(key "$s" residual_weighted)" "%.4g" ;;
    res) num "$(key "$s" residual_unweighted)" "%.4g" ;;
    norm) num "$(key "$s" solution_norm)" "%.4g" ;;
    used) u=$(key "$s" fixtures_used); [ "$u" = n/a ] && u=$(key "$s" luminaires_used); echo "$u" ;;
  esac
}
label() {
  case $1 in
    spacing) echo "cache spacing" ;; caches) echo "number of caches" ;;
    luminaires) echo "number of luminaires (columns of S)" ;;
    candidates) echo "of them candidates / emitters" ;; channels) echo "channels" ;;
    cond) echo "S conditioning (1-norm estimate)" ;; sparse) echo "S density (non-zero fraction)" ;;
    raw) echo "S memory raw" ;; stored) echo "S memory compressed (.lpv)" ;;
    bake) echo "bake time" ;; solve) echo "solution time" ;; iter) echo "NNLS iterations" ;;
    esnr) echo "E_SNR" ;; resw) echo "residual norm weighted" ;;
    res) echo "residual norm unweighted" ;; norm) echo "solution norm" ;;
    used) echo "fixtures used" ;;
  esac
}
for r in $rows; do
  line="| $(label "$r") |"
  for n in $names; do line="$line $(cell "$r" "$n") |"; done
  echo "$line"
done
echo
for n in $names; do
  if [ ! -s "$out/$n.bake" ]; then
    echo "- $n: bake failed: $(head -c 300 "$out/$n.bake.err" | tr '\n' ' ')"
  elif ! grep -q '^iterations ' "$out/$n.solve"; then
    echo "- $n: solve: $(head -c 200 "$out/$n.solve" | tr '\n' ' ')"
  fi
done
echo
