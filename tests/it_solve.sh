# luxpaint solve and info on venues written by `test_solve --fixture` (closed-form S):
# the round trip recovers the known look, bad targets and a look for another venue are
# exit 2 naming file and line with no output written, an over-budget venue is exit 4
# with the needs/budget message, the sweep marks one knee, a repeated solve is identical.
. "$LUX_ROOT/tests/lib.sh"

bin=$(printf '%s\n' "$LUXPAINT" | awk '{print $NF}')
fixture="$(dirname "$(dirname "$bin")")/tests/test_solve"
d="$LUX_TMP/it_solve"
rm -rf "$d"; mkdir -p "$d"
if [ ! -x "$fixture" ] || ! $RUNNER "$fixture" --fixture "$d"; then
  bad "test_solve --fixture could not write the fixture venues ($fixture)"
  it_done; exit $?
fi
cd "$d" || exit 1

# info: counts from the file, memory against the budget
expect_exit 0 $LUXPAINT info venue.lpv
expect_grep '^name fixture$' "$out"
expect_grep '^caches 79$' "$out"
expect_grep '^luminaires 6$' "$out"
expect_grep '^channels 1$' "$out"
expect_grep '^load_bytes [0-9]+$' "$out"
expect_grep '^memory_budget 67108864$' "$out"
expect_grep '^cond_estimate ' "$out"
expect_exit 0 $LUXPAINT info small_budget.lpv
expect_grep '^budget_ok no$' "$out"
expect_exit 1 $LUXPAINT info
expect_exit 2 $LUXPAINT info missing.lpv

# the round trip: levels within half a register step (square law: 1e-4) of the truth
expect_exit 0 $LUXPAINT solve venue.lpv --targets roundtrip.ini -o look.ini
for k in luminaires_used iterations time_ms objective residual_weighted \
         residual_unweighted e_snr worst_miss_lux worst_miss_cache worst_miss_surface \
         worst_miss_position quantisation_extra_error mu; do
  expect_grep "^$k " "$out"
done
expect_grep '^luminaires_used 5$' "$out"
expect_grep '^strokes 1$' "$out"
worst=$(awk 'NR==FNR { t[$1] = $2; next }
             /=/ && ($1 in t) { d = $3 - t[$1]; if (d < 0) d = -d; if (d > w) w = d }
             END { printf "%.9f", w + 0 }' truth.txt look.ini)
if awk "BEGIN { exit !($worst <= 0.000101) }"; then ok; else bad "round trip off by $worst"; fi
n=$(grep -c ' = ' look.ini)
[ "$n" -ge 6 ] && ok || bad "look.ini has $n level lines"

# solve is repeatable: the same targets are no new stroke
cp look.ini look1.ini
expect_exit 0 $LUXPAINT solve venue.lpv --targets roundtrip.ini -o look.ini
expect_grep '^strokes 1$' "$out"
cmp -s look.ini look1.ini && ok || bad "a repeated solve changed the look"
[ -f roundtrip.ini.state ] && ok || bad "no state file next to the targets"
# a changed target is the next stroke; a damaged state file is named, exit 2
cp roundtrip.ini rt2.ini
cp roundtrip.ini.state rt2.ini.state
printf '[target cyc]\nsurface = cyc\nilluminance = 40\n' >>rt2.ini
expect_exit 0 $LUXPAINT solve venue.lpv --targets rt2.ini -o rt2_look.ini
expect_grep '^strokes 2$' "$out"
printf 'garbage' >rt2.ini.state
expect_exit 2 $LUXPAINT solve venue.lpv --targets rt2.ini -o rt3_look.ini
expect_grep '^rt2.ini.state: ' "$out"
[ ! -e rt3_look.ini ] && ok || bad "a failed solve wrote rt3_look.ini"

# the mu sweep: 21 rows, one knee (or none said so), the look solved at it
cat >stage.ini <<'EOF'
[target stage]
surface = stage_floor
illuminance = 300
[target cyc]
surface = cyc
luminance = 30
importance = 2
EOF
expect_exit 0 $LUXPAINT solve venue.lpv --targets stage.ini -o sweep.ini --mu-sweep --state none
rows=$(printf '%s\n' "$out" | grep -c '^sweep ')
[ "$rows" -eq 21 ] && ok || bad "sweep printed $rows rows"
knees=$(printf '%s\n' "$out" | grep -c '^sweep .* knee$')
if [ "$knees" -eq 1 ]; then
  expect_grep '^mu_source knee of the sweep$' "$out"
else
  expect_grep '^knee_mu n/a$' "$out"
fi
expect_exit 0 $LUXPAINT solve venue.lpv --targets stage.ini -o mu.ini --mu 0.5 --state none
expect_grep '^mu 0.5$' "$out"
expect_grep '^mu_source command line$' "$out"

# a colour target in the three-channel venue
printf '[target cyc]\nsurface = cyc\nilluminance = 80\ncolor = 1, 0.7, 0.5\n' >rgb.ini
expect_exit 0 $LUXPAINT solve venue3.lpv --targets rgb.ini -o rgb_look.ini --state none
expect_grep '^worst_miss_channel [rgb]$' "$out"

# bad targets: exit 2, FILE:LINE, nothing written
printf '[target a]\nilluminance = 10\nsurface = nosuch\n' >bad1.ini
printf '[target a]\nsurface = cyc\nilluminance = -3\n' >bad2.ini
printf '[target a]\nsurface = cyc\nilluminance = nan\n' >bad3.ini
printf '; nothing asked for\n' >bad4.ini
printf '[paint p]\nview = front\nstroke = 1, 2, 3, 4\n' >bad5.ini
expect_exit 2 $LUXPAINT solve venue.lpv --targets bad1.ini -o bad.ini
expect_grep "^bad1.ini:3: unknown surface 'nosuch'" "$out"
expect_exit 2 $LUXPAINT solve venue.lpv --targets bad2.ini -o bad.ini
expect_grep '^bad2.ini:3: illuminance must be zero or positive' "$out"
expect_exit 2 $LUXPAINT solve venue.lpv --targets bad3.ini -o bad.ini
expect_grep '^bad3.ini:3: illuminance must be a finite number' "$out"
expect_exit 2 $LUXPAINT solve venue.lpv --targets bad4.ini -o bad.ini
expect_grep '^bad4.ini:1: no targets' "$out"
# bad [paint] input: the parser's line, and the painter's errors at the section's line
printf '[target a]\nsurface = cyc\nilluminance = 10\n[paint p]\nview = front\nstroke = 1, 2, 0, 4\n' >bad6.ini
printf '[target a]\nsurface = cyc\nilluminance = 10\n\n[paint p]\nview = nowhere\nstroke = 1, 2, 3, 4\n' >bad7.ini
expect_exit 2 $LUXPAINT solve venue.lpv --targets bad6.ini -o bad.ini --memory 256M
expect_grep '^bad6.ini:6: stroke must be X, Y, R, L' "$out"
expect_exit 2 $LUXPAINT solve venue.lpv --targets bad7.ini -o bad.ini --memory 256M
expect_grep "^bad7.ini:5: paint 'p': .*nowhere" "$out"
[ ! -e bad.ini ] && ok || bad "a failed solve wrote bad.ini"
[ ! -e bad1.ini.state ] && ok || bad "a failed solve wrote a state file"

# a starting look made for another venue
printf '[meta]\nvenue = other\n[look]\nL00 = 0.5\n' >other.ini
expect_exit 2 $LUXPAINT solve venue.lpv --targets stage.ini --look other.ini -o bad.ini
expect_grep '^other.ini:[0-9]+: ' "$out"
[ ! -e bad.ini ] && ok || bad "a failed solve wrote bad.ini"
# strokes painted by `luxpaint paint` ([paint] sections) are relit and solved for
printf '[target cyc]\nsurface = cyc\nilluminance = 50\n' >painted.ini
expect_exit 0 $LUXPAINT paint venue.lpv --view front --stroke 640,500,120,20 --targets painted.ini
expect_exit 0 $LUXPAINT solve venue.lpv --targets painted.ini -o painted_look.ini --memory 256M
expect_grep '^importance_history painter$' "$out"
n=$(printf '%s\n' "$out" | sed -n 's/^targeted_caches //p')
[ "${n:-0}" -gt 12 ] && ok || bad "painting added no targets to the 12 cyc caches ($n)"
# serve --targets: the same parse and painter at start-up; a bad [paint] section stops it
# before it listens, naming the line; a good one starts it (one start: cheap under qemu)
expect_exit 2 $LUXPAINT serve venue.lpv --listen 127.0.0.1:0 --targets bad7.ini --memory 256M
expect_grep "^bad7.ini:5: paint 'p': .*nowhere" "$out"
printf '[target cyc]\nsurface = cyc\nilluminance = 50\n[paint a]\nview = front\nstroke = 640,500,40,20\n' >served.ini
: >serve.log
$LUXPAINT serve venue.lpv --listen 127.0.0.1:0 --targets served.ini --memory 256M >serve.log 2>&1 &
spid=$!
i=0
while [ $i -lt 1200 ] && ! grep -q '^open http' serve.log && kill -0 $spid 2>/dev/null; do
  sleep 0.5; i=$((i + 1))
done
grep -q '^open http' serve.log && ok || bad "serve --targets with a [paint] section: $(cat serve.log)"
kill $spid 2>/dev/null; wait $spid 2>/dev/null
# a look for this venue is accepted as the starting light
expect_exit 0 $LUXPAINT solve venue.lpv --targets stage.ini --look look1.ini -o start.ini --state none

# over budget: refused before loading, exit 4, the message, nothing written
expect_exit 4 $LUXPAINT solve small_budget.lpv --targets roundtrip.ini -o bad.ini
expect_grep '^small_budget.lpv: needs [0-9.]+ MiB, budget is [0-9.]+ MiB' "$out"
[ ! -e bad.ini ] && ok || bad "an over-budget solve wrote bad.ini"
expect_exit 4 $LUXPAINT solve venue.lpv --targets roundtrip.ini -o bad.ini --memory 1K
expect_grep 'budget is 0.000977 MiB' "$out"
expect_exit 0 $LUXPAINT solve small_budget.lpv --targets roundtrip.ini -o big.ini --memory 64M --state none

# the shipped sample venues: their targets files parse against their own bakes and solve
# (luxbake is built for the host in every suite: test-arm builds MODE=host first)
for sc in meeting gallery; do
  ini="$LUX_ROOT/scenes/$sc/venue.ini"
  if "$LUXBAKE" "$ini" -o "$sc.lpv" --rays 64 --threads 2 >/dev/null 2>&1; then
    cp "$LUX_ROOT/scenes/$sc/targets.ini" "$sc-targets.ini"
    expect_exit 0 $LUXPAINT solve "$sc.lpv" --targets "$sc-targets.ini" -o "$sc-look.ini"
    expect_grep '^luminaires_used [1-9]' "$out"
    expect_grep '^targeted_caches [1-9]' "$out"
  else
    bad "luxbake could not bake scenes/$sc"
  fi
done

# usage
expect_exit 1 $LUXPAINT solve venue.lpv -o x.ini
expect_exit 2 $LUXPAINT solve venue.lpv --targets stage.ini -o x.ini --mu -1
expect_grep "--mu" "$out"
expect_exit 2 $LUXPAINT solve venue.lpv --targets stage.ini -o x.ini --memory lots
it_done
