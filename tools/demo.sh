#!/bin/sh
# The demo job: bake the black box sample venue, then run the runtime half on it
# (`luxpaint demo`: simulated rack, painted look, solve, previews, fade, read-back). When
# olad is installed the demo also starts one (tools/ola_dummy.sh: an unprivileged user,
# only its Dummy output, so nothing goes out on the network), patches its Dummy port to
# universe 1 and sends the look to the rack and to that universe at once (--ola), printing
# both read-backs.
# Usage: tools/demo.sh BUILD_DIR
set -eu
B=$1
out=${LUX_DEMO_OUT:-build/demo}
mkdir -p "$out"
echo "demo: $("$B/bin/luxpaint" --version), $("$B/bin/luxbake" --version)"
venue=scenes/blackbox/venue.ini
"$B/bin/luxbake" "$venue" -o "$out/blackbox.lpv"
ola_arg=""
. tools/ola_dummy.sh
if ola_start && ola_patch_dummy 1; then
  trap 'ola_stop' EXIT
  echo "demo: olad (Dummy output only, RPC port $ola_rpc) on universe 1, pid $ola_pid"
  ola_arg="--ola ola://127.0.0.1:$ola_rpc/1"
else
  echo "demo: no OLA universe (${ola_why:-could not patch the Dummy port}): Modbus only"
  ola_stop
fi
start=$(date +%s)
# shellcheck disable=SC2086
"$B/bin/luxpaint" demo "$out/blackbox.lpv" --targets scenes/blackbox/targets.ini \
  --out "$out" --view stage --stroke 640,520,60,70 --fade 2 $ola_arg
echo "demo: runtime half took $(( $(date +%s) - start )) s"
echo "demo: to paint the venue in a browser, run on the box"
echo "  $B/bin/luxpaint serve $out/blackbox.lpv --listen 0.0.0.0:8080 --targets scenes/blackbox/targets.ini"
echo "and open the http://...:8080/?token=... address it prints (with the box's own address for 0.0.0.0)"
