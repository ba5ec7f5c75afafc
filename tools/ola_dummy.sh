# olad for tests and the demo, kept off the network: started as an unprivileged user (olad
# refuses root) with its own config folder in which every plugin but Dummy is written
# `enabled = false` before it starts (OLA's network plugins broadcast on every interface the
# moment they start), no DNS-SD registration, the web server on 127.0.0.1, RPC and HTTP
# ports found free on 127.0.0.1 (tests/it_ola.sh, tools/demo.sh). The plugin list is
# checked once it runs: anything but Dummy active stops it at once. Sourced; defines ola_start, ola_stop, ola_patch_dummy,
# ola_get U (slots of universe U, comma-separated, in $dmx) and free_port.
OLA_PLUGINS="artnet dmx4linux e131 espnet ftdidmx gpio karate kinet milinst nanoleaf
openpixelcontrol osc opendmx pathport renard spidmx spi sandnet shownet stageprofi uartdmx
usbdmx usbserial"

free_port() { # a TCP port free on 127.0.0.1 now
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# ola_start: sets ola_dir, ola_pid, ola_rpc, ola_http; returns 1 with ola_why on failure.
ola_start() {
  ola_why=""
  command -v olad >/dev/null 2>&1 || { ola_why="olad is not installed (tools/deps.sh host)"; return 1; }
  command -v python3 >/dev/null 2>&1 || { ola_why="python3 is needed to find free ports"; return 1; }
  ola_dir=$(mktemp -d /tmp/luxola.XXXXXX) || { ola_why="no temp folder"; return 1; }
  chmod 755 "$ola_dir"
  mkdir "$ola_dir/conf"
  for p in $OLA_PLUGINS; do echo "enabled = false" >"$ola_dir/conf/ola-$p.conf"; done
  echo "enabled = true" >"$ola_dir/conf/ola-dummy.conf"
  if [ "$(id -u)" -eq 0 ]; then
    command -v setpriv >/dev/null 2>&1 || { ola_why="setpriv is needed to run olad unprivileged"; return 1; }
    chown -R nobody:nogroup "$ola_dir"
    as_user="setpriv --reuid=nobody --regid=nogroup --clear-groups"
  else
    as_user=""
  fi
  for _try in 1 2 3; do
    ola_rpc=$(free_port); ola_http=$(free_port)
    $as_user olad -c "$ola_dir/conf" --rpc-port "$ola_rpc" --http-port "$ola_http" \
      -i 127.0.0.1 --no-register-with-dns-sd -l 3 >"$ola_dir/olad.log" 2>&1 &
    ola_pid=$!
    _i=0
    while [ $_i -lt 100 ]; do
      if curl -s -o /dev/null "http://127.0.0.1:$ola_http/json/server_stats" &&
         grep -q "Started Dummy" "$ola_dir/olad.log"; then
        ola_check_plugins && return 0
        ola_stop; return 1
      fi
      kill -0 "$ola_pid" 2>/dev/null || break
      sleep 0.1; _i=$((_i + 1))
    done
    kill "$ola_pid" 2>/dev/null; wait "$ola_pid" 2>/dev/null
  done
  ola_why="olad did not start: $(tail -n 3 "$ola_dir/olad.log" 2>/dev/null)"
  return 1
}

# Only Dummy may be active (the others would put packets on the network).
ola_check_plugins() {
  _list=$(curl -s "http://127.0.0.1:$ola_http/json/universe_plugin_list")
  _active=$(printf '%s' "$_list" | python3 -c 'import json, sys
print(" ".join(p["name"] for p in json.load(sys.stdin)["plugins"] if p["active"]))')
  if [ "$_active" != "Dummy" ]; then
    ola_why="olad has plugins other than Dummy active ($_active): stopped"; return 1
  fi
  grep -q "Started " "$ola_dir/olad.log" && ! grep "Started " "$ola_dir/olad.log" | grep -qv "Started Dummy" ||
    { ola_why="olad started more than Dummy: stopped"; return 1; }
  return 0
}

ola_stop() {
  [ -n "${ola_pid:-}" ] && kill "$ola_pid" 2>/dev/null && wait "$ola_pid" 2>/dev/null
  ola_pid=""
  [ -n "${ola_dir:-}" ] && rm -rf "$ola_dir"
  ola_dir=""
}

# ola_patch_dummy U: make universe U with the Dummy output port.
ola_patch_dummy() {
  _port=$(curl -s "http://127.0.0.1:$ola_http/json/get_ports" | python3 -c 'import json, sys
print([p["id"] for p in json.load(sys.stdin) if p["device"] == "Dummy Device" and p["is_output"]][0])')
  curl -s -d "id=$1&name=lux$1&add_ports=$_port" "http://127.0.0.1:$ola_http/new_universe" | grep -q '"ok": true'
}

# ola_get U: the universe's 512 slots as olad holds them, comma-separated, in $dmx.
ola_get() {
  dmx=$(curl -s "http://127.0.0.1:$ola_http/get_dmx?u=$1" | python3 -c 'import json, sys
d = json.load(sys.stdin)["dmx"]; d += [0] * (512 - len(d)); print(",".join(map(str, d)))')
}
