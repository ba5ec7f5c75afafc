# [bake] transfer = lowrank against transfer = dense through luxbake and luxpaint (issue 17):
# the shipped venues and office-renderpark (../shared) with ceiling bars of candidate spots,
# each baked both ways. Truth: the dense bake. The looks solve writes for the same targets
# agree within 0.5 % of the largest level, and measure --grid's mean illuminance of each
# venue's own solved look, and of the dense look on the low-rank venue, within 0.5 %;
# info reports the form, rank and error; a bad transfer value is exit 2 with FILE:LINE.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_lowrank
mkdir -p "$T"

# within A B REL: |A - B| <= REL * |B|
within() { awk -v a="$1" -v b="$2" -v r="$3" 'BEGIN { d = a - b; if (d < 0) d = -d;
  m = b < 0 ? -b : b; exit !(d <= r * m + 1e-9) }'; }
# looks_agree A.ini B.ini: every level within 0.5 % of the largest level of A
looks_agree() {
  awk -F' *= *' 'FNR == 1 { f++ } /^\[/ { s = $0; next } s == "[look]" && NF == 2 {
      if (f == 1) { a[$1] = $2; if ($2 > mx) mx = $2 } else b[$1] = $2 }
    END { bad = 0; for (k in a) { d = a[k] - b[k]; if (d < 0) d = -d
        if (!(k in b) || d > 0.005 * mx + 1e-4) { print k, a[k], b[k]; bad = 1 } }
      exit bad }' "$1" "$2"
}
fig() { printf '%s\n' "$2" | awk -v k="$1" '$1 == k { print $2; exit }'; }

bake_both() { # DIR NAME: DIR/NAME.ini baked to NAME-dense.lpv and NAME-lowrank.lpv
  for form in dense lowrank; do
    sed "s/^\[bake\]/[bake]\ntransfer = $form/" "$1/$2.ini" >"$1/$2-$form.ini"
    if ! "$LUXBAKE" "$1/$2-$form.ini" -o "$1/$2-$form.lpv" >"$1/$2-$form.out" 2>&1; then
      bad "luxbake $2 $form: $(tail -n 3 "$1/$2-$form.out")"; return 1
    fi
  done
  expect_grep "^s_form lowrank$" "$(cat "$1/$2-lowrank.out")"
  expect_grep "^s_form dense$" "$(cat "$1/$2-dense.out")"
}

compare() { # DIR NAME TARGETS GRID [LEVELS]: LEVELS no skips the levels' check
  d=$1/$2-dense.lpv; l=$1/$2-lowrank.lpv
  expect_exit 0 $LUXPAINT info "$l"
  expect_grep "^s_form lowrank$" "$out"
  expect_grep "^s_rank [0-9]+$" "$out"
  err=$(fig s_rank_error "$out")
  within "$err" 0 0 || awk -v e="$err" 'BEGIN { exit !(e >= 0 && e <= 0.01) }' && ok ||
    bad "$2: recorded error $err not in [0, 1 %]"
  expect_exit 0 $LUXPAINT solve "$d" --targets "$3" --state none -o "$1/$2-dense-look.ini"
  expect_exit 0 $LUXPAINT solve "$l" --targets "$3" --state none -o "$1/$2-lowrank-look.ini"
  if [ "${5:-yes}" = yes ]; then
    diffs=$(looks_agree "$1/$2-dense-look.ini" "$1/$2-lowrank-look.ini") && ok ||
      bad "$2: solved levels differ by more than 0.5 %: $diffs"
  fi
  expect_exit 0 $LUXPAINT measure "$d" --look "$1/$2-dense-look.ini" --grid "$4"
  ed=$(fig em_lux "$out")
  expect_exit 0 $LUXPAINT measure "$l" --look "$1/$2-lowrank-look.ini" --grid "$4"
  el=$(fig em_lux "$out")
  within "$el" "$ed" 0.005 && ok || bad "$2: solved grid $4 mean $el lux, dense $ed lux"
  expect_exit 0 $LUXPAINT measure "$l" --look "$1/$2-dense-look.ini" --grid "$4"
  ex=$(fig em_lux "$out")
  within "$ex" "$ed" 0.005 && ok || bad "$2: the dense look on the low-rank S: $ex lux, $ed"
  echo "# $2: grid $4 dense $ed lux, low-rank $el lux (dense look on low-rank $ex), error $err"
}

# the shipped venues: copies beside a copy of scenes/ies (venue.ini names ../ies/...)
cp -r "$LUX_ROOT/scenes/ies" "$T/ies"
for v in meeting:workplane blackbox:stage; do
  name=${v%%:*}; grid=${v#*:}
  mkdir -p "$T/$name"; cp "$LUX_ROOT/scenes/$name"/* "$T/$name/"
  cp "$T/$name/venue.ini" "$T/$name/$name.ini"
  sed -i 's/^spacing = .*/spacing = 0.5/; s/^rays = .*/rays = 128/' "$T/$name/$name.ini"
  bake_both "$T/$name" "$name" && compare "$T/$name" "$name" "$T/$name/targets.ini" "$grid"
done

# office-renderpark with five ceiling bars of candidate spots
obj="$LUX_SHARED/scenes/office-renderpark/office2.obj"
if [ ! -f "$obj" ]; then
  skip it_lowrank "office-renderpark not in $LUX_SHARED/scenes"
else
  obj=$(cd "$(dirname "$obj")" && pwd)/office2.obj
  mkdir -p "$T/office"
  { printf '[venue]\nname = office bars\nmodel = %s\nunit = m\nup = z\nmemory = 256M\n' "$obj"
    printf '[bake]\nspacing = 0.3\nrays = 128\nbounces = auto\n'
    for x in 0.5 1.25 2 2.75 3.5; do
      printf '[candidates bar%s]\nline = %s,0.3,2.7 %s,5.4,2.7\nspacing = 0.25\n' \
        "$x" "$x" "$x"
      printf 'type = spot\naim = down\nintensity = 2500\nbeam = 50\nmax = 100\n'
    done
    printf '[grid desk]\nplane = 0.5,0.5 3.5,5.2\nheight = 0.75\nspacing = 0.25\n'
  } >"$T/office/office.ini"
  printf '[target desk]\nsurface = tafelbladwit\nilluminance = 500\n[target walls]\nsurface = wit\nilluminance = 120\nimportance = 0.2\n' \
    >"$T/office/targets.ini"
  # at rank_error = 0.01 the levels agree too; at the default (0.05) neighbouring
  # candidates 0.25 m apart trade levels by a few % of the largest (the solve among nearly
  # equal columns is that sensitive) while the light they give agrees: light only there
  sed 's/^\[bake\]/[bake]\nrank_error = 0.01/' "$T/office/office.ini" >"$T/office/tight.ini"
  cp "$T/office/office.ini" "$T/office/default.ini"
  bake_both "$T/office" tight && compare "$T/office" tight "$T/office/targets.ini" desk
  bake_both "$T/office" default &&
    compare "$T/office" default "$T/office/targets.ini" desk no
fi

# bad input: FILE:LINE and exit 2
printf '[venue]\nmodel = x.obj\n[bake]\ntransfer = sparse\n' >"$T/bad.ini"
expect_exit 2 "$LUXBAKE" "$T/bad.ini" -o "$T/bad.lpv"
expect_grep "bad.ini:4: .*dense, lowrank or auto" "$out"
[ ! -e "$T/bad.lpv" ] && ok || bad "a refused venue left bad.lpv"
printf '[venue]\nmodel = x.obj\n[bake]\nrank_error = 1.5\n' >"$T/bad2.ini"
expect_exit 2 "$LUXBAKE" "$T/bad2.ini" -o "$T/bad.lpv"
expect_grep "bad2.ini:4: rank_error: expected a fraction" "$out"
it_done
