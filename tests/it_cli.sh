# The two programs: --help, --version and the usage exit status of DESIGN.md.
. "$LUX_ROOT/tests/lib.sh"

expect_exit 0 $LUXPAINT --version
expect_grep '^luxpaint [0-9]+\.[0-9]+\.[0-9]+$' "$out"
expect_exit 0 $LUXPAINT --help
expect_grep 'exit status' "$out"
expect_exit 1 $LUXPAINT
expect_exit 1 $LUXPAINT frobnicate
expect_grep "unknown command 'frobnicate'" "$out"

# every subcommand shares one argument parser: help, an unknown option, an option
# without its value, one positional too many
for c in solve render paint measure plan push demo nnls; do
  expect_exit 0 $LUXPAINT $c --help
  expect_grep "usage: luxpaint $c" "$out"
  expect_exit 1 $LUXPAINT $c a b c --bogus
  expect_exit 1 $LUXPAINT $c x.lpv --bogus
  expect_grep "luxpaint $c: unknown option '--bogus'" "$out"
done
expect_exit 1 $LUXPAINT solve x.lpv --targets
expect_grep "luxpaint solve: no value after '--targets'" "$out"
expect_exit 1 $LUXPAINT measure x.lpv y.lpv --look l.ini --at 0,0,0 --normal 0,0,1
expect_grep "luxpaint measure: unexpected argument 'y.lpv'" "$out"

if [ "$MODE" = arm ]; then
  skip luxbake "luxbake is host-only; the arm suite runs the runtime"
else
  expect_exit 0 "$LUXBAKE" --version
  expect_grep '^luxbake [0-9]+\.[0-9]+\.[0-9]+$' "$out"
  expect_exit 0 "$LUXBAKE" --help
  expect_exit 1 "$LUXBAKE"
fi
it_done
