# luxpaint nnls on Matrix Market files: answers worked out by hand for separable problems,
# the key/value output, the iteration-cap exit, and every malformed input naming its line.
. "$LUX_ROOT/tests/lib.sh"
d=$LUX_TMP/it_nnls; rm -rf "$d"; mkdir -p "$d"
H='%%MatrixMarket matrix array real general'
C='%%MatrixMarket matrix coordinate real general'

# A = [1 0; 0 1; 0 0] (coordinate), b = (2, -1, 5): x = (2, 0), objective 1 + 25 = 26.
printf '%s\n%% identity on top\n3 2 2\n1 1 1\n2 2 1\n' "$C" >"$d/A.mtx"
printf '%s\n3 1\n2\n-1\n5\n' "$H" >"$d/b.mtx"
val() { sed -n "s/^$1 //p" <<EOF2
$2
EOF2
}
xval() { awk -v k="$2" 'NR > 2 && ++i == k { print $1 }' "$1"; }
near() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-10 * (1 + (b < 0 ? -b : b))) }'; }
chk() { if near "$1" "$2"; then ok; else bad "$3: got $1, expected $2"; fi; }

expect_exit 0 $LUXPAINT nnls "$d/A.mtx" "$d/b.mtx" -o "$d/x.mtx"
for k in iterations objective residual_norm kkt_max time_ms status; do expect_grep "^$k " "$out"; done
expect_grep '^status converged$' "$out"
chk "$(val objective "$out")" 26 objective
chk "$(val residual_norm "$out")" 5.0990195135927845 residual_norm
chk "$(xval "$d/x.mtx" 1)" 2 x1
chk "$(xval "$d/x.mtx" 2)" 0 x2
head -n 1 "$d/x.mtx" | grep -q '^%%MatrixMarket matrix array real general$' && ok || bad "x.mtx banner"

# Upper bound 1.5 on x1 (and inf on x2): x = (1.5, 0), objective 0.25 + 1 + 25.
printf '%s\n2 1\n1.5\ninf\n' "$H" >"$d/u.mtx"
expect_exit 0 $LUXPAINT nnls "$d/A.mtx" "$d/b.mtx" --upper "$d/u.mtx" -o "$d/x.mtx"
chk "$(val objective "$out")" 26.25 "bounded objective"
chk "$(xval "$d/x.mtx" 1)" 1.5 "bounded x1"
expect_grep '^at_upper 1$' "$out"

# Weights multiply rows and mu adds mu x^2: w1 = 2, mu = 1 gives x1 = 4*2/(4+1) = 1.6,
# objective 4*0.4^2 + 1 + 25 + 1.6^2 = 29.2.
printf '%s\n3 1\n2\n1\n1\n' "$H" >"$d/w.mtx"
expect_exit 0 $LUXPAINT nnls "$d/A.mtx" "$d/b.mtx" --weights "$d/w.mtx" --mu 1 -o "$d/x.mtx"
chk "$(xval "$d/x.mtx" 1)" 1.6 "weighted x1"
chk "$(val objective "$out")" 29.2 "weighted objective"

# A larger random problem converges; the cap of one change exits 4 with x written.
awk 'BEGIN { srand(7); m = 60; n = 40; print "%%MatrixMarket matrix array real general";
  print m, n; for (i = 0; i < m * n; i++) printf "%.17g\n", rand() }' >"$d/A2.mtx"
awk 'BEGIN { srand(8); print "%%MatrixMarket matrix array real general"; print 60, 1;
  for (i = 0; i < 60; i++) printf "%.17g\n", rand() }' >"$d/b2.mtx"
expect_exit 0 $LUXPAINT nnls "$d/A2.mtx" "$d/b2.mtx" -o "$d/x2.mtx"
expect_grep '^status converged$' "$out"
rm -f "$d/x3.mtx"
expect_exit 4 $LUXPAINT nnls "$d/A2.mtx" "$d/b2.mtx" --max-iter 1 -o "$d/x3.mtx"
expect_grep '^status not_converged$' "$out"
expect_grep 'iteration cap 1 reached' "$out"
[ "$(awk 'NR > 2' "$d/x3.mtx" | wc -l)" -eq 40 ] && ok || bad "capped run wrote no full x"

# Bad input: exit 2, FILE:LINE in the message, no output file.
bad_case() { # name file-content args... ; expects exit 2 and "name:line:"
  pat=$1; shift
  rm -f "$d/o.mtx"
  expect_exit 2 $LUXPAINT nnls "$@" -o "$d/o.mtx"
  expect_grep "$pat" "$out"
  [ ! -e "$d/o.mtx" ] && ok || bad "partial output for $pat"
  for t in "$d"/o.mtx.tmp.*; do [ -e "$t" ] && bad "temporary $t left for $pat"; done
}
printf '%s\n3 2\n1\n0\nnan\n0\n1\n0\n' "$H" >"$d/Anan.mtx"
bad_case 'Anan.mtx:5: .*NaN' "$d/Anan.mtx" "$d/b.mtx"
printf '%s\n3 2 1\n1 1 inf\n' "$C" >"$d/Ainf.mtx"
bad_case 'Ainf.mtx:3: .*infinite' "$d/Ainf.mtx" "$d/b.mtx"
printf '%s\n3 2 1\n4 1 1\n' "$C" >"$d/Aidx.mtx"
bad_case 'Aidx.mtx:3: .*outside' "$d/Aidx.mtx" "$d/b.mtx"
printf '%s\n3 2 2\n1 1 1\n' "$C" >"$d/Ashort.mtx"
bad_case 'Ashort.mtx:3: .*ends after 1' "$d/Ashort.mtx" "$d/b.mtx"
printf '%s\n3 2 0\n' '%%MatrixMarket matrix coordinate complex general' >"$d/Acx.mtx"
bad_case 'Acx.mtx:1: .*complex' "$d/Acx.mtx" "$d/b.mtx"
printf '%s\n%% c\n4 1\n1\n2\n3\n4\n' "$H" >"$d/b4.mtx"
bad_case 'b4.mtx:3: is 4 x 1, expected 3 x 1' "$d/A.mtx" "$d/b4.mtx"
printf '%s\n3 1\n1\n-2\n1\n' "$H" >"$d/wneg.mtx"
bad_case 'wneg.mtx:4: negative' "$d/A.mtx" "$d/b.mtx" --weights "$d/wneg.mtx"
printf '%s\n3 1\n1\ninf\n1\n' "$H" >"$d/winf.mtx"
bad_case 'winf.mtx:4: infinite' "$d/A.mtx" "$d/b.mtx" --weights "$d/winf.mtx"
printf '%s\n2 1\n-1\n1\n' "$H" >"$d/uneg.mtx"
bad_case 'uneg.mtx:3: negative' "$d/A.mtx" "$d/b.mtx" --upper "$d/uneg.mtx"
printf '%s\n2 1\n1\nnan\n' "$H" >"$d/unan.mtx"
bad_case 'unan.mtx:4: .*NaN' "$d/A.mtx" "$d/b.mtx" --upper "$d/unan.mtx"
printf '%s\n3 1\n1\n2\n' "$H" >"$d/u3.mtx"
bad_case 'u3.mtx:2: is 3 x 1, expected 2 x 1' "$d/A.mtx" "$d/b.mtx" --upper "$d/u3.mtx"
bad_case 'missing.mtx: cannot open' "$d/missing.mtx" "$d/b.mtx"
bad_case "--mu: '-1'" "$d/A.mtx" "$d/b.mtx" --mu -1

# An output that cannot be written is an I/O failure: exit 3.
expect_exit 3 $LUXPAINT nnls "$d/A.mtx" "$d/b.mtx" -o "$d/no/such/dir/x.mtx"
expect_grep 'x.mtx: cannot write' "$out"

# Usage errors: exit 1.
expect_exit 1 $LUXPAINT nnls "$d/A.mtx" "$d/b.mtx"
expect_exit 1 $LUXPAINT nnls "$d/A.mtx" "$d/b.mtx" -o "$d/o.mtx" --frob
expect_exit 0 $LUXPAINT nnls --help
it_done
