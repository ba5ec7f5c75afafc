# luxpaint serve end to end on loopback: the JSON API, token, bad requests, a stroke checked
# by render --look, undo, locks, push and live against the simulated rack, SIGTERM
# (tests/serve_api_test.py); the WebSocket channel (tests/serve_ws_test.py); the 8-client
# load with 8 WebSocket clients (tests/serve_load.py); the page in headless
# Chromium through Selenium (tests/browser_serve.py); no heap call of ours after start-up
# (tests/serve_alloc_test.py with tests/shim_alloc.c preloaded).
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_serve.$$
mkdir -p "$T"
if ! command -v python3 >/dev/null 2>&1; then
  skip it_serve "python3 is not installed"; it_done; exit $?
fi
export SERVE_TMP="$T"
for t in serve_api_test serve_ws_test serve_load serve_alloc_test browser_serve; do
  out=$(/usr/bin/python3 "$LUX_ROOT/tests/$t.py" 2>&1); rc=$?
  printf '%s\n' "$out" | grep -v '^[0-9]* passed' >&2
  last=$(printf '%s\n' "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -n 1)
  if [ -z "$last" ]; then bad "$t crashed (exit $rc)"; continue; fi
  set -- $last
  it_pass=$((it_pass + $1)); it_fail=$((it_fail + $3)); it_skip=$((it_skip + $5))
  [ "$rc" -eq 0 ] || [ "$3" -ne 0 ] || bad "$t exited $rc"
done
it_done
