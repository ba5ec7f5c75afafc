# The two programs: --help, --version and the usage exit status of DESIGN.md.
. "$LUX_ROOT/tests/lib.sh"

expect_exit 0 $LUXPAINT --version
expect_grep '^luxpaint [0-9]+\.[0-9]+\.[0-9]+$' "$out"
expect_exit 0 $LUXPAINT --help
expect_grep 'exit status' "$out"
expect_exit 1 $LUXPAINT
expect_exit 1 $LUXPAINT frobnicate
expect_grep "unknown command 'frobnicate'" "$out"

if [ "$MODE" = arm ]; then
  skip luxbake "luxbake is host-only; the arm suite runs the runtime"
else
  expect_exit 0 "$LUXBAKE" --version
  expect_grep '^luxbake [0-9]+\.[0-9]+\.[0-9]+$' "$out"
  expect_exit 0 "$LUXBAKE" --help
  expect_exit 1 "$LUXBAKE"
fi
it_done
