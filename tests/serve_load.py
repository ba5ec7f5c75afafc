"""Load: 8 concurrent clients, 1,000 mixed requests (venue, frames, probes, strokes, undo,
looks, bad JSON, wrong token) against one luxpaint serve (under ASan in make test-asan),
with 8 WebSocket clients connected throughout. Every answer must be well formed: the
status expected for its kind, a JSON object with the right keys, or a JPEG / PNG of the
view's size; every WebSocket message a JSON state message, message numbers rising, and
once the load is over each client's last message shows the state GET /api/venue
answers (levels and generation); the server must not crash; its resident
memory must stay flat after warm-up (within 4 MiB over the last 400 requests, after
600 requests that let libwebsockets, Mesa and malloc reach their working sizes)."""
import json, os, random, struct, sys, threading
sys.path.insert(0, os.path.dirname(__file__))
import serve_lib as L

T = L.Counter("serve_load")
tmp = os.environ["SERVE_TMP"]
venue = os.path.join(tmp, "meeting.lpv")
if not os.path.exists(venue) and not L.bake("meeting", venue):
    T.check(False, "luxbake could not bake the meeting room")
    T.done()
env = {}
if "ASAN_OPTIONS" in os.environ:  # keep freed blocks from counting as growth
    env["ASAN_OPTIONS"] = os.environ["ASAN_OPTIONS"] + ":quarantine_size_mb=1"
if os.environ.get("MODE", "host") == "arm":
    T.skip("1,000 requests through qemu's softpipe take too long for the suite; the load "
           "runs in the host and ASan suites")
    T.done()
small = False
W, H = (160, 90) if small else (1280, 720)
# frames from the caches (pinned, as before the per-pixel default): 1,000 requests under ASan
S = L.Server(venue, tmp, ["--memory", "64M", "--direct", "cache", "--looks", os.path.join(tmp, "looks-load")] +
             (["--max-size", "%dx%d" % (W, H)] if small else []), env=env, name="load")
lock = threading.Lock()
bad = []

def one(rng):
    k = rng.randrange(9)
    if k == 0:
        st, j = S.json("GET", "/api/venue")
        return st == 200 and j is not None and len(j["luminaires"]) == 6
    if k == 1:
        fmt = rng.choice(["jpeg", "png"])
        st, h, b = S.request("GET", "/api/frame?view=door&format=%s&mode=%s" % (fmt, rng.choice(["lit", "error", "importance", "albedo"])))
        if st == 503:  # every frame buffer busy: a stated, well-formed answer
            return b.startswith(b"{")
        if fmt == "jpeg":
            return st == 200 and L.jpeg_size(b) == (W, H) and b[-2:] == b"\xff\xd9"
        return st == 200 and b[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", b[16:24]) == (W, H)
    if k == 2:
        st, j = S.json("GET", "/api/probe?view=door&x=%d&y=%d" % (rng.randrange(W), rng.randrange(H)))
        return st == 200 and j is not None and "surface" in j
    if k == 3:
        st, j = S.json("POST", "/api/stroke", {"view": "door", "x": rng.uniform(0.08, 0.92) * W,
                                               "y": rng.uniform(0.4, 0.97) * H, "r": rng.uniform(1, 40 * W / 1280.0 + 1),
                                               "luminance": rng.uniform(0, 20)})
        return (st == 200 and "levels" in j) or (st == 400 and "error" in j)  # a stroke on no surface is a 400
    if k == 4:
        st, j = S.json("POST", rng.choice(["/api/undo", "/api/redo"]), {})
        return st == 200 and "done" in j
    if k == 5:
        st, j = S.json("GET", "/api/looks")
        return st == 200 and "looks" in j
    if k == 6:
        st, _, b = S.request("POST", "/api/stroke", raw=b'{"view": [')
        return st == 400 and b"error" in b
    if k == 7:
        st, _, _ = S.request("GET", "/api/venue", token="0" * 32)
        return st == 401
    st, j = S.json("POST", "/api/look/save", {"name": "load-%d" % rng.randrange(4)})
    return st == 200 and "saved" in j

def client(seed, count):
    rng = random.Random(seed)
    for _ in range(count):
        try:
            ok = one(rng)
        except Exception as e:  # a reset or malformed answer
            ok = False
            print("request failed: %r" % e, file=sys.stderr)
        if not ok:
            with lock:
                bad.append(seed)

def run(total, seed0):
    th = [threading.Thread(target=client, args=(seed0 + i, total // 8)) for i in range(8)]
    for t in th:
        t.start()
    for t in th:
        t.join()

class WsClient(threading.Thread):
    """Reads every state message until told to stop; keeps the last and any fault."""
    def __init__(self):
        threading.Thread.__init__(self)
        self.ws = L.ws_connect(S.port, S.token)
        self.last, self.count, self.faults, self.stop = None, 0, [], False

    def run(self):
        import websocket
        prev = -1
        self.ws.settimeout(1)
        while not self.stop:
            try:
                m = json.loads(self.ws.recv())
            except websocket.WebSocketTimeoutException:
                continue
            except Exception as e:
                self.faults.append(repr(e))
                return
            if not ("levels" in m and "generation" in m and m["message"] >= prev):
                self.faults.append("malformed or out of order: %r" % (m,))
            prev = m["message"]
            self.last, self.count = m, self.count + 1


wsc = []
if L.have_ws():
    wsc = [WsClient() for _ in range(8)]
    for c in wsc:
        c.start()
else:
    T.skip("python3-websocket is not installed (tools/deps.sh test): no WebSocket clients")
run(200, 100)  # warm-up: every path once, lws's pools, Mesa's caches
rss = [S.rss_kib()]
for k in range(4):
    run(200, 200 + 10 * k)
    rss.append(S.rss_kib())
rss0, rss1 = rss[2], rss[-1]  # the second half of the run
if wsc:
    import time
    st, v = S.json("GET", "/api/venue")
    t0 = time.time()
    while time.time() - t0 < 60 and any(c.last is None or c.last["generation"] != v["generation"] for c in wsc):
        time.sleep(0.1)
    for c in wsc:
        c.stop = True
    for c in wsc:
        c.join()
        c.ws.close()
    T.check(all(not c.faults for c in wsc), "WebSocket faults: %r" % [c.faults for c in wsc if c.faults])
    T.check(all(c.last is not None and c.last["levels"] == v["levels"] and
                c.last["generation"] == v["generation"] for c in wsc),
            "each WebSocket client's last message is the final state (generation %d)" % v["generation"])
    print("ws_messages " + " ".join(str(c.count) for c in wsc), file=sys.stderr)
T.check(not bad, "%d of 1000 answers were not well formed" % len(bad))
T.check(S.proc.poll() is None, "the server is still running")
T.check(rss1 - rss0 <= 4096, "resident memory after warm-up: %d KiB -> %d KiB" % (rss0, rss1))
print("rss_kib " + " ".join(map(str, rss)), file=sys.stderr)
T.check(S.stop() == 0, "the server exits 0 on SIGTERM after the load")
T.done()
