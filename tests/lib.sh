# Helpers for integration scripts (tests/it_*.sh): checks that count, and the closing line.
# Scripts use $LUXPAINT (may carry a qemu prefix), $LUXBAKE, $LUX_TMP and $LUX_ROOT.
it_pass=0; it_fail=0; it_skip=0
ok()   { it_pass=$((it_pass + 1)); }
bad()  { it_fail=$((it_fail + 1)); echo "check failed: $*" >&2; }
skip() { it_skip=$((it_skip + 1)); echo "$1: skipped: $2" >&2; }
# expect_exit CODE CMD...: run CMD, check its exit status; its output is in $out.
# (helper variables start with _lib_ so they cannot clobber a script's own)
expect_exit() {
  _lib_want=$1; shift
  out=$("$@" 2>&1); _lib_got=$?
  if [ "$_lib_got" -eq "$_lib_want" ]; then ok; else
    bad "'$*' exited $_lib_got, expected $_lib_want: $out"; fi
}
# expect_grep PATTERN TEXT: the text matches the extended regex.
expect_grep() {
  if printf '%s\n' "$2" | grep -qE -- "$1"; then ok; else bad "no match for '$1' in: $2"; fi
}
it_done() { echo "$it_pass passed, $it_fail failed, $it_skip skipped"; [ "$it_fail" -eq 0 ]; }
