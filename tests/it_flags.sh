# One rule for bad flag values, every command: a numeric flag given a value that is not a
# number, not finite, or out of its range is exit 2 with a message naming the flag (and
# nothing started or written). Every numeric flag of every luxpaint command and of luxbake
# is swept with the values below, on inputs that are otherwise valid.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_flags
rm -rf "$T"; mkdir -p "$T"
. "$LUX_ROOT/tests/room.sh"
write_small_venue "$T"
expect_exit 0 "$LUXBAKE" "$T/venue.ini" -o "$T/venue.lpv" --rays 8 --spacing 1
[ -s "$T/venue.lpv" ] || { bad "the flag room did not bake: $out"; it_done; exit $?; }
printf '[target floor]\nsurface = floor\nilluminance = 100\n' >"$T/targets.ini"
printf '[look]\nA = 0.5\n' >"$T/look.ini"
printf '%%%%MatrixMarket matrix array real general\n1 1\n1\n' >"$T/A.mtx"
cp "$T/A.mtx" "$T/b.mtx"
V=$T/venue.lpv

# not numbers, not finite, out of every range
common="abc 1x nan inf 1e999"
# sweep NAME "VALUES" PROGRAM ARGS... (the flag and a bad value are appended)
sweep() {
  name=$1 flag=$2 vals="$common $3" prog=$4; shift 4
  for v in $vals; do
    rm -rf "$T/out."*
    if [ "$prog" = luxbake ]; then
      res=$(timeout 120 "$LUXBAKE" "$@" "$flag" "$v" 2>&1); rc=$?
    else
      res=$(timeout 120 $LUXPAINT "$@" "$flag" "$v" 2>&1); rc=$?
    fi
    [ "$rc" -eq 2 ] && ok || bad "$name $flag '$v': exit $rc, expected 2: $res"
    printf '%s\n' "$res" | grep -qF -- "$flag" && ok || bad "$name $flag '$v': the flag is not named: $res"
    if ls "$T"/out.* >/dev/null 2>&1; then bad "$name $flag '$v' wrote an output"; fi
  done
}
S="solve $V --targets $T/targets.ini -o $T/out.ini --state none"
sweep solve --mu "-1" luxpaint $S
sweep solve --memory "0 -5 64Q" luxpaint $S
R="render $V --look $T/look.ini -o $T/out.png"
sweep render --size "0x10 10 -4x4 99999x10" luxpaint $R --view door
sweep render --exposure "99 -99" luxpaint $R --view door
sweep render --fov "0 180 -10" luxpaint $R --eye 2,1.5,2.9 --target 2,0,0
sweep render --eye "1,2 1,2,x 1,2,3,4" luxpaint $R --target 2,0,0
sweep render --target "1,2 1,2,x" luxpaint $R --eye 2,1.5,2.9
sweep render --probe "1 -1,5 1,x" luxpaint $R --view door
sweep paint --stroke "1,2,3 1,2,3,x 1,2,3,4,5" luxpaint paint $V --view door --targets "$T/targets.ini"
M="measure $V --look $T/look.ini"
sweep measure --at "1,2 1,2,x" luxpaint $M --normal 0,1,0
sweep measure --normal "1,2 0,0,0" luxpaint $M --at 1,0,1
sweep nnls --mu "-1" luxpaint nnls "$T/A.mtx" "$T/b.mtx" -o "$T/out.mtx"
sweep nnls --max-iter "0 -3 2.5" luxpaint nnls "$T/A.mtx" "$T/b.mtx" -o "$T/out.mtx"
P="push $T/look.ini --venue $V --to tcp://127.0.0.1:9"
sweep push --fade "-1 1e9" luxpaint $P
sweep push --tick "0 -5" luxpaint $P
sweep push --hold "-1" luxpaint $P
sweep push --timeout "0 -1 2.5" luxpaint $P
sweep push --retries "-1 2.5" luxpaint $P
# serve checks its flags before it makes the looks folder or listens
Q="serve $V --listen 127.0.0.1:0 --looks $T/out.looks"
sweep serve --memory "0 -5 64Q" luxpaint $Q
sweep serve --max-size "0x10 10 -4x4 99999x10" luxpaint $Q
sweep serve --direct "pixels cached" luxpaint $Q
sweep serve --listen "nowhere :80 host:99999" luxpaint serve $V --looks $T/out.looks
K="rack --listen 127.0.0.1:0 --exit-after-idle 1"
for f in --registers --max-clients --unit --delay --delay-first --drop-after --down \
         --reboot-after --exception-times --refuse; do
  sweep rack $f "-1 2.5" luxpaint $K
done
sweep rack --exit-after-idle "-1" luxpaint rack --listen 127.0.0.1:0
sweep rack --exception-range "5-2 x-3" luxpaint $K --exception illegal
D="demo $V --out $T/out.d"
sweep demo --port "-1 70000 2.5" luxpaint $D
sweep demo --fade "-1" luxpaint $D
B="$T/venue.ini -o $T/out.lpv"
sweep luxbake --spacing "0 -1" luxbake $B
sweep luxbake --rays "0 -1 2.5" luxbake $B
sweep luxbake --bounces "-1 2.5 auto2" luxbake $B
sweep luxbake --threads "0 -1" luxbake $B
sweep luxbake --seed "-1 2.5" luxbake $B
it_done
