# luxpaint push end to end from the shell: the sample meeting room baked by luxbake, the
# simulated rack, a patch override, a fade with --verify, and the registers read back by
# mbpoll (0-based, -0) against values worked out by hand; a refused register is named
# (exit 3) and a patch conflict is refused with its line (exit 2).
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_push.$$
mkdir -p "$T"

if ! command -v mbpoll >/dev/null 2>&1; then
  skip it_push "mbpoll is not installed (tools/deps.sh host installs it)"; it_done; exit $?
fi
if ! "$LUXBAKE" "$LUX_ROOT/scenes/meeting/venue.ini" -o "$T/meeting.lpv" > "$T/bake.log" 2>&1; then
  bad "luxbake could not bake the meeting room: $(tail -n 1 "$T/bake.log")"; it_done; exit $?
fi

start_rack() {
  log=$1; shift
  $LUXPAINT rack --listen 127.0.0.1:0 --unit 1,2 --registers 16 "$@" > "$log" 2>&1 &
  pid=$!; port=""; i=0
  while [ $i -lt 600 ]; do
    port=$(sed -n 's/^listening on tcp:\/\/127\.0\.0\.1:\([0-9][0-9]*\)$/\1/p' "$log")
    [ -n "$port" ] && return 0
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1; i=$((i + 1))
  done
  bad "rack did not start: $(cat "$log")"; return 1
}
stop_rack() { kill -TERM "$pid"; wait "$pid"; }
# reg UNIT REGISTER: the value mbpoll reads, in $val.
reg() {
  val=$(timeout 20 mbpoll -m tcp -p "$port" -1 -0 -a "$1" -r "$2" -c 1 127.0.0.1 2>&1 |
        sed -n "s/^\[$2\]:[[:space:]]*\([0-9]*\)$/\1/p")
}

cat > "$T/look.ini" <<'LOOK'
[look]
PANEL1 = 0.5
PANEL2 = 0.25
PANEL3 = 0.12345
PANEL4 = 1
PANEL5 = 0
PANEL6 = 0.3333
LOOK
cat > "$T/patch.ini" <<'PATCH'
[luminaire PANEL2]
curve = square

[luminaire PANEL6]
unit_id = 2
register = 7
scale = 255
PATCH

if start_rack "$T/a.log"; then
  expect_exit 0 $LUXPAINT push "$T/look.ini" --venue "$T/meeting.lpv" --to "tcp://127.0.0.1:$port" \
    --patch "$T/patch.ini" --fade 0.3 --verify
  expect_grep '^verified 6$' "$out"
  expect_grep '^unconfirmed 0$' "$out"
  # by hand: .5 * 10000; sqrt(.25) * 10000; 1234.5 rounds up; full; black; 84.99 -> 85
  for want in "1 0 5000" "1 1 5000" "1 2 1235" "1 3 10000" "1 4 0" "2 7 85"; do
    set -- $want
    reg "$1" "$2"
    [ "$val" = "$3" ] && ok || bad "unit $1 register $2 reads '$val', expected $3"
  done
  reg 1 5
  [ "$val" = "0" ] && ok || bad "PANEL6's venue register should be untouched, reads '$val'"
  stop_rack
  expect_grep '^unit 1 reg 3: [0-9]+ -> 10000$' "$(cat "$T/a.log")"
fi

if start_rack "$T/b.log" --exception illegal --exception-range 3-3; then
  expect_exit 3 $LUXPAINT push "$T/look.ini" --venue "$T/meeting.lpv" --to "tcp://127.0.0.1:$port"
  expect_grep 'not confirmed: PANEL4 unit 1 register 3 \(wanted 10000, refused by the rack\)' "$out"
  n=$(printf '%s\n' "$out" | grep -c 'not confirmed: ')
  [ "$n" -eq 1 ] && ok || bad "exactly one register should be named, got $n: $out"
  stop_rack
fi

printf '[luminaire PANEL6]\nunit_id = 1\n\nregister = 0\n' > "$T/clash.ini"
expect_exit 2 $LUXPAINT push "$T/look.ini" --venue "$T/meeting.lpv" --patch "$T/clash.ini"
expect_grep "clash.ini:4: luminaire PANEL6: unit 1 register 0 is already luminaire PANEL1's" "$out"
it_done
