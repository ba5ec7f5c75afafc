"""Helpers for the serve tests and bench: start luxpaint serve / rack as the user would,
read their printed addresses, speak HTTP with the standard library, read PFM and Modbus
registers (mbpoll). No third-party module."""
import atexit, http.client, json, os, re, shlex, signal, struct, subprocess, sys, time

LUXPAINT = shlex.split(os.environ.get("LUXPAINT", "build/host/bin/luxpaint"))
LUXBAKE = os.environ.get("LUXBAKE", "build/host/bin/luxbake")
ROOT = os.environ.get("LUX_ROOT", ".")


_started = []  # every process a test starts is killed when the test ends, however it ends


@atexit.register
def _cleanup():
    for p in _started:
        if p.poll() is None:
            p.kill()
            p.wait()


def _spawn(*a, **kw):
    p = subprocess.Popen(*a, **kw)
    _started.append(p)
    return p


class Counter:
    def __init__(self, name):
        self.name, self.passed, self.failed, self.skipped = name, 0, 0, 0

    def check(self, cond, what):
        if cond:
            self.passed += 1
        else:
            self.failed += 1
            print("check failed: " + what, file=sys.stderr, flush=True)
        return cond

    def skip(self, why):
        self.skipped += 1
        print("%s: skipped: %s" % (self.name, why), file=sys.stderr, flush=True)

    def done(self):
        print("%d passed, %d failed, %d skipped" % (self.passed, self.failed, self.skipped))
        sys.exit(1 if self.failed else 0)


def wait_line(proc, log, pattern, timeout=120):
    """Wait until the process' log has a line matching pattern; return the match."""
    t0 = time.time()
    while time.time() - t0 < timeout:
        with open(log) as f:
            m = re.search(pattern, f.read(), re.M)
        if m:
            return m
        if proc.poll() is not None:
            break
        time.sleep(0.1)
    with open(log) as f:
        raise RuntimeError("no '%s' from %s: %s" % (pattern, log, f.read()[-2000:]))


def bake(scene, out):
    log = out + ".log"
    with open(log, "w") as f:
        rc = subprocess.call([LUXBAKE, os.path.join(ROOT, "scenes", scene, "venue.ini"), "-o", out],
                             stdout=f, stderr=subprocess.STDOUT)
    return rc == 0


def start_rack(tmp, registers=16):
    log = os.path.join(tmp, "rack.log")
    p = _spawn(LUXPAINT + ["rack", "--listen", "127.0.0.1:0", "--unit", "1,2",
                                     "--registers", str(registers)],
                         stdout=open(log, "w"), stderr=subprocess.STDOUT)
    m = wait_line(p, log, r"^listening on tcp://127\.0\.0\.1:(\d+)$")
    return p, int(m.group(1))


class Server:
    def __init__(self, venue, tmp, args=(), env=None, name="serve"):
        self.log = os.path.join(tmp, name + ".log")
        e = dict(os.environ)
        e.update(env or {})
        self.proc = _spawn(LUXPAINT + ["serve", venue, "--listen", "127.0.0.1:0"] + list(args),
                                     stdout=open(self.log, "w"), stderr=subprocess.STDOUT, env=e)
        m = wait_line(self.proc, self.log, r"^open http://127\.0\.0\.1:(\d+)/\?token=(\S+)$", 300)
        self.port, self.token = int(m.group(1)), m.group(2)
        self.url = "http://127.0.0.1:%d/?token=%s" % (self.port, self.token)

    def request(self, method, path, body=None, token=True, headers=None, raw=None, timeout=None):
        """(status, headers dict, body bytes). token: True = Bearer, a string = that Bearer,
        False = none."""
        if timeout is None:  # under qemu's softpipe on a loaded machine a frame takes minutes
            timeout = max(WAIT, 120)
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        h = dict(headers or {})
        if token is True:
            h["Authorization"] = "Bearer " + self.token
        elif isinstance(token, str):
            h["Authorization"] = "Bearer " + token
        data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
        if data is not None:
            h["Content-Type"] = "application/json"
        c.request(method, path, body=data, headers=h)
        r = c.getresponse()
        out = (r.status, {k.lower(): v for k, v in r.getheaders()}, r.read())
        c.close()
        return out

    def json(self, method, path, body=None, **kw):
        st, h, b = self.request(method, path, body, **kw)
        try:
            return st, json.loads(b.decode())
        except ValueError:
            return st, None

    def stop(self, sig=signal.SIGTERM, timeout=60):
        self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return -1

    def rss_kib(self):
        # the server itself (the last process of a qemu prefix is the same pid)
        with open("/proc/%d/status" % self.proc.pid) as f:
            return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


def pfm_read(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    assert parts[0] == b"Pf"
    w, h = map(int, parts[1].split())
    scale = float(parts[2])
    fmt = "<" if scale < 0 else ">"
    vals = struct.unpack(fmt + "%df" % (w * h), parts[3][: 4 * w * h])
    return w, h, vals


def pfm_at(img, x, y):
    w, h, vals = img
    return vals[(h - 1 - y) * w + x]  # PFM's first row is the bottom one


def register(port, unit, reg):
    out = subprocess.run(["mbpoll", "-m", "tcp", "-p", str(port), "-1", "-0", "-a", str(unit),
                          "-r", str(reg), "-c", "1", "127.0.0.1"], capture_output=True, text=True,
                         timeout=30).stdout
    m = re.search(r"^\[%d\]:\s*(\d+)" % reg, out, re.M)
    return int(m.group(1)) if m else None


# JPEG frames against PNG frames of the same view and mode: what the 8-bit levels may move
# by (per channel, over the whole image) at serve's quality 90 with 4:2:0 chroma. Measured
# on the three shipped venues in all four modes at 1280x720: means 0.02-0.8, 99th
# percentiles 1-7; at 320x180 (the qemu runs: edges are more of the pixels) up to 13.
JPEG_MEAN_TOL = 1.5
JPEG_P99_TOL = 10 if os.environ.get("MODE", "host") != "arm" else 16


def have_pil():
    try:
        import PIL.Image  # noqa: F401  (Debian python3-pil, tools/deps.sh test set)
        return True
    except ImportError:
        return False


def decode(data):
    """Decode a PNG or JPEG with PIL (python3-pil): an RGB PIL image."""
    import io
    from PIL import Image
    im = Image.open(io.BytesIO(data))
    im.load()
    return im.convert("RGB")


def channel_diffs(a, b):
    """Per channel (mean, 99th percentile) of |a - b| over two RGB images of one size,
    from the histogram of PIL's absolute difference."""
    from PIL import ImageChops
    h = ImageChops.difference(a, b).histogram()
    n = a.size[0] * a.size[1]
    out = []
    for c in range(3):
        hc = h[256 * c:256 * (c + 1)]
        mean = sum(k * hc[k] for k in range(256)) / float(n)
        acc, p99 = 0, 255
        for k in range(256):
            acc += hc[k]
            if acc >= 0.99 * n:
                p99 = k
                break
        out.append((mean, p99))
    return out


def jpeg_size(data):
    """(width, height) from a baseline JPEG's SOF0 segment, walking the markers; None when
    data is not a well-formed JPEG up to its frame header."""
    if data[:2] != b"\xff\xd8":
        return None
    k = 2
    while k + 4 <= len(data):
        if data[k] != 0xFF:
            return None
        marker, seg = data[k + 1], struct.unpack(">H", data[k + 2:k + 4])[0]
        if marker in (0xC0, 0xC1, 0xC2):
            h, w = struct.unpack(">HH", data[k + 5:k + 9])
            return w, h
        k += 2 + seg
    return None


# how long a test waits on one answer: under qemu's softpipe on a loaded machine a frame
# (which the loop runs to its end) takes minutes
WAIT = 900 if os.environ.get("MODE", "host") == "arm" else 60


def ws_connect(port, token=None, path="/ws", headers=None, timeout=WAIT):
    """A WebSocket client (Debian python3-websocket) on serve's /ws; token as ?token=."""
    import websocket
    q = "?token=" + token if token is not None else ""
    return websocket.create_connection("ws://127.0.0.1:%d%s%s" % (port, path, q), timeout=timeout,
                                       header=headers or [], subprotocols=["luxpaint"])


def have_ws():
    try:
        import websocket  # noqa: F401
        return True
    except ImportError:
        return False
