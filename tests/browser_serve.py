"""serve's page in a real browser: headless Chromium driven by Selenium. Opens the URL
with the token, drags across #view, waits for the new frame, checks that the levels table
changed and equals GET /api/venue, that undo restores the previous levels, that push
with the rack running confirms every register (read back with mbpoll), and that a stroke
posted by a script over HTTP (not the page) reaches the page over the WebSocket: its
#levels equal GET /api/venue's and its frame shows the new generation, with no HTTP poll. With --bench N it
measures stroke-to-new-frame latency instead (pointer up to the new image decoded).
Screenshots go to $SERVE_TMP/page-*.png."""
import json, os, shutil, subprocess, sys, tempfile, time
sys.path.insert(0, os.path.dirname(__file__))
import serve_lib as L

T = L.Counter("browser_serve")
tmp = os.environ["SERVE_TMP"]
try:
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
except ImportError:
    T.skip("python3-selenium is not installed (tools/deps.sh host)")
    T.done()
chromium = shutil.which("chromium") or shutil.which("chromium-browser")
driver_bin = shutil.which("chromedriver") or "/usr/bin/chromedriver"
if chromium is None or not os.path.exists(driver_bin):
    T.skip("chromium or chromium-driver is not installed (tools/deps.sh host)")
    T.done()


def browser():
    o = Options()
    o.binary_location = chromium
    for a in ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
              "--disable-component-update", "--no-first-run", "--disable-sync",
              "--proxy-server=127.0.0.1:9", "--proxy-bypass-list=127.0.0.1;localhost",
              "--user-data-dir=" + tempfile.mkdtemp(dir=tmp), "--window-size=1500,1000"]:
        o.add_argument(a)
    return webdriver.Chrome(service=Service(driver_bin), options=o)


def wait(d, cond, what, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = d.execute_script(cond)
        if v:
            return v
        time.sleep(0.05)
    raise RuntimeError("timed out waiting for " + what)


def table(d):
    return d.execute_script(
        "const o = {}; for (const tr of document.querySelectorAll('#levels tr[data-luminaire]'))"
        " o[tr.dataset.luminaire] = Number(tr.querySelector('.level').dataset.value); return o;")


def idle(d):
    wait(d, "return document.body.dataset.busy === '0' && !!document.getElementById('view').dataset.generation",
         "the page to settle")


def drag(d, x0, y0, x1, y1):
    """Drag across #view from (x0, y0) to (x1, y1) in the served image's pixels."""
    img = d.find_element(By.ID, "view")
    w = d.execute_script("return arguments[0].getBoundingClientRect().width", img)
    h = d.execute_script("return arguments[0].getBoundingClientRect().height", img)
    sx, sy = w / 1280.0, h / 720.0
    gen = d.execute_script("return document.getElementById('view').dataset.generation")
    a = ActionChains(d, duration=20)
    a.move_to_element_with_offset(img, int(x0 * sx - w / 2), int(y0 * sy - h / 2)).click_and_hold()
    steps = 4
    for k in range(1, steps + 1):
        a.move_by_offset(int((x1 - x0) * sx / steps), int((y1 - y0) * sy / steps))
    a.release().perform()
    wait(d, "return document.getElementById('view').dataset.generation !== '%s' && document.body.dataset.busy === '0'" % gen,
         "the new frame")


def run_test(venue, rack_port):
    small = os.environ.get("MODE", "host") == "arm"  # qemu's softpipe: small frames
    # serve's defaults on the host (per-pixel direct light, relit frames); under qemu the
    # frames come from the caches (no shadow maps through softpipe) and are small
    S = L.Server(venue, tmp, ["--to", "tcp://127.0.0.1:%d" % rack_port,
                              "--looks", os.path.join(tmp, "looks-browser")] +
                 (["--max-size", "160x90", "--direct", "cache"] if small else []), name="browser")
    d = browser()
    sx = 160 / 1280.0 if small else 1.0
    try:
        d.get(S.url)
        idle(d)
        d.save_screenshot(os.path.join(tmp, "page-start.png"))
        ids = ["view", "brush-level", "brush-radius", "brush-unit", "mode", "view-select", "levels",
               "push", "live", "undo", "status"]
        missing = [i for i in ids if not d.find_elements(By.ID, i)]
        T.check(not missing, "page ids missing: %r" % missing)
        before = table(d)
        T.check(len(before) == 6 and all(abs(x - 0.15) < 1e-9 for x in before.values()),
                "levels table before painting: %r" % before)
        lvl = d.find_element(By.ID, "brush-level")
        lvl.clear()
        lvl.send_keys("4")
        drag(d, 500, 560, 800, 560)
        after = table(d)
        st, v = S.json("GET", "/api/venue")
        T.check(after != before, "the levels table changed: %r" % after)
        T.check(after == v["levels"], "the table equals GET /api/venue: %r vs %r" % (after, v["levels"]))
        d.save_screenshot(os.path.join(tmp, "page-painted.png"))
        st_text = d.find_element(By.ID, "status").text
        T.check("failed" not in st_text, "status after painting: %r" % st_text)
        d.find_element(By.ID, "undo").click()
        gen = d.execute_script("return document.getElementById('view').dataset.generation")
        wait(d, "return document.body.dataset.busy === '0' && document.getElementById('view').dataset.generation !== '%s'" % gen, "undo")
        # a drag is several dabs: undo walks them back one by one
        while d.find_element(By.ID, "undo").is_enabled():
            gen = d.execute_script("return document.getElementById('view').dataset.generation")
            d.find_element(By.ID, "undo").click()
            wait(d, "return document.body.dataset.busy === '0' && document.getElementById('view').dataset.generation !== '%s'" % gen, "undo")
        T.check(table(d) == before, "undo restores the previous levels: %r" % table(d))
        d.find_element(By.ID, "redo").click()
        wait(d, "return document.body.dataset.busy === '0' && document.getElementById('status').textContent.indexOf('done') >= 0", "redo")
        d.find_element(By.ID, "push").click()
        txt = wait(d, "const t = document.getElementById('status').textContent; return document.body.dataset.busy === '0' && t.indexOf('push') === 0 ? t : ''", "push")
        T.check(txt.startswith("push: 6 of 6 registers confirmed"), "push status: %r" % txt)
        levels = table(d)
        if shutil.which("mbpoll"):
            for k, (name, lv) in enumerate(sorted(levels.items())):
                lum = [l for l in v["luminaires"] if l["name"] == name][0]
                got = L.register(rack_port, lum["unit"], lum["register"])
                T.check(got == int(lv * 10000 + 0.5), "register of %s: %r, level %g" % (name, got, lv))
        else:
            T.skip("mbpoll is not installed: registers not read back")
        d.save_screenshot(os.path.join(tmp, "page-pushed.png"))
        # another client (a script, a second laptop) paints: the page follows over the WebSocket
        wait(d, "return document.body.dataset.ws === 'open'", "the page's WebSocket")
        gen = d.execute_script("return document.getElementById('view').dataset.generation")
        st, j = S.json("POST", "/api/stroke", {"view": "door", "x": 900 * sx, "y": 600 * sx, "r": 30 * sx,
                                               "luminance": 9})
        T.check(st == 200, "a script's stroke: %d" % st)
        wait(d, "return document.getElementById('view').dataset.generation === '%d' && document.body.dataset.busy === '0'"
             % j["generation"], "the script's stroke on the page")
        st, v2 = S.json("GET", "/api/venue")
        T.check(table(d) == v2["levels"] and v2["levels"] != levels,
                "the page's levels follow a script's stroke: %r vs %r" % (table(d), v2["levels"]))
        polls = d.execute_script("return document.body.dataset.polls || '0'")
        T.check(polls == "0", "through the WebSocket, not by polling (%s polls)" % polls)
        src = d.execute_script("return document.getElementById('view').src")
        T.check(src.startswith("blob:"), "the frame is an image the page fetched: %r" % src[:20])
        names = d.execute_script("return performance.getEntriesByType('resource').map(e => e.name)"
                                 ".filter(n => n.indexOf('/api/frame') >= 0)")
        T.check(names and all("format=jpeg" in n for n in names), "the page asks for JPEG frames: %r" % names[-1:])
    finally:
        d.quit()
        T.check(S.stop() == 0, "the server exits 0")


def run_bench(venue, n, name):
    # serve as a user starts it: the venue's own budget, plus what bench_serve.sh was given
    S = L.Server(venue, tmp, ["--looks", os.path.join(tmp, "looks-bench")] +
                 os.environ.get("SERVE_BENCH_ARGS", "").split(), name="bench-" + name)
    d = browser()
    out, parts = [], []
    try:
        d.get(S.url)
        idle(d)
        vw = S.json("GET", "/api/venue")[1]["views"][0]
        import random
        rng = random.Random(1)
        for k in range(n):
            x, y = rng.uniform(0.2, 0.8) * vw["width"], rng.uniform(0.5, 0.9) * vw["height"]
            gen = d.execute_script("return document.getElementById('view').dataset.generation")
            img = d.find_element(By.ID, "view")
            w = d.execute_script("return arguments[0].getBoundingClientRect().width", img)
            h = d.execute_script("return arguments[0].getBoundingClientRect().height", img)
            ActionChains(d, duration=0).move_to_element_with_offset(
                img, int(x * w / vw["width"] - w / 2), int(y * h / vw["height"] - h / 2)).click().perform()
            wait(d, "return document.getElementById('view').dataset.generation !== '%s' && document.body.dataset.busy === '0' && window.lastStrokeMs !== undefined" % gen, "frame")
            out.append(d.execute_script("const t = window.lastStrokeMs; window.lastStrokeMs = undefined; return t;"))
            parts.append(d.execute_script("return window.lastStrokeParts"))
    finally:
        d.quit()
        S.stop()
    return out, parts


def phases(parts):
    """Median of each phase: the stroke request (pointer down to its answer: paint, solve,
    the answer), the frame request (to its headers), body and decode, and the server's own
    Server-Timing figures (render wall and CPU, the renderer's passes, encoding) and the
    WebSocket message's (paint and solve, wall and CPU)."""
    cols = {"stroke": [], "frame_req": [], "decode": []}
    for p in parts:
        if not p or not p.get("frame"):
            continue
        cols["stroke"].append(p["stroke_ms"])
        cols["frame_req"].append(p["frame"]["request_ms"])
        cols["decode"].append(p["frame"]["body_decode_ms"])
        for k, v in (p.get("server") or {}).items():  # the WebSocket message's: paint and solve
            cols.setdefault(k.replace("_ms", "").replace("stroke", "paint"), []).append(v)
        for item in (p["frame"]["server"] or "").split(","):
            k, _, v = item.strip().partition(";dur=")
            if k in ("render", "render_cpu", "gbuffer", "shade", "post", "encode", "encode_cpu"):
                cols.setdefault(k, []).append(float(v))
    return {k: sorted(v)[len(v) // 2] for k, v in cols.items() if v}


if len(sys.argv) > 2 and sys.argv[1] == "--bench":
    n = int(sys.argv[2])
    for venue in sys.argv[3:]:
        ms, parts = run_bench(venue, n, os.path.basename(venue))
        ms = sorted(ms)
        med, p95 = ms[len(ms) // 2], ms[min(len(ms) - 1, int(0.95 * len(ms)))]
        print("serve_latency %s strokes %d median_ms %.1f p95_ms %.1f" % (os.path.basename(venue), n, med, p95))
        ph = phases(parts)
        print("serve_phases %s %s" % (os.path.basename(venue),
                                      " ".join("%s %.1f" % (k, ph[k]) for k in sorted(ph))))
    sys.exit(0)

venue = os.path.join(tmp, "meeting.lpv")
if not os.path.exists(venue) and not L.bake("meeting", venue):
    T.check(False, "luxbake could not bake the meeting room")
    T.done()
rack, rport = L.start_rack(tmp)
try:
    run_test(venue, rport)
finally:
    rack.terminate()
    rack.wait()
T.done()
