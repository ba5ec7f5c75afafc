# `luxpaint demo --ola` (what `make demo` runs when olad is installed): the look goes to
# the simulated rack and to an OLA universe in one push; olad is started here as make demo
# starts it (tools/ola_dummy.sh: unprivileged, Dummy only). Both read-back tables are
# checked: the Modbus half against the venue's laws at scale 10000 (as it_demo.sh), the DMX
# half against round(255 c) / round(65535 c) worked out here from the printed level (c =
# L or sqrt L), and the DMX table's own "law" column equal to what olad holds.
. "$LUX_ROOT/tests/lib.sh"
. "$LUX_ROOT/tools/ola_dummy.sh"
T=$LUX_TMP/it_demo_ola
mkdir -p "$T"
if [ "$MODE" = arm ]; then
  skip it_demo_ola "the demo's child processes cannot start under qemu-user"; it_done; exit $?
fi
if ! ola_start; then
  skip it_demo_ola "$ola_why"; it_done; exit $?
fi
trap 'ola_stop' EXIT
ola_patch_dummy 1 && ok || bad "could not patch the Dummy port to universe 1"
venue=$T/blackbox.lpv
if ! "$LUXBAKE" "$LUX_ROOT/scenes/blackbox/venue.ini" -o "$venue" --rays 64 >"$T/bake.out" 2>&1; then
  bad "luxbake could not bake the black box: $(tail -n 1 "$T/bake.out")"; it_done; exit $?
fi
port=$(free_port)
expect_exit 0 $LUXPAINT demo "$venue" --targets "$LUX_ROOT/scenes/blackbox/targets.ini" \
  --out "$T" --view stage --stroke 640,520,60,70 --fade 0.3 --port "$port" \
  --ola "ola://127.0.0.1:$ola_rpc/1"
log=$out
expect_grep '^confirmed 20$' "$log"
expect_grep '^dmx_sent_universes 1$' "$log"
laws=$(awk '/^\[luminaire /{n=$2; sub(/\]/, "", n)} /^curve *=/{print n, $3}' \
  "$LUX_ROOT/scenes/blackbox/venue.ini")
mb=$(printf '%s\n' "$log" | awk '/^luminaire +level +unit/{t=1; next} /^$/{t=0} t && NF==5')
dmx=$(printf '%s\n' "$log" | awk '/^luminaire +level +universe/{t=1; next} /^$/{t=0} t && NF==6')
[ "$(printf '%s\n' "$mb" | grep -c .)" -eq 20 ] && ok || bad "Modbus table: $mb"
[ "$(printf '%s\n' "$dmx" | grep -c .)" -eq 20 ] && ok || bad "DMX table: $dmx"
wrong=$(printf '%s\n%s\n%s\n%s\n%s\n' "$laws" "---" "$mb" "===" "$dmx" | awk '
  $0 == "---" {part = 1; next}
  $0 == "===" {part = 2; next}
  NF == 0 {next}
  part == 0 {law[$1] = $2; next}
  {
    L = $2; sq = law[$1] == "square"; c = sq ? sqrt(L) : L
    full = part == 1 ? 10000 : (index($4, "+") ? 65535 : 255)
    got = part == 1 ? $5 : $5
    # the table prints L to 4 places: allow that rounding through the law
    tol = 0.5 + 0.00005 * full * (sq && L > 0 ? 1 / (2 * sqrt(L)) : 1)
    d = got - c * full; if (d < 0) d = -d
    if (d > tol) print $1 " level " L " read back " got " want " c * full
    if (part == 2 && $5 != $6) print $1 " olad holds " $5 " the law says " $6
  }')
[ -z "$wrong" ] && ok || bad "read-back differs from the laws: $wrong"
ola_stop
trap - EXIT
it_done
