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
    # the baker consumes the parsed venue.ini (config/venue_ini.h, candidates.h, grid_ini.h):
    # an edge the rule does not have yet, left for the engine refactor (issue 13)
    bake) echo "core config" ;;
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
it_done
