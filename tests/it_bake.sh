# luxbake end to end: a good bake writes the .lpv and its key lines; bad input exits 2
# with one line naming the file and line, and leaves no .lpv (nor a temporary) behind.
. "$LUX_ROOT/tests/lib.sh"

d="$LUX_TMP/it_bake"
rm -rf "$d"; mkdir -p "$d"
cat >"$d/room.mtl" <<'M'
newmtl wall
Kd 0.5 0.5 0.5
M
cat >"$d/room.obj" <<'O'
mtllib room.mtl
usemtl wall
v -2 0 -2
v 2 0 -2
v 2 0 2
v -2 0 2
v -2 3 -2
v 2 3 -2
v 2 3 2
v -2 3 2
f 1 2 3
f 1 3 4
f 5 7 6
f 5 8 7
f 1 5 6
f 1 6 2
f 2 6 7
f 2 7 3
f 3 7 8
f 3 8 4
f 4 8 5
f 4 5 1
O
good() { # the venue file with one line replaced by $1 (or as is)
  cat <<I
[venue]
name = it room
model = room.obj
unit = m
up = y
[bake]
spacing = 0.5
rays = 64
bounces = auto
[material wall]
reflectance = 0.4
[luminaire L1]
type = spot
position = 0, 2.9, 0
aim = 0, 0, 0
intensity = 2000
beam = 40
register = 3
I
}
good >"$d/good.ini"

# a good bake
expect_exit 0 "$LUXBAKE" "$d/good.ini" -o "$d/good.lpv" --threads 2 --seed 3
expect_grep '^caches [0-9]+$' "$out"
expect_grep '^channels 1$' "$out"
expect_grep '^bounces [1-9][0-9]*$' "$out"
expect_grep '^reasons .*no visibility rays' "$out"
if [ -s "$d/good.lpv" ]; then ok; else bad "good.lpv not written"; fi
# stdout is only key lines: nothing from the importer
lines=$("$LUXBAKE" "$d/good.ini" -o "$d/good2.lpv" 2>/dev/null | grep -vcE '^[a-z0-9_]+ ')
if [ "$lines" -eq 0 ]; then ok; else bad "stdout carries $lines non key-value lines"; fi

# bad_case NAME PATTERN: bake $d/NAME.ini, expect exit 2, one stderr line matching, no output
bad_case() {
  rm -f "$d/$1.lpv"
  err=$("$LUXBAKE" "$d/$1.ini" -o "$d/$1.lpv" 2>&1 >/dev/null); rc=$?
  if [ "$rc" -eq 2 ]; then ok; else bad "$1: exit $rc, expected 2: $err"; fi
  n=$(printf '%s\n' "$err" | grep -c .)
  if [ "$n" -eq 1 ]; then ok; else bad "$1: $n lines on stderr: $err"; fi
  expect_grep "$2" "$err"
  if ls "$d" | grep -q "^$1\.lpv"; then bad "$1: left $(ls "$d" | grep "^$1\.lpv")"; else ok; fi
}

good | sed 's/^model = room.obj/model = missing.obj/' >"$d/missing.ini"
bad_case missing "missing.ini:3: model missing.obj: cannot open"

printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\n' >"$d/empty.obj"
good | sed 's/^model = room.obj/model = empty.obj/' | sed '/^\[material/,/^reflectance/d' >"$d/empty.ini"
bad_case empty "empty.obj: .*(no triangles|refused)"

sed 's/^v 2 3 2$/v 2 nan 2/' "$d/room.obj" >"$d/nan.obj"
good | sed 's/^model = room.obj/model = nan.obj/' >"$d/nan.ini"
bad_case nan "nan.obj:9: vertex coordinate is not finite"

good | sed 's/^reflectance = 0.4/reflectance = 1.2/' >"$d/refl.ini"
bad_case refl "refl.ini:11: reflectance: 1.2 is outside \[0, 0.99\]"

good | sed 's/^beam = 40/beem = 40/' >"$d/key.ini"
bad_case key "key.ini:17: unknown key 'beem' in \[luminaire\]"

{ good; printf '[lights]\nx = 1\n'; } >"$d/sect.ini"
bad_case sect "sect.ini:19: unknown section \[lights\]"

{ good; printf '[candidates grid]\nspacing = 1\n'; } >"$d/cand.ini"
bad_case cand "cand.ini:19: candidates grid: give surface, points or line"

good | sed 's/^\[material wall\]/[material nosuch]/' >"$d/mat.ini"
bad_case mat "mat.ini:10: material nosuch is not in the model"

printf 'IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 3 1 1 2 0.1 0.1 0\n1 1 100\n0 45\n' >"$d/trunc.ies"
good | sed 's/^type = spot/type = ies/; s/^intensity = 2000/ies = trunc.ies/; /^beam/d' >"$d/ies.ini"
bad_case ies "trunc.ies:[0-9]+: "

# usage errors are exit 1, a bad flag value exit 2 (the flag named)
expect_exit 1 "$LUXBAKE" "$d/good.ini"
expect_exit 2 "$LUXBAKE" "$d/good.ini" -o "$d/x.lpv" --rays zero
it_done
