"""luxpaint serve's JSON API against the real server on loopback (tests/it_serve.sh runs
this). Independent truths: the token rules by construction; a stroke's effect checked by
`luxpaint render --look` of the saved looks to PFM at the painted pixel (a separate
process and code path from the server's frames); undo against the levels seen before;
locks against the level set; push and live against the simulated rack's registers read
back with mbpoll; SIGTERM's autosave against the last levels answered."""
import http.client, json, os, re, signal, struct, subprocess, sys, time
sys.path.insert(0, os.path.dirname(__file__))
import serve_lib as L

T = L.Counter("it_serve")
tmp = os.environ["SERVE_TMP"]
venue = os.path.join(tmp, "meeting.lpv")
if not L.bake("meeting", venue):
    T.check(False, "luxbake could not bake the meeting room")
    T.done()
have_mbpoll = subprocess.call(["sh", "-c", "command -v mbpoll"], stdout=subprocess.DEVNULL) == 0
# under qemu (softpipe) a 1280x720 frame takes minutes: serve and render small there
small = os.environ.get("MODE", "host") == "arm"
W, H = (320, 180) if small else (1280, 720)
F = W / 1280.0
size = ["--max-size", "%dx%d" % (W, H)] if small else []
rack, rport = L.start_rack(tmp)
looks = os.path.join(tmp, "looks")
# frames from the caches (pinned): the stroke below is checked against render --direct cache,
# the light the solve sees; the default (per-pixel) path is checked at the end
srv = L.Server(venue, tmp, ["--to", "tcp://127.0.0.1:%d" % rport, "--looks", looks,
                            "--memory", "64M", "--direct", "cache"] + size)
S = srv

# ---- access: every path needs the token, compared whole ----
for path in ["/", "/api/venue", "/api/frame?view=door", "/api/nope"]:
    st, _, _ = S.request("GET", path, token=False)
    T.check(st == 401, "GET %s without a token: %d, expected 401" % (path, st))
wrong = ("0" if S.token[0] != "0" else "1") + S.token[1:]
for tok in [wrong, S.token[:-1], S.token + "0", ""]:
    st, _, _ = S.request("GET", "/api/venue", token=tok)
    T.check(st == 401, "token %r: %d, expected 401" % (tok, st))
for k in range(3):  # the body arrives after the headers were refused: it must never run
    st, _, _ = S.request("POST", "/api/stroke", {"view": "door", "x": 640 * F, "y": 560 * F, "r": 2, "luminance": 9},
                         token=False)
    T.check(st == 401, "POST without a token: %d" % st)
    st, _, _ = S.request("POST", "/api/look/save", {"name": "intruder"}, token=wrong)
    T.check(st == 401, "POST with a wrong token: %d" % st)
st, j = S.json("GET", "/api/venue")
T.check(j["undo"] == 0 and j["report"] is None, "refused strokes did not paint: undo %r" % j["undo"])
T.check(not os.path.exists(os.path.join(looks, "intruder.ini")), "a refused save wrote nothing")
st, h, body = S.request("GET", "/?token=" + S.token, token=False)
T.check(st == 200 and b'id="view"' in body and b'id="levels"' in body, "the page: %d" % st)
T.check("lp_token=" + S.token in h.get("set-cookie", ""), "the page sets the token cookie")
st, _, _ = S.request("GET", "/api/venue", token=False, headers={"Cookie": "a=b; lp_token=" + S.token})
T.check(st == 200, "cookie token: %d" % st)
st, _, _ = S.request("GET", "/api/venue?token=" + wrong, token=False, headers={"Cookie": "lp_token=" + S.token})
T.check(st == 401, "a wrong ?token= is not rescued by the cookie: %d" % st)

# ---- unknown paths, methods ----
st, j = S.json("GET", "/api/nope")
T.check(st == 404 and j and "error" in j, "unknown path: %d" % st)
st, j = S.json("GET", "/api/stroke")
T.check(st == 405, "GET on a POST path: %d" % st)
st, j = S.json("GET", "/../../etc/passwd")
T.check(st in (400, 403, 404), "dot-dot path: %d" % st)

# ---- the venue ----
st, v = S.json("GET", "/api/venue")
T.check(st == 200 and v["name"] == "Meeting room", "venue: %d %r" % (st, v and v.get("name")))
info = subprocess.run(L.LUXPAINT + ["info", venue], capture_output=True, text=True).stdout
nlum = int([l.split()[1] for l in info.splitlines() if l.startswith("luminaires ")][0])
T.check(len(v["luminaires"]) == nlum, "venue lists %d luminaires, info says %d" % (len(v["luminaires"]), nlum))
T.check(v["views"][0]["name"] == "door" and v["views"][0]["width"] == W and v["views"][0]["height"] == H,
        "views: %r" % v["views"])
T.check(all(abs(l["level"] - 0.15) < 1e-9 for l in v["luminaires"]), "start look is the 15 % wash")
T.check(len(v["surfaces"]) > 0 and all("material" in s for s in v["surfaces"]), "surfaces listed")

# ---- bad requests: 400 with a message, state untouched ----
bad = [("/api/stroke", '{"view":'), ("/api/stroke", '[1,2]'), ("/api/stroke", '{"view":"door","x":1e999}'),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":5,"luminance":1,"colour":[1,1,1]}'),
       ("/api/stroke", '{"view":"attic","x":10,"y":10,"r":5,"luminance":1}'),
       ("/api/stroke", '{"view":"door","x":%d,"y":10,"r":5,"luminance":1}' % (W + 1)),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":0,"luminance":1}'),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":500,"luminance":1}'),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":5}'),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":5,"luminance":1,"illuminance":3}'),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":5,"luminance":-1}'),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":5,"luminance":1,"color":[0,0,0]}'),
       ("/api/stroke", '{"view":"door","x":10,"y":10,"r":5,"luminance":1,"color":"red"}'),
       ("/api/stroke", '{"view":"door","view":"door"}'),
       ("/api/lock", '{"luminaire":"NOPE","level":0.5}'), ("/api/lock", '{"luminaire":"PANEL1","level":2}'),
       ("/api/lock", '{"luminaire":"PANEL1"}'), ("/api/mu", '{"mu":-1}'), ("/api/mu", '{"mu":"big"}'),
       ("/api/look/save", '{"name":"../escape"}'), ("/api/look/save", '{"name":"a.b"}'),
       ("/api/look/save", '{"name":""}'), ("/api/look/save", '{"name":"/tmp/x"}'),
       ("/api/look/load", '{"name":"..%2fx"}'), ("/api/live", '{"on":1}'), ("/api/push", '{"fade":-1}'),
       ("/api/push", '{"fade":1000}'), ("/api/undo", '{"steps":2}')]
for path, raw in bad:
    st, _, b = S.request("POST", path, raw=raw.encode())
    ok = st == 400
    try:
        ok = ok and "error" in json.loads(b.decode())
    except ValueError:
        ok = False
    T.check(ok, "POST %s %s: %d %s, expected 400 with a message" % (path, raw, st, b[:120]))
for q in ["/api/frame?view=attic", "/api/frame?view=door&mode=sepia", "/api/probe?view=door&x=5000&y=1",
          "/api/probe?view=door&x=a&y=1", "/api/probe?view=door"]:
    st, j = S.json("GET", q)
    T.check(st == 400 and j and "error" in j, "GET %s: %d, expected 400" % (q, st))
st, _, _ = S.request("POST", "/api/stroke", raw=b"{" + b" " * 5000 + b"}")
T.check(st == 413, "oversized body: %d, expected 413" % st)
c = http.client.HTTPConnection("127.0.0.1", S.port, timeout=60)  # no length: chunked
c.request("POST", "/api/stroke", body=iter([b'{"view":"door","x":9,', b'"y":9,"r":9,"luminance":9}']),
          headers={"Authorization": "Bearer " + S.token}, encode_chunked=True)
try:  # libwebsockets 4.1 refuses chunked request bodies by closing the connection
    st = c.getresponse().status
except (http.client.HTTPException, OSError):
    st = None
c.close()
T.check(st in (None, 400, 411, 413), "a chunked body is refused: %r" % st)
st, j = S.json("POST", "/api/mu", {"mu": 0})
st, j = S.json("POST", "/api/redo", raw=b"")
T.check(st == 200 and j["done"] is False and j["redo"] == 0, "a POST with an empty body is answered once: %d %r" % (st, j))
st, v2 = S.json("GET", "/api/venue")
T.check(v2["undo"] == 0 and v2["levels"] == v["levels"], "bad requests changed nothing")
T.check(not os.path.exists(os.path.join(tmp, "escape.ini")) and not os.path.exists("/tmp/x.ini"),
        "nothing written outside the looks folder")

# ---- a stroke moves the painted pixel toward the painted value ----
X, Y = int(640 * F), int(560 * F)
st, p0 = S.json("GET", "/api/probe?view=door&x=%d&y=%d" % (X, Y))
T.check(st == 200 and p0["surface"] is not None, "probe before: %d %r" % (st, p0))
want = 2.5 * p0["luminance_cdm2"]
st, _ = S.json("POST", "/api/look/save", {"name": "before"})
T.check(st == 200, "save before: %d" % st)
st, j = S.json("POST", "/api/stroke", {"view": "door", "x": X, "y": Y, "r": max(2.0, 20 * F), "luminance": want})
T.check(st == 200 and j["report"] and j["stroke"]["caches"] > 0, "stroke: %d %r" % (st, j))
after_levels = j["levels"]
after_caches = j["stroke"]["caches"]
T.check(j["undo"] == 1 and j["report"]["iterations"] >= 0 and "worst_miss_position" in j["report"], "report fields")
st, _ = S.json("POST", "/api/look/save", {"name": "after"})
rend = {}
for name in ["before", "after"]:
    out = os.path.join(tmp, name + ".pfm")
    r = subprocess.run(L.LUXPAINT + ["render", venue, "--look", os.path.join(looks, name + ".ini"),
                                     "--view", "door", "--size", "%dx%d" % (W, H),
                                     "--direct", "cache", "-o", out],  # the light the solve sees
                       capture_output=True, text=True)
    T.check(r.returncode == 0, "render --look %s: %s" % (name, r.stderr))
    rend[name] = L.pfm_at(L.pfm_read(out), X, Y)
miss0, miss1 = abs(rend["before"] - want), abs(rend["after"] - want)
T.check(miss1 < 0.6 * miss0, "painted pixel: before %.3f, after %.3f cd/m2, painted %.3f" %
        (rend["before"], rend["after"], want))
st, p1 = S.json("GET", "/api/probe?view=door&x=%d&y=%d" % (X, Y))
T.check(abs(p1["luminance_cdm2"] - rend["after"]) <= 0.02 * rend["after"] + 1e-3,
        "probe %.4f agrees with render --look %.4f" % (p1["luminance_cdm2"], rend["after"]))
T.check(p1["illuminance_lux"] > 0 and len(p1["position"]) == 3, "probe illuminance and position")
# ---- frames: JPEG (the default) and PNG of the same look, view and mode ----
for mode in ["lit", "error", "importance", "albedo"]:
    st, h, png = S.request("GET", "/api/frame?view=door&mode=%s&format=png" % mode)
    T.check(st == 200 and png[:8] == b"\x89PNG\r\n\x1a\n" and h.get("content-type") == "image/png",
            "format=png frame mode %s is a PNG: %d" % (mode, st))
    st, hj, jpg = S.request("GET", "/api/frame?view=door&mode=" + mode)
    T.check(st == 200 and jpg[:3] == b"\xff\xd8\xff" and hj.get("content-type") == "image/jpeg",
            "default frame mode %s is a JPEG: %d %r" % (mode, st, hj.get("content-type")))
    T.check(hj.get("x-lux-generation") == h.get("x-lux-generation") and "render;dur=" in hj.get("server-timing", ""),
            "both frames show one generation, with their timing: %r" % hj)
    if not L.have_pil():
        T.skip("python3-pil is not installed (tools/deps.sh test): JPEG not decoded")
        continue
    a, b = L.decode(jpg), L.decode(png)
    T.check(a.size == (W, H) and b.size == (W, H), "decoded sizes %r %r" % (a.size, b.size))
    dif = L.channel_diffs(a, b)
    T.check(all(m <= L.JPEG_MEAN_TOL and p <= L.JPEG_P99_TOL for m, p in dif),
            "JPEG within (mean %g, p99 %d) of the PNG per channel, mode %s: %r" %
            (L.JPEG_MEAN_TOL, L.JPEG_P99_TOL, mode, dif))
    T.check(len(jpg) < len(png) or mode != "lit", "the lit JPEG is smaller than the PNG: %d %d" % (len(jpg), len(png)))
for q in ["format=gif", "format=", "format=JPEG"]:
    st, j = S.json("GET", "/api/frame?view=door&" + q)
    T.check(st == 400 and j and "format" in j["error"], "bad %s: %d %r" % (q, st, j))

# ---- a slow or vanished client stalls no one else ----
import socket
stall = socket.create_connection(("127.0.0.1", S.port))
stall.sendall(b"GET /api/venue HTTP/1.1\r\nHost: x\r\n")  # headers never finished
hog = socket.create_connection(("127.0.0.1", S.port))
hog.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
req = ("GET /api/frame?view=door&mode=%s HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer %s\r\n\r\n")
hog.sendall(b"".join((req % ("lit", S.token)).encode() for k in range(4)))  # one render, then cached
gone = socket.create_connection(("127.0.0.1", S.port))
gone.sendall((req % ("lit", S.token)).encode())
gone.close()  # vanished before its answer
time.sleep(0.5)
t0 = time.time()
late = 120 if small else 30  # the bound checked below: under qemu one softpipe frame can take a minute
st, j = S.json("GET", "/api/venue", timeout=late)
st2, _, png = S.request("GET", "/api/frame?view=door&mode=lit", timeout=late)
T.check(st == 200 and st2 in (200, 503) and time.time() - t0 < (120 if small else 20),
        "others are served while one client stalls and one never reads: %d %d in %.1f s" % (st, st2, time.time() - t0))
stall.close()
hog.close()

# ---- undo, redo ----
st, j = S.json("POST", "/api/undo", {})
T.check(st == 200 and j["done"] and j["levels"] == v["levels"], "undo restores the levels before the stroke")
st, j = S.json("POST", "/api/undo", {})
T.check(st == 200 and not j["done"], "nothing more to undo")
st, j = S.json("POST", "/api/redo", {})
T.check(st == 200 and j["done"] and j["levels"] == after_levels, "redo restores the stroke's levels")

# ---- lock: a bound held through solves ----
st, j = S.json("POST", "/api/lock", {"luminaire": "PANEL1", "level": 0.3})
T.check(st == 200 and abs(j["levels"]["PANEL1"] - 0.3) < 1e-9, "locked PANEL1 at 0.3: %r" % (j and j.get("levels")))
st, j = S.json("POST", "/api/stroke", {"view": "door", "x": 300 * F, "y": 600 * F, "r": max(2.0, 30 * F), "luminance": 1.0})
T.check(st == 200 and abs(j["levels"]["PANEL1"] - 0.3) < 1e-9, "PANEL1 keeps 0.3 through a stroke")
st, v3 = S.json("GET", "/api/venue")
T.check([l["lock"] for l in v3["luminaires"] if l["name"] == "PANEL1"] == [0.3], "venue shows the lock")
st, j = S.json("POST", "/api/lock", {"luminaire": "PANEL1", "level": None})
T.check(st == 200, "unlock: %d" % st)

# ---- mu and the sweep ----
norm0 = sum(x * x for x in j["levels"].values())
st, j = S.json("POST", "/api/mu", {"mu": 1e9})
norm1 = sum(x * x for x in j["levels"].values())
T.check(st == 200 and norm1 < norm0, "large mu shrinks the levels: %.4g -> %.4g" % (norm0, norm1))
S.json("POST", "/api/mu", {"mu": 0})
st, sw = S.json("GET", "/api/sweep")
T.check(st == 200 and len(sw["points"]) == 21, "sweep: %d" % st)
if st == 200:
    pts = sw["points"]
    T.check(all(pts[i]["mu"] < pts[i + 1]["mu"] for i in range(20)), "sweep in rising mu")
    T.check(all(pts[i]["residual_weighted"] <= pts[i + 1]["residual_weighted"] * (1 + 1e-6) + 1e-9
                for i in range(20)), "residual does not fall as mu rises")
st, j = S.json("GET", "/api/venue")
T.check(j["levels"] == S.json("POST", "/api/mu", {"mu": 0})[1]["levels"], "the sweep leaves the look alone")

# ---- looks ----
st, j = S.json("GET", "/api/looks")
T.check(st == 200 and "before" in j["looks"] and "after" in j["looks"], "looks listed: %r" % j)
st, j = S.json("POST", "/api/look/load", {"name": "before"})
T.check(st == 200 and j["levels"] == v["levels"], "loading 'before' gives its levels")
st, j = S.json("POST", "/api/look/load", {"name": "missing"})
T.check(st == 404, "missing look: %d" % st)
with open(os.path.join(looks, "broken.ini"), "w") as f:
    f.write("[look]\nPANEL1 = 7\n")
st, j = S.json("POST", "/api/look/load", {"name": "broken"})
T.check(st == 400 and "broken.ini:2" in j["error"], "a bad look names its line: %r" % j)
S.json("POST", "/api/look/load", {"name": "after"})

# ---- push and live reach the rack ----
def regs_match(levels):
    if not have_mbpoll:
        return None
    ok = True
    for idx, name in enumerate(sorted(levels)):
        lum = [l for l in v["luminaires"] if l["name"] == name][0]
        want_reg = int(levels[name] * 10000 + 0.5)  # linear law, scale 10000 (venue.ini)
        got = L.register(rport, lum["unit"], lum["register"])
        if got != want_reg:
            print("register %d of unit %d: %r, expected %d" % (lum["register"], lum["unit"], got, want_reg),
                  file=sys.stderr)
            ok = False
    return ok
st, j = S.json("POST", "/api/push", {"fade": 0.3})
T.check(st == 200 and j["registers"] == nlum and j["confirmed"] == nlum and j["unconfirmed"] == 0,
        "push confirms every register: %r" % j)
m = regs_match(j["levels"])
if m is None:
    T.skip("mbpoll is not installed: registers not read back")
else:
    T.check(m, "pushed registers read back")
st, j = S.json("POST", "/api/live", {"on": True})
T.check(st == 200 and j["live"], "live on")
st, j = S.json("POST", "/api/stroke", {"view": "door", "x": 900 * F, "y": 500 * F, "r": max(2.0, 25 * F), "luminance": 3.0})
time.sleep(1.5)  # the live fade is 0.5 s, its ticks wait while a frame is rendered ahead
m = regs_match(j["levels"])
t0 = time.time()
while m is False and time.time() - t0 < L.WAIT:  # under qemu that frame takes a minute
    time.sleep(1)
    m = regs_match(j["levels"])
if m is not None:
    T.check(m, "live: the new solve reached the rack")
S.json("POST", "/api/live", {"on": False})
last = S.json("GET", "/api/venue")[1]["levels"]

# ---- SIGTERM: save the look, exit 0 ----
rc = S.stop(signal.SIGTERM)
T.check(rc == 0, "SIGTERM exit status %d" % rc)
auto = os.path.join(looks, "autosave.ini")
got = {}
if os.path.exists(auto):
    for line in open(auto):
        if "=" in line and not line.startswith("venue"):
            k, val = line.split("=")
            got[k.strip()] = float(val)
T.check(got and all(abs(got[k] - last[k]) < 1e-9 for k in last), "autosave.ini holds the last look")
rack.terminate()
rack.wait()

# ---- start-up errors ----
# without --direct, a budget too small for the per-pixel path falls back to the caches'
# and says why; too small for that too: exit 4 with both sizes
r = subprocess.run(L.LUXPAINT + ["serve", venue, "--listen", "127.0.0.1:0", "--memory", "8M"] + size,
                   capture_output=True, text=True, timeout=60)
m_pix = re.search(r"^direct cache \(per-pixel direct light with its relighting cache: needs ([0-9.]+) MiB, "
                  r"budget is 8(?:\.0)? MiB", r.stdout, re.M)
m_cache = re.search(r"needs ([0-9.]+) MiB, budget is 8(?:\.0)? MiB", r.stderr)
T.check(r.returncode == 4 and m_pix is not None and m_cache is not None,
        "over budget: exit 4 with both sizes: %d %r %r" % (r.returncode, r.stdout, r.stderr))
if m_pix and m_cache and float(m_cache.group(1)) < float(m_pix.group(1)) and not small:  # (a start under qemu: host and ASan only)
    # a budget between the two needs: serve starts on the caches, with the reason printed
    mid = "%dK" % int(512 * (float(m_pix.group(1)) + float(m_cache.group(1))))
    sf = L.Server(venue, tmp, ["--memory", mid, "--looks", looks] + size, name="serve-fallback")
    logf = open(sf.log).read()
    T.check("direct cache (per-pixel direct light with its relighting cache: needs" in logf and
            "direct pixel" not in logf, "--memory %s: the caches' path, said why: %r" % (mid, logf))
    T.check(sf.stop() == 0, "the fallback server stops cleanly")
r = subprocess.run(L.LUXPAINT + ["serve", venue, "--listen", "127.0.0.1:0", "--memory", "64M", "--direct", "pixel"],
                   capture_output=True, text=True, timeout=60)
T.check(r.returncode == 4 and re.search(r"budget is 64(\.0)? MiB", r.stderr), "--direct pixel over budget: exit 4, no fallback: %d %r"
        % (r.returncode, r.stderr))
# bad flag values: exit 2 naming the flag, before anything starts (tests/it_flags.sh sweeps more)
for flag, val in [("--memory", "lots"), ("--memory", "0"), ("--max-size", "0x10"), ("--max-size", "big"),
                  ("--direct", "bogus"), ("--listen", "nowhere")]:
    r = subprocess.run(L.LUXPAINT + ["serve", venue, flag, val], capture_output=True, text=True, timeout=60)
    T.check(r.returncode == 2 and flag in r.stderr, "serve %s %s: exit %d %r" % (flag, val, r.returncode, r.stderr))
tf = os.path.join(tmp, "token")
open(tf, "w").write("short\n")
r = subprocess.run(L.LUXPAINT + ["serve", venue, "--token-file", tf, "--memory", "64M"] + size, capture_output=True, text=True, timeout=60)
T.check(r.returncode == 2 and tf + ":1:" in r.stderr, "a short token file: %r" % r.stderr)
open(tf, "w").write("my-own-token-0123456789\n")
s2 = L.Server(venue, tmp, ["--token-file", tf, "--memory", "64M", "--looks", looks, "--max-size", "320x200"],
              name="serve2")
T.check(s2.token == "my-own-token-0123456789", "--token-file token printed")
st, j = s2.json("GET", "/api/venue")
T.check(st == 200, "--token-file token accepted")
T.check(j["views"][0]["width"] == 320 and j["views"][0]["height"] == 180, "--max-size 320x200 serves 320x180: %r" % j["views"])
st, _, png = s2.request("GET", "/api/frame?view=door&format=png")
T.check(st == 200 and struct.unpack(">II", png[16:24]) == (320, 180), "a --max-size frame is 320x180")
st, _, jpg = s2.request("GET", "/api/frame?view=door")
T.check(st == 200 and (not L.have_pil() or L.decode(jpg).size == (320, 180)), "a --max-size JPEG is 320x180")
T.check(s2.stop() == 0, "second server stops cleanly")

# ---- the default: per-pixel direct light, frames relit from the view's cache ----
# serve's defaults (no --direct, the venue's own memory =): the shadow maps and the relighting
# cache fit the meeting room's budget, so lit frames are render --direct pixel's. After a
# stroke the frame (its linear luminance, read by probes) must equal render --look of the saved
# look with --direct pixel, a separate process on the full GL path, within
# test_render_relight's tolerance (1e-3 relative + 1e-6 of the brightest pixel). Under qemu
# the frame is small (--max-size) and the grid coarse.
s3 = L.Server(venue, tmp, ["--looks", looks] + size, name="serve3")
log3 = open(s3.log).read()
T.check(re.search(r"^direct pixel \(\d+ luminaires, maps \d+ px [0-9.]+ MiB", log3, re.M) is not None,
        "a default serve makes its shadow maps and says so: %r" % log3)
T.check(re.search(r"relighting cache on \([0-9.]+ MiB for frames up to %dx%d\)" % (W, H), log3) is not None,
        "a default serve relights from its cache and says its bytes: %r" % log3)
st, _ = s3.json("POST", "/api/look/load", {"name": "before"})
st2, j2 = s3.json("POST", "/api/stroke", {"view": "door", "x": X, "y": Y, "r": max(2.0, 20 * F), "luminance": want})
st3, _ = s3.json("POST", "/api/look/save", {"name": "after-default"})
# The same shadow maps on both sides (a texel apart moves shadow edges by percents): serve
# sets aside what render takes when its budget leaves room (SERVE_DIRECT_MAPS), checked.
out = os.path.join(tmp, "after-default.pfm")
r = subprocess.run(L.LUXPAINT + ["render", venue, "--look", os.path.join(looks, "after-default.ini"), "--view", "door",
                                 "--size", "%dx%d" % (W, H), "--direct", "pixel", "-o", out],
                   capture_output=True, text=True)
T.check(st == 200 and st2 == 200 and st3 == 200 and r.returncode == 0,
        "look, stroke, save and render --direct pixel: %d %d %d %s" % (st, st2, st3, r.stderr))
mm = re.search(r"maps (\d+) px", log3)
mr = re.search(r"^shadow_res (\d+)$", r.stdout, re.M)
T.check(mm is not None and mr is not None and mr.group(1) == mm.group(1),
        "serve's shadow maps are render's: %s vs %s px" % (mm and mm.group(1), mr and mr.group(1)))
if r.returncode == 0 and st2 == 200:
    img = L.pfm_read(out)
    top = max(img[2])
    grid = 2 if small else 6  # a probe is a G-buffer row: seconds each through qemu
    pts = [(X, Y)] + [(gx * W // (grid + 1), gy * H // (grid + 1))
                      for gy in range(1, grid + 1) for gx in range(1, grid + 1)]
    bad, worst, lit = [], 0.0, 0
    for x, y in pts:
        stp, p3 = s3.json("GET", "/api/probe?view=door&x=%d&y=%d" % (x, y))
        ref = L.pfm_at(img, x, y)
        got = p3["luminance_cdm2"] if stp == 200 and p3.get("surface") is not None else 0.0
        err = abs(got - ref)
        worst = max(worst, err / (ref + 1e-6 * top) if ref > 0 else err)
        lit += ref > 0
        if stp != 200 or err > 1e-3 * ref + 1e-6 * top:
            bad.append((x, y, stp, got, ref))
    T.check(not bad and lit >= len(pts) // 2, "default serve's frame after a stroke vs render --direct pixel at %d "
            "pixels (%d lit): worst %.2g relative, off: %r" % (len(pts), lit, worst, bad))
    print("default_vs_render_pixel worst %.2g relative at %d pixels" % (worst, len(pts)), file=sys.stderr)
    miss0 = abs(rend["before"] - want)
    T.check(abs(L.pfm_at(img, X, Y) - want) < 0.6 * miss0, "the default path's stroke moves the painted pixel: "
            "%.3f -> %.3f cd/m2, painted %.3f" % (rend["before"], L.pfm_at(img, X, Y), want))
st, h, jpg = s3.request("GET", "/api/frame?view=door")
T.check(st == 200 and L.jpeg_size(jpg) == (W, H), "default lit frame: %d" % st)
# the same stroke from the same look: painted from the view's relighting cache (no G-buffer
# pass) it gives the levels the first server's G-buffer path gave
st, _ = s3.json("POST", "/api/look/load", {"name": "before"})
st2, h, jpg = s3.request("GET", "/api/frame?view=door")  # the view's cache holds it
st3, j3 = s3.json("POST", "/api/stroke", {"view": "door", "x": X, "y": Y, "r": max(2.0, 20 * F), "luminance": want})
T.check(st == 200 and st2 == 200 and st3 == 200 and j3["stroke"]["relit"] is True,
        "a stroke on the cached view paints from the relighting cache: %d %d %d %r" % (st, st2, st3, j3 and j3.get("stroke")))
if st3 == 200:
    worst = max(abs(j3["levels"][k] - after_levels[k]) for k in after_levels)
    T.check(worst <= 2e-3 and j3["stroke"]["caches"] == after_caches,
            "relit stroke's levels vs the G-buffer path's: worst %.2g, caches %d vs %d"
            % (worst, j3["stroke"]["caches"], after_caches))
T.check(s3.stop() == 0, "the default server stops cleanly")
T.done()
