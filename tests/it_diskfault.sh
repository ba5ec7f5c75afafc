# Disk faults on every output of every command: each program's writes go through
# core/afile over hal/fs.c, and LUX_FS_FAULT=OP:N makes the N-th call of OP fail (create:
# EACCES; write: a short write, then the disk is full; sync, close, rename: EIO). A clean
# run with LUX_FS_FAULT=count gives the calls each command makes; then every create,
# sync, close and rename call, and the first, second, middle and last two writes, fail in
# turn (under qemu, each op's last call only; a command that draws, its last rename only). Each time: exit 3, a message naming the
# output the fault hit (the fault layer names it on its own fs_fault line, outside the
# command's messages), that file still holding its previous contents, and no temporary
# left beside it.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_diskfault
rm -rf "$T"; mkdir -p "$T/out"
. "$LUX_ROOT/tests/room.sh"
write_small_venue "$T"
expect_exit 0 "$LUXBAKE" "$T/venue.ini" -o "$T/venue.lpv" --rays 16 --spacing 0.5
[ -s "$T/venue.lpv" ] || { bad "the fault room did not bake: $out"; it_done; exit $?; }
printf '[target floor]\nsurface = floor\nilluminance = 120\n' >"$T/targets.ini"
printf '[look]\nA = 0.6\nB = 0.3\n' >"$T/look.ini"
printf '%%%%MatrixMarket matrix array real general\n3 2\n1\n0\n1\n0\n1\n1\n' >"$T/A.mtx"
printf '%%%%MatrixMarket matrix array real general\n3 1\n1\n2\n3\n' >"$T/b.mtx"

# call PROGRAM ARGS...: run with $fault in the environment; exit status in rc, stderr in err
call() {
  prog=$1; shift
  if [ "$prog" = luxbake ]; then set -- "$LUXBAKE" "$@"; else set -- $LUXPAINT "$@"; fi
  env LUX_FS_FAULT="$fault" "$@" >"$T/stdout" 2>"$T/stderr"; rc=$?
  err=$(cat "$T/stderr")
}

# prepare NAME: the outputs' previous contents (what a fault must leave in place)
prepare() {
  rm -rf "$T/out"; mkdir -p "$T/out"
  for f in $outputs; do
    case $f in
      *targets.ini) cp "$T/targets.ini" "$f" ;;        # paint rewrites its targets file
      *.state) cp "$T/prev.state" "$f" ;;              # solve reads its state back first
      *) printf 'previous %s\n' "$(basename "$f")" >"$f" ;;
    esac
  done
}

# sweep NAME PROGRAM ARGS...: the command's outputs are in $outputs
sweep() {
  name=$1; shift
  case $name in render_* | paint | plan | report) draws=1 ;; *) draws=0 ;; esac
  prepare; fault=count; call "$@"
  if [ "$rc" -ne 0 ]; then bad "$name: the clean run exited $rc: $err"; return; fi
  calls=$(printf '%s\n' "$err" | sed -n 's/^fs_calls //p')
  [ -n "$calls" ] && ok || { bad "$name: no fs_calls line: $err"; return; }
  runs=0
  for op in create write sync close rename; do
    n=$(printf '%s\n' "$calls" | awk -v op="$op" '{ for (i = 1; i < NF; i++) if ($i == op) print $(i + 1) }')
    if [ "$MODE" = arm ] && [ "$n" -gt 0 ]; then
      # under qemu a command that draws through softpipe takes about a minute: there each
      # op fails at its last call only (the last output), and a drawing command ($draws)
      # only at its last rename; the host and ASan suites sweep every call of every op
      [ "$draws" = 1 ] && [ "$op" != rename ] && continue
      steps=$n
    elif [ "$op" = write ] && [ "$n" -gt 6 ]; then
      steps="1 2 $((n / 2)) $((n - 1)) $n"
    else
      steps=$(seq 1 "$n")
    fi
    for k in $steps; do
      prepare; fault="$op:$k"; call "$@"; runs=$((runs + 1))
      hit=$(printf '%s\n' "$err" | sed -n 's/.*; fs_fault [a-z]* #[0-9]* on //p')
      msgs=$(printf '%s\n' "$err" | grep -v '^fs_calls ')
      if [ -z "$hit" ]; then bad "$name $fault: the fault did not happen: $err"; continue; fi
      [ "$rc" -eq 3 ] && ok || bad "$name $fault: exit $rc, expected 3: $msgs"
      printf '%s\n' "$msgs" | grep -qF -- "$hit" && ok ||
        bad "$name $fault: no message names $hit: $msgs"
      case " $outputs " in
        *" $hit "*) ok ;;
        *) bad "$name $fault: the fault hit $hit, not one of the outputs ($outputs)" ;;
      esac
      case $hit in
        *targets.ini) want=$(cat "$T/targets.ini") ;;
        *.state) want=$(cat "$T/prev.state") ;;
        *) want="previous $(basename "$hit")" ;;
      esac
      [ "$(cat "$hit" 2>/dev/null)" = "$want" ] && ok ||
        bad "$name $fault: $hit no longer holds its previous contents"
      left=$(ls -A "$(dirname "$hit")" | grep '\.tmp\.' | tr '\n' ' ')
      [ -z "$left" ] && ok || bad "$name $fault: temporaries left: $left"
    done
  done
  echo "$name: $runs faults ($calls)"
}

O=$T/out
outputs="$O/venue.lpv"
sweep bake luxbake "$T/venue.ini" -o "$O/venue.lpv" --rays 4 --spacing 1
# the previous state: a solve for other targets (the swept solve then has a stroke to keep)
printf '[target floor]\nsurface = floor\nilluminance = 300\n' >"$T/t300.ini"
fault=""; call luxpaint solve "$T/venue.lpv" --targets "$T/t300.ini" -o "$T/l0.ini" \
  --state "$T/prev.state"
[ "$rc" -eq 0 ] && ok || bad "solve for the previous state exited $rc: $err"
outputs="$O/look.ini $O/t.state"
sweep solve luxpaint solve "$T/venue.lpv" --targets "$T/targets.ini" -o "$O/look.ini" \
  --state "$O/t.state"
outputs="$O/lit.png"
sweep render_png luxpaint render "$T/venue.lpv" --look "$T/look.ini" --view door -o "$O/lit.png"
outputs="$O/lit.pfm"
sweep render_pfm luxpaint render "$T/venue.lpv" --look "$T/look.ini" --view door -o "$O/lit.pfm"
outputs="$O/targets.ini"
sweep paint luxpaint paint "$T/venue.lpv" --view door --stroke 48,40,8,30 --targets "$O/targets.ini" \
  --look "$T/look.ini"
outputs="$O/plan.csv $O/plan.png"
sweep plan luxpaint plan "$T/venue.lpv" --look "$T/look.ini" -o "$O/plan.csv" --png "$O/plan.png"
outputs="$O/grid.csv"
sweep grid luxpaint measure "$T/venue.lpv" --look "$T/look.ini" --grid desk -o "$O/grid.csv"
outputs="$O/index.html $O/grid1-desk.png $O/view1-door.png"
sweep report luxpaint report "$T/venue.lpv" --look "$T/look.ini" -o "$O/"
outputs="$O/x.mtx"
sweep nnls luxpaint nnls "$T/A.mtx" "$T/b.mtx" -o "$O/x.mtx"

# a malformed LUX_FS_FAULT is a usage error, named
fault="write:0"; call luxpaint info "$T/venue.lpv"
[ "$rc" -eq 1 ] && ok || bad "LUX_FS_FAULT=write:0 exited $rc"
expect_grep "LUX_FS_FAULT: 'write:0'" "$err"
it_done
