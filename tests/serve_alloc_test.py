"""No heap call of ours after start-up in luxpaint serve: the server runs with
tests/shim_alloc.c preloaded, which counts the allocation calls (malloc, calloc, realloc,
aligned allocs, fopen, opendir) made directly from the luxpaint executable's code. After a
warm-up that takes every endpoint once (strokes, undo/redo, locks, mu, sweep, every frame
mode as JPEG and PNG, probes, looks, push with fades and live mode against the simulated
rack, bad requests, a wrong token, WebSocket clients connecting, reading state messages,
sending a request, an oversized message, and a refused handshake), the count is read (SIGUSR2); five more rounds of the same must
leave it unchanged. The count must also be at least 1: it sees the arena's one malloc at
start-up, so the counter is known to work. Runs outside ASan (its own allocator) and not
under qemu (the shim is a host library)."""
import os, signal, sys, time
sys.path.insert(0, os.path.dirname(__file__))
import serve_lib as L

T = L.Counter("serve_alloc")
tmp = os.environ["SERVE_TMP"]
mode = os.environ.get("MODE", "host")
shim = os.path.join(os.path.dirname(os.path.dirname(L.LUXPAINT[-1])), "tests", "shim_alloc.so")
if mode != "host":
    T.skip("heap calls are counted in the host build only (ASan owns malloc; qemu needs an aarch64 shim)")
    T.done()
if not os.path.exists(shim):
    T.skip("%s is not built (make MODE=host check builds it)" % shim)
    T.done()
venue = os.path.join(tmp, "meeting.lpv")
if not os.path.exists(venue) and not L.bake("meeting", venue):
    T.check(False, "luxbake could not bake the meeting room")
    T.done()
rack, rport = L.start_rack(tmp)
countf = os.path.join(tmp, "alloc.count")
if os.path.exists(countf):
    os.unlink(countf)
# serve's defaults (per-pixel direct light, relit frames): what a user runs
S = L.Server(venue, tmp, ["--to", "tcp://127.0.0.1:%d" % rport,
                          "--looks", os.path.join(tmp, "looks-alloc")],
             env={"LD_PRELOAD": shim, "LUX_ALLOC_COUNT": countf}, name="alloc")
T.check("relighting cache on" in open(S.log).read(), "the default path relights frames: %s" % open(S.log).read())


def rounds(k):
    for i in range(k):
        x = 300 + 40 * i
        S.json("POST", "/api/stroke", {"view": "door", "x": x, "y": 560, "r": 20, "luminance": 2 + i})
        S.json("POST", "/api/stroke", {"view": "door", "x": x, "y": 600, "r": 15, "illuminance": 300,
                                      "color": [1, 0.8, 0.6]})
        S.json("POST", "/api/undo", {})
        S.json("POST", "/api/redo", {})
        S.json("POST", "/api/lock", {"luminaire": "PANEL2", "level": 0.4})
        S.json("POST", "/api/lock", {"luminaire": "PANEL2", "level": None})
        S.json("POST", "/api/mu", {"mu": 10.0 ** i})
        S.json("POST", "/api/mu", {"mu": 0})
        S.json("GET", "/api/sweep")
        for m in ["lit", "error", "importance", "albedo"]:
            S.request("GET", "/api/frame?view=door&mode=" + m)
            S.request("GET", "/api/frame?view=door&format=png&mode=" + m)
        if L.have_ws():
            import websocket
            c = L.ws_connect(S.port, S.token)
            c.recv()
            c.send("{}")
            c.recv()
            c.send("{" + " " * 1000 + "}")  # closed with 1009
            c.close()
            try:
                L.ws_connect(S.port, "0" * 32).close()
            except websocket.WebSocketBadStatusException:
                pass
        S.json("GET", "/api/probe?view=door&x=%d&y=500" % x)
        S.json("POST", "/api/look/save", {"name": "a%d" % (i % 2)})
        S.json("GET", "/api/looks")
        S.json("POST", "/api/look/load", {"name": "a0"})
        S.json("POST", "/api/push", {"fade": 0.2})
        S.json("POST", "/api/live", {"on": True})
        S.json("POST", "/api/stroke", {"view": "door", "x": x, "y": 520, "r": 10, "luminance": 1})
        time.sleep(0.7)  # the live fade runs to its end
        S.json("POST", "/api/live", {"on": False})
        S.json("GET", "/api/venue")
        S.request("POST", "/api/stroke", raw=b'{"view":')
        S.request("POST", "/api/stroke", raw=b"{" + b" " * 5000 + b"}")
        S.request("GET", "/api/venue", token="f" * 32)
        S.request("GET", "/api/nope")


def read_count(n):
    S.proc.send_signal(signal.SIGUSR2)
    for _ in range(100):
        if os.path.exists(countf) and len(open(countf).read().split()) >= n:
            break
        time.sleep(0.05)
    return int(open(countf).read().split()[n - 1])


reader = None
if L.have_ws():
    reader = L.ws_connect(S.port, S.token)  # connected throughout, never read until the end
else:
    T.skip("python3-websocket is not installed: the WebSocket side is not exercised")
rounds(2)
a = read_count(1)
rounds(5)
b = read_count(2)
T.check(a >= 1, "the counter sees start-up's allocation (count %d)" % a)
T.check(b == a, "heap calls of ours after warm-up: %d, then %d after five more rounds" % (a, b))
print("alloc_count %d %d" % (a, b), file=sys.stderr)
T.check(S.stop() == 0, "exit 0")
rack.terminate()
rack.wait()
T.done()
