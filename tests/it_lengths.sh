# Function and file lengths (issue 13): tools/lengths.py lists C functions over 150 lines
# and files over 1,200 lines in core/ bake/ render/ config/ hal/ cli/; this fails when one
# is there that tools/lengths.allow does not name. The detector is tried first on fixtures
# whose lengths are known by construction: a 151-line function is caught and a 150-line
# one not, with braces in strings, character constants, comments and macros that would
# move its end if they were counted, in ANSI and K&R style, beside data in braces.
. "$LUX_ROOT/tests/lib.sh"
cd "$LUX_ROOT" || exit 1
LEN="/usr/bin/python3 $LUX_ROOT/tools/lengths.py"
fx="$LUX_TMP/lengths.$$"
rm -rf "$fx"
mkdir -p "$fx"

# body N NAME: N lines of statements, some carrying braces the detector must not count
body() {
  i=0
  while [ "$i" -lt "$1" ]; do
    case $((i % 6)) in
      0) echo '    x += (int)sizeof "}}";' ;;
      1) echo "    x += '}' + '{';  /* } } */" ;;
      2) echo '    x++; // }' ;;
      3) echo '    if (x > 3) { x--; }' ;;
      4) echo '    x += (int)sizeof "\"}";' ;;
      5) echo '    x ^= 1; /* { */' ;;
    esac
    i=$((i + 1))
  done
}
# ansi NAME N: a function of exactly N lines, its type on a line of its own
ansi() { printf 'static int\n%s(int x)\n{\n' "$1"; body $(($2 - 5)); printf '    return x;\n}\n'; }
# kr NAME N: the same in K&R style (parameter declarations between ')' and '{')
kr() { printf 'int %s(x, s)\n    int x;\n    char *s;\n{\n' "$1"; body $(($2 - 7)); printf '    (void)s;\n    return x;\n}\n'; }
# data N: an initializer and a struct of N lines each (not functions)
data() {
  printf 'static const int table[] = {\n'; i=2; while [ "$i" -lt "$1" ]; do echo '    1,'; i=$((i + 1)); done; echo '};'
  printf 'struct big {\n'; i=2; while [ "$i" -lt "$1" ]; do echo "    int f$i;"; i=$((i + 1)); done; echo '};'
}
{
  echo '#include <stddef.h>'
  echo '#define OPEN {  /* a macro opening a block: not counted either */'
  echo 'static const char *brace = "{";  /* an open brace in a string: not a block */'
  ansi a150 150
  echo "static const char close = '}';"
  ansi a151 151
  data 160
  kr k150 150
  echo '/* a comment with braces } { between functions */'
  kr k151 151
  echo 'int proto(int y);'
  printf '__attribute__((target_clones("avx2", "default"))) static int\nattr151(int x)\n{\n'; body 146; printf '    return x;\n}\n'
  echo 'static int tail(void) { return 0; }'
} >"$fx/fixture.c"
out=$($LEN "$fx/fixture.c" 2>&1)
expect_grep "fixture.c:[0-9]+: function a151 is 151 lines" "$out"
expect_grep "fixture.c:[0-9]+: function k151 is 151 lines" "$out"
expect_grep "fixture.c:[0-9]+: function attr151 is 151 lines" "$out"
n=$(printf '%s\n' "$out" | grep -c 'function')
[ "$n" -eq 3 ] && ok || bad "fixture: $n functions over 150, expected a151, k151, attr151 only: $out"
# lengths and names of all of them, against the line numbers the fixture was written with
all=$($LEN --func 0 "$fx/fixture.c" 2>&1 | sed -n 's/.*function \([a-z0-9]*\) is \([0-9]*\) lines.*/\1=\2/p' | tr '\n' ' ')
[ "$all" = "a150=150 a151=151 k150=150 k151=151 attr151=151 tail=1 " ] && ok ||
  bad "fixture lengths: '$all'"
# its first line: a151's type line, where the fixture put it
want=$(grep -n '^a151(int x)$' "$fx/fixture.c" | cut -d: -f1)
expect_grep "fixture.c:$((want - 1)): function a151" "$out"

# files: 1,201 lines over, 1,200 not
awk 'BEGIN { for (i = 0; i < 1200; i++) print "int v" i ";" }' >"$fx/f1200.c"
{ cat "$fx/f1200.c"; echo 'int last;'; } >"$fx/f1201.h"
out=$($LEN "$fx/f1200.c" "$fx/f1201.h" 2>&1)
expect_grep "f1201.h: file is 1201 lines \(over 1200\)" "$out"
case $out in *f1200.c*) bad "a 1,200-line file reported: $out" ;; *) ok ;; esac

# the allow-list: an entry covers its finding, one without an issue is refused, a finding
# not on it fails
printf '%s:a151  issue 13 fixture\n%s:k151 issue 13\n%s:attr151 issue 13\n' \
  "$fx/fixture.c" "$fx/fixture.c" "$fx/fixture.c" >"$fx/allow"
expect_exit 0 $LEN --allow "$fx/allow" "$fx/fixture.c"
expect_grep "allowed: .*function a151" "$out"
sed '2d' "$fx/allow" >"$fx/allow2"
expect_exit 1 $LEN --allow "$fx/allow2" "$fx/fixture.c"
expect_grep "function k151 is 151" "$out"
printf '%s:a151\n' "$fx/fixture.c" >"$fx/allow3"
expect_exit 2 $LEN --allow "$fx/allow3" "$fx/fixture.c"
expect_grep "allow3:1: entry .* names no issue" "$out"
printf '%s:gone  issue 13\n' "$fx/fixture.c" >>"$fx/allow"
expect_exit 0 $LEN --allow "$fx/allow" "$fx/fixture.c"
expect_grep "stale: .*fixture.c:gone" "$out"

# the tree itself
expect_exit 0 $LEN --allow tools/lengths.allow core bake render config hal cli
[ "$_lib_got" -eq 0 ] || echo "$out" >&2
n=$($LEN --func 0 bake 2>/dev/null | grep -c function)
[ "$n" -gt 100 ] && ok || bad "only $n functions found in bake/"
rm -rf "$fx"
it_done
