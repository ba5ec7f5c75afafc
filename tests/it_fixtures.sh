# luxpaint solve with [solve] max_fixtures and fixture_cost over a ceiling candidate grid:
# the cap holds in the look written (counted from LOOK.ini itself), every removed fixture
# is reported with its objective rise, and the rises add up to the capped objective minus
# the uncapped one; a cost larger than all the light switches everything off.
. "$LUX_ROOT/tests/lib.sh"
d="$LUX_TMP/it_fixtures"
mkdir -p "$d"
. "$LUX_ROOT/tests/room.sh"
write_room "$d" 5 3 4 0.3 0.6
cat >"$d/venue.ini" <<'EOF'
[venue]
name = caproom
model = room.obj
[bake]
spacing = 0.4
rays = 32
bounces = 1
[candidates grid]
surface = ceiling
spacing = 0.8
type = lambertian
intensity = 300
aim = down
EOF
if ! "$LUXBAKE" "$d/venue.ini" -o "$d/venue.lpv" >"$d/bake.out" 2>&1; then
  bad "bake failed: $(cat "$d/bake.out")"; it_done; exit
fi
printf '[target floor]\nsurface = floor\nilluminance = 150\nimportance = 1\n' >"$d/t0.ini"
expect_exit 0 $LUXPAINT solve "$d/venue.lpv" --targets "$d/t0.ini" -o "$d/l0.ini" --state none
used0=$(printf '%s\n' "$out" | awk '$1 == "fixtures_used" { print $2 }')
[ "${used0:-0}" -gt 2 ] && ok || bad "uncapped solve uses only ${used0:-?} fixtures: nothing to cap"

{ cat "$d/t0.ini"; printf '[solve]\nmax_fixtures = 2\n'; } >"$d/t2.ini"
expect_exit 0 $LUXPAINT solve "$d/venue.lpv" --targets "$d/t2.ini" -o "$d/l2.ini" --state none
res=$out
expect_grep '^fixtures_cap 2$' "$res"
nz=$(awk -F= '/^\[/ { look = ($0 ~ /^\[look\]/) } look && NF == 2 && $2 + 0 > 0 { n++ } END { print n + 0 }' "$d/l2.ini")
[ "$nz" -le 2 ] && [ "$nz" -ge 1 ] && ok || bad "look has $nz fixtures on"
printf '%s\n' "$res" | awk -v u0="$used0" '
  $1 == "objective_uncapped" { f0 = $2 } $1 == "objective_capped" { f1 = $2 }
  $1 == "removed" { s += $3; n++; if ($3 < -1e-9 * (f0 + 1)) bad = 1 }
  $1 == "fixtures_uncapped" { fu = $2 }
  END { d = f1 - f0; e = s - d; if (e < 0) e = -e;
        exit !(!bad && n >= u0 - 2 && fu == u0 && d > 0 && e <= 1e-6 * (d > 1 ? d : 1)) }' \
  && ok || bad "removal report does not add up: $res"
expect_exit 0 $LUXPAINT plan "$d/venue.lpv" --look "$d/l2.ini" -o "$d/p2.csv"
[ "$(tail -n +2 "$d/p2.csv" | wc -l)" -eq "$nz" ] && ok || bad "plan rows"

{ cat "$d/t0.ini"; printf '[solve]\nfixture_cost = 1e30\n'; } >"$d/tc.ini"
expect_exit 0 $LUXPAINT solve "$d/venue.lpv" --targets "$d/tc.ini" -o "$d/lc.ini" --state none
expect_grep '^fixtures_used 0$' "$out"
{ cat "$d/t0.ini"; printf '[solve]\nfixture_cost = -1\n'; } >"$d/tb.ini"
expect_exit 2 $LUXPAINT solve "$d/venue.lpv" --targets "$d/tb.ini" -o "$d/lb.ini" --state none
expect_grep 'tb.ini:6: ' "$out"
it_done
