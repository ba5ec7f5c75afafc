# The arena fail-at-k sweep over the one start-up (core/engine.c engine_start through
# cli/lp_util.c lp_start) for every command that opens a venue, each with its own set of
# reservations: LUX_ARENA_FAIL_AT=k fails the k-th arena allocation of start-up, k = 1, 2,
# ... N (a start-up that succeeds prints "startup_allocs N" and exits 0 before doing
# anything, so the sweep never draws, pushes or serves). Every failing k: exit 4, a
# message naming the venue (the loader's "section S: no arena memory ..." or the engine's
# "arena exhausted during start-up"), no output written, nothing on stdout; k = N + 1
# succeeds. Under qemu five k per command (the first two, the middle, the last two).
# Under ASan every run also checks that nothing is left allocated (LeakSanitizer at
# exit). A clean run of each command (no knob) then does its work, so the sweep's command
# lines are known to be good ones (under qemu only for the commands that do not draw).
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_startup
rm -rf "$T"; mkdir -p "$T/out"
. "$LUX_ROOT/tests/room.sh"
write_small_venue "$T"
expect_exit 0 "$LUXBAKE" "$T/venue.ini" -o "$T/venue.lpv" --rays 16 --spacing 0.5
[ -s "$T/venue.lpv" ] || { bad "the room did not bake: $out"; it_done; exit $?; }
printf '[target floor]\nsurface = floor\nilluminance = 120\n' >"$T/targets.ini"
printf '[look]\nA = 0.6\nB = 0.3\n' >"$T/look.ini"

# the loader names the section it was reading, the engine the part it was taking
amsg="(section [A-Za-z_]+: no arena memory|arena exhausted during start-up)"

# steps N: the k to fail, 1..N (under qemu, where each start-up takes a second or so, the
# first two, the middle and the last two: the host and ASan suites sweep every k)
steps() {
  if [ "$MODE" = arm ] && [ "$1" -gt 6 ]; then echo "1 2 $(($1 / 2)) $(($1 - 1)) $1"
  else seq 1 "$1"; fi
}

# fails NAME WANT CMD...: the start-up allocations N (a start-up-only run with k beyond
# them prints startup_allocs N), then each k of steps N fails cleanly and k = N + 1 is
# the first that succeeds; WANT is the venue the messages must name. Sets n.
fails() {
  name=$1; want=$2; shift 2
  env LUX_ARENA_FAIL_AT=1000000 "$@" >"$T/stdout" 2>"$T/stderr"; rc=$?
  n=$(sed -n 's/^startup_allocs //p' "$T/stdout")
  [ "$rc" -eq 0 ] && [ -n "$n" ] && ok ||
    { bad "$name: the start-up-only run exited $rc: $(cat "$T/stdout" "$T/stderr")"; n=0; return; }
  for k in $(steps "$n"); do
    env LUX_ARENA_FAIL_AT=$k "$@" >"$T/stdout" 2>"$T/stderr"; rc=$?
    err=$(cat "$T/stderr")
    [ "$rc" -eq 4 ] && ok || bad "$name k=$k: exit $rc, expected 4: $err"
    printf '%s\n' "$err" | grep -qE "^$want: $amsg" && ok ||
      bad "$name k=$k: no start-up message naming the venue: $err"
    [ ! -s "$T/stdout" ] && ok || bad "$name k=$k: printed on stdout: $(cat "$T/stdout")"
    check_left "$name k=$k"
  done
  env LUX_ARENA_FAIL_AT=$((n + 1)) "$@" >"$T/stdout" 2>"$T/stderr"; rc=$?
  [ "$rc" -eq 0 ] && grep -q "^startup_allocs $n$" "$T/stdout" && ok ||
    bad "$name: k = N + 1 = $((n + 1)) did not start: exit $rc: $(cat "$T/stdout" "$T/stderr")"
  check_left "$name (start-up only)"
  echo "$name: $n start-up allocations, failed in turn: $(steps "$n" | wc -w)"
}

# check_left WHAT: no output written ($outs, the output folder, beside the demo venue)
check_left() {
  for f in $outs; do
    [ ! -e "$f" ] && ok || bad "$1: a failed start-up wrote $f"
  done
  left=$(ls -A "$T/out")
  [ -z "$left" ] && ok || bad "$1: files left in the output folder: $left"
  left=$(ls -A "$T/demo" | grep -v '^venue.lpv$')
  [ -z "$left" ] && ok || bad "$1: files left beside the demo venue: $left"
}

# sweep NAME OUTPUTS CMD...: OUTPUTS a space-separated list of files the command writes;
# after the sweep the same command line without the knob does its work and writes them
sweep() {
  name=$1; outs=$2; shift 2
  rm -rf "$T/out"; mkdir -p "$T/out"
  fails "$name" "$T/venue.lpv" "$@"
  rm -rf "$T/out"; mkdir -p "$T/out"
  # under qemu a command that draws through softpipe takes about a minute: its clean run
  # is left to the command's own script there (it_render, it_direct, it_plan, it_report)
  case $name in render_* | paint | solve_paint | plan | report | measure) [ "$MODE" = arm ] && return ;; esac
  env "$@" >"$T/stdout" 2>"$T/stderr"; rc=$?
  [ "$rc" -eq 0 ] && ok || bad "$name: the clean run exited $rc: $(cat "$T/stderr")"
  for f in $outs; do
    [ -s "$f" ] && ok || bad "$name: the clean run did not write $f"
  done
}

mkdir -p "$T/demo"; cp "$T/venue.lpv" "$T/demo/venue.lpv"
V=$T/venue.lpv
O=$T/out
sweep info "" $LUXPAINT info "$V"
sweep solve "$O/look.ini" $LUXPAINT solve "$V" --targets "$T/targets.ini" -o "$O/look.ini" \
  --state none
# solve with a [paint] section reserves the painter's block beside the fixtures' (a clean
# run draws the G-buffer: under qemu it is it_solve's)
{ cat "$T/targets.ini"; printf '[paint s]\nview = door\nstroke = 48,40,8,30\n'; } \
  >"$T/targets_paint.ini"
sweep solve_paint "$O/look.ini" $LUXPAINT solve "$V" --targets "$T/targets_paint.ini" \
  -o "$O/look.ini" --state none --memory 256M
sweep render_lit "$O/lit.png" $LUXPAINT render "$V" --look "$T/look.ini" --view door -o "$O/lit.png"
sweep render_error "$O/err.png" $LUXPAINT render "$V" --look "$T/look.ini" --view door \
  --mode error --targets "$T/targets.ini" -o "$O/err.png"
sweep render_isolux "$O/iso.png" $LUXPAINT render "$V" --look "$T/look.ini" --view door \
  --mode isolux -o "$O/iso.png"
cp "$T/targets.ini" "$T/paint.ini"
sweep paint "" $LUXPAINT paint "$V" --view door --stroke 48,40,8,30 --targets "$T/paint.ini" \
  --look "$T/look.ini"
# a failed start-up never appends: one [paint] section after the clean run (none under
# qemu, which skips it)
want=1; [ "$MODE" = arm ] && want=0
[ "$(grep -c '^\[paint ' "$T/paint.ini")" -eq "$want" ] && ok ||
  bad "paint: $(grep -c '^\[paint ' "$T/paint.ini") [paint] sections, expected $want"
sweep measure "" $LUXPAINT measure "$V" --look "$T/look.ini" --at 2,0,1.5 --normal 0,1,0
sweep grid "$O/grid.csv" $LUXPAINT measure "$V" --look "$T/look.ini" --grid desk -o "$O/grid.csv"
sweep plan "$O/plan.csv $O/plan.png" $LUXPAINT plan "$V" --look "$T/look.ini" -o "$O/plan.csv" \
  --png "$O/plan.png"
sweep report "$O/rep/index.html" $LUXPAINT report "$V" --look "$T/look.ini" -o "$O/rep"
# nnls has no venue: the engine's start-up without one (engine_start_plain), its named
# blocks A, b, weights, upper, x, solver and output buffer; the messages name the command
H='%%MatrixMarket matrix array real general'
printf '%s\n3 2\n1\n0\n0\n0\n1\n0\n' "$H" >"$T/A.mtx"
printf '%s\n3 1\n2\n-1\n5\n' "$H" >"$T/b.mtx"
printf '%s\n3 1\n1\n2\n1\n' "$H" >"$T/w.mtx"
printf '%s\n2 1\n1.5\ninf\n' "$H" >"$T/u.mtx"
rm -rf "$T/out"; mkdir -p "$T/out"; outs="$O/x.mtx"
fails nnls "luxpaint nnls" $LUXPAINT nnls "$T/A.mtx" "$T/b.mtx" --weights "$T/w.mtx" \
  --upper "$T/u.mtx" -o "$O/x.mtx"
[ "$n" -eq 7 ] && ok || bad "nnls: $n start-up allocations, expected 7 (one per block)"
env $LUXPAINT nnls "$T/A.mtx" "$T/b.mtx" --weights "$T/w.mtx" --upper "$T/u.mtx" \
  -o "$O/x.mtx" >"$T/stdout" 2>"$T/stderr" && [ -s "$O/x.mtx" ] && ok ||
  bad "nnls: the clean run failed: $(cat "$T/stderr")"
# push, serve and demo: start-up comes before any link, listener, rack or step; their
# clean runs need a rack or a client, so these sweep start-up only (their clean runs are
# it_push's, it_serve's and it_demo's); demo writes its files beside the venue
outs=""; rm -rf "$T/out"; mkdir -p "$T/out"
fails push "$V" $LUXPAINT push "$T/look.ini" --venue "$V" --to tcp://127.0.0.1:9
fails serve "$V" $LUXPAINT serve "$V" --listen 127.0.0.1:0
fails demo "$T/demo/venue.lpv" $LUXPAINT demo "$T/demo/venue.lpv" --port 0
it_done
