# luxpaint rack from the outside: a third-party Modbus client (mbpoll, 0-based with -0)
# writes and reads its registers; its unit ids, limits, fault switches, and how it stops
# (SIGTERM, --max-clients, --exit-after-idle) so scripts can drive it deterministically.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_rack.$$
mkdir -p "$T"

expect_exit 0 $LUXPAINT rack --help
expect_grep 'exception-range' "$out"
expect_exit 1 $LUXPAINT rack --frobnicate 1
expect_exit 2 $LUXPAINT rack --registers 0
expect_exit 1 $LUXPAINT rack --listen 127.0.0.1:99999
expect_exit 2 $LUXPAINT rack --unit 0
expect_exit 2 $LUXPAINT rack --exception-range 5-2

# start_rack LOG ARGS...: background rack on a free port; sets $pid and $port.
start_rack() {
  log=$1; shift
  $LUXPAINT rack --listen 127.0.0.1:0 "$@" > "$log" 2>&1 &
  pid=$!
  port=""
  i=0
  while [ $i -lt 600 ]; do
    port=$(sed -n 's/^listening on tcp:\/\/127\.0\.0\.1:\([0-9][0-9]*\)$/\1/p' "$log")
    [ -n "$port" ] && return 0
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1; i=$((i + 1))
  done
  bad "rack did not start: $(cat "$log")"; return 1
}
# mb ARGS...: mbpoll once against the rack, output in $out, status in $rc.
mb() { out=$(timeout 20 mbpoll -m tcp -p "$port" -1 -0 "$@" 127.0.0.1 2>&1); rc=$?; }
# mbw UNIT REG VALUES...: write registers from REG (0-based).
mbw() {
  u=$1; r=$2; shift 2
  out=$(timeout 20 mbpoll -m tcp -p "$port" -1 -0 -a "$u" -r "$r" 127.0.0.1 "$@" 2>&1); rc=$?
}
stop_rack() { kill -TERM "$pid"; wait "$pid"; rc=$?; }

if ! command -v mbpoll >/dev/null 2>&1; then
  skip it_rack "mbpoll is not installed (tools/deps.sh host installs it)"
  it_done; exit $?
fi

# a port in use is a device error, said once
if start_rack "$T/a.log" --registers 16; then
  expect_exit 3 $LUXPAINT rack --listen "127.0.0.1:$port"
  expect_grep 'cannot listen on 127.0.0.1' "$out"
  stop_rack
fi

# registers, units, the README's read command, limits
if start_rack "$T/b.log" --registers 16 --unit 1,2; then
  mbw 2 3 1234 5678
  [ $rc -eq 0 ] && ok || bad "mbpoll write failed: $out"
  mb -a 2 -r 3 -c 2
  expect_grep '^\[3\]:[[:space:]]+1234$' "$out"
  expect_grep '^\[4\]:[[:space:]]+5678$' "$out"
  mb -a 1 -r 0 -c 10
  [ "$(printf '%s\n' "$out" | grep -cE '^\[[0-9]\]:[[:space:]]+0$')" -eq 10 ] && ok ||
    bad "unit 1 should read ten zeros: $out"
  mb -a 1 -r 15 -c 2            # past the last register
  [ $rc -ne 0 ] && ok || bad "reading past the end should fail: $out"
  expect_grep 'Illegal data address' "$out"
  mb -a 7 -r 0 -c 1             # a unit this rack does not serve
  [ $rc -ne 0 ] && ok || bad "unit 7 should not answer: $out"
  stop_rack
  [ $rc -eq 0 ] && ok || bad "SIGTERM should stop the rack with 0, got $rc"
  expect_grep '^unit 2 reg 3: 0 -> 1234$' "$(cat "$T/b.log")"
  expect_grep '^unit 2 reg 4: 0 -> 5678$' "$(cat "$T/b.log")"
  expect_grep '^stopped after 5 requests from 5 clients$' "$(cat "$T/b.log")"
fi

# it stops by itself: after N clients, or when idle
if start_rack "$T/c.log" --max-clients 2; then
  mb -a 1 -r 0 -c 1; mb -a 1 -r 0 -c 1
  wait "$pid"; rc=$?
  [ $rc -eq 0 ] && ok || bad "--max-clients 2 should end the rack with 0, got $rc"
fi
if start_rack "$T/d.log" --exit-after-idle 0.3; then
  wait "$pid"; rc=$?
  [ $rc -eq 0 ] && ok || bad "--exit-after-idle should end the rack with 0, got $rc"
  expect_grep 'idle for 300 ms: exiting' "$(cat "$T/d.log")"
fi

# fault switches, as a third-party client sees them
if start_rack "$T/e.log" --exception busy --exception-range 2-3; then
  mb -a 1 -r 0 -c 5
  [ $rc -ne 0 ] && ok || bad "busy range should fail: $out"
  expect_grep 'busy' "$out"
  mb -a 1 -r 4 -c 2
  [ $rc -eq 0 ] && ok || bad "outside the busy range should work: $out"
  stop_rack
fi
if start_rack "$T/f.log" --drop-after 1 --refuse 1; then
  mb -a 1 -r 0 -c 1; r1=$rc        # refused connection
  mb -a 1 -r 0 -c 1; r2=$rc        # request 1: dropped
  mb -a 1 -r 0 -c 1; r3=$rc        # fine
  [ $r1 -ne 0 ] && [ $r2 -ne 0 ] && [ $r3 -eq 0 ] && ok || bad "refuse/drop: $r1 $r2 $r3"
  stop_rack
  expect_grep 'fault: refusing connection 1' "$(cat "$T/f.log")"
  expect_grep 'fault: dropping the connection at request 1' "$(cat "$T/f.log")"
fi
if start_rack "$T/g.log" --delay 1500 --delay-first 1; then
  mb -o 0.2 -a 1 -r 0 -c 1; r1=$rc  # slower than the client waits
  mb -o 5 -a 1 -r 0 -c 1; r2=$rc    # patient client, fast answer
  [ $r1 -ne 0 ] && [ $r2 -eq 0 ] && ok || bad "delay: $r1 $r2"
  stop_rack
fi
if start_rack "$T/h.log" --reboot-after 2 --down 400; then
  mbw 1 0 5                         # request 1
  mb -a 1 -r 0 -c 1                 # request 2: the rack goes away instead of answering
  [ $rc -ne 0 ] && ok || bad "request 2 should not be answered: $out"
  i=0; rc=1
  while [ $i -lt 100 ] && [ $rc -ne 0 ]; do sleep 0.1; mb -a 1 -r 0 -c 1; i=$((i + 1)); done
  expect_grep '^\[0\]:[[:space:]]+0$' "$out"     # back, and it forgot the 5
  stop_rack
  expect_grep 'rebooting: away for 400 ms, registers cleared' "$(cat "$T/h.log")"
  expect_grep 'back after reboot' "$(cat "$T/h.log")"
fi
it_done
