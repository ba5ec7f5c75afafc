# Dependencies run one way: cli -> bake | render | config | hal -> core (and tests, bench
# and tools may use anything). Every #include "../DIR/..." of every source and header is
# checked against the folders its own folder may reach; a new edge against the rule fails
# here, naming the file, the line and the include.
. "$LUX_ROOT/tests/lib.sh"
cd "$LUX_ROOT" || exit 1
# folder: the folders it may include from (besides itself)
allowed() {
  case $1 in
    core) echo "" ;;
    hal) echo "core" ;;
    config) echo "core" ;;
    render) echo "core" ;;
    # the baker reads the parsed venue.ini as core/venue_spec.h; config/ fills it and
    # cli/lb_venue.c hands it over
    bake) echo "core" ;;
    cli) echo "core hal config render bake" ;;
  esac
}
n=0
for dir in core hal config render bake cli; do
  ok_dirs=" $(allowed $dir) "
  for f in "$dir"/*.c "$dir"/*.h "$dir"/*.cc; do
    [ -f "$f" ] || continue
    n=$((n + 1))
    viol=$(grep -n '^[[:space:]]*#[[:space:]]*include[[:space:]]*"\.\./' "$f" |
      while IFS= read -r line; do
        to=$(printf '%s\n' "$line" | sed -n 's|.*"\.\./\([a-z]*\)/.*|\1|p')
        case "$ok_dirs" in *" $to "*) ;; *) printf '%s:%s\n' "$f" "$line" ;; esac
      done)
    if [ -z "$viol" ]; then ok; else bad "against the dependency rule: $viol"; fi
  done
done
[ "$n" -gt 100 ] && ok || bad "only $n files checked"
# and a bare include of a sibling folder's header by name alone would slip past the
# check: every quoted include without ../ names a file in the same folder
for dir in core hal config render bake cli; do
  for f in "$dir"/*.c "$dir"/*.h; do
    [ -f "$f" ] || continue
    grep -o '^[[:space:]]*#[[:space:]]*include[[:space:]]*"[^./][^"]*"' "$f" | sed 's/.*"\(.*\)"/\1/' |
      while read -r h; do [ -f "$dir/$h" ] || echo "$f: \"$h\" is not in $dir/"; done >"$LUX_TMP/deps.$$"
    if [ -s "$LUX_TMP/deps.$$" ]; then bad "$(cat "$LUX_TMP/deps.$$")"; fi
  done
done
rm -f "$LUX_TMP/deps.$$"
# The same rule on the objects, which an include check alone would miss (a folder that
# declares a sibling's function itself): every symbol a folder's objects use from the
# code must be defined in the folder or one it may reach.
obj="$LUX_ROOT/build/${MODE:-host}/obj"
nm_defined() { for o in "$obj/$1"/*.o; do [ -f "$o" ] && nm -g --defined-only "$o"; done |
  awk 'NF >= 3 { print $3 }' | sort -u; }
for dir in core hal config render bake; do
  [ -n "$(ls "$obj/$dir"/*.o 2>/dev/null)" ] || {
    [ "$dir" = bake ] && [ "${MODE:-host}" = arm ] && continue  # the baker is host only
    bad "no objects in $obj/$dir (build first)"; continue; }
  nm -g --undefined-only "$obj/$dir"/*.o | awk 'NF >= 2 && $1 == "U" { print $2 }' |
    sort -u >"$LUX_TMP/deps_u.$$"
  for other in core hal config render bake cli; do
    [ "$other" = "$dir" ] && continue
    case " $(allowed "$dir") " in *" $other "*) continue ;; esac
    hit=$(nm_defined "$other" | comm -12 - "$LUX_TMP/deps_u.$$" | tr '\n' ' ')
    if [ -z "$hit" ]; then ok; else bad "$dir/ calls $other/ against the rule: $hit"; fi
  done
done
rm -f "$LUX_TMP/deps_u.$$"
# The renderer's context is private (issue 13): render/rnd_int.h is included by render/
# alone, and tile binning (render/rnd_bin.c) calls no GL, so its test links without it.
priv=$(grep -ln '#[[:space:]]*include[[:space:]]*"[./a-z]*rnd_int\.h"' cli/*.c cli/*.h core/* hal/* \
  config/* bake/* tests/*.c bench/*.c 2>/dev/null | tr '\n' ' ')
if [ -z "$priv" ]; then ok; else bad "render/rnd_int.h included outside render/: $priv"; fi
if [ -f "$obj/render/rnd_bin.o" ]; then
  gl=$(nm -g --undefined-only "$obj/render/rnd_bin.o" | awk '$1 == "U" && $2 ~ /^(gl|OSMesa)/ { print $2 }' |
    tr '\n' ' ')
  if [ -z "$gl" ]; then ok; else bad "render/rnd_bin.o calls GL: $gl"; fi
else
  bad "no $obj/render/rnd_bin.o (build first)"
fi
it_done
