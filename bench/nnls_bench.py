#!/usr/bin/python3
"""luxpaint nnls against SciPy's Lawson-Hanson (scipy.optimize.nnls) on the same problems,
in the same run. Problems come from a fixed seed; they are written once as Matrix Market
files under bench/out/ (17 significant digits: the C side reads the exact same doubles).
Both objectives ||Ax - b||^2 are computed here, by the same numpy code, from each x.
Usage: nnls_bench.py LUXPAINT OUTDIR SWEEP.dat   (prints a Markdown section; writes the
time-against-size sweep, columns n, luxpaint s, SciPy s, to SWEEP.dat)"""
import os
import subprocess
import sys
import time

import numpy as np
import scipy
import scipy.optimize as so

SEED = 20260101
VERSION = 2  # part of every file name: change it when the problems change


def problems():
    """(name, A, b, note) for each benchmark problem, deterministic."""
    rng = np.random.default_rng(SEED)
    out = []

    def planted(m, n, frac, noise, lo=0.0):
        A = rng.random((m, n))
        x = lo + rng.random(n)
        x[rng.random(n) >= frac] = 0.0
        b = A @ x
        b += noise * np.linalg.norm(b) / np.sqrt(m) * rng.standard_normal(m)
        return A, b

    A, b = planted(2000, 50, 0.5, 0.05)
    out.append(("2000x50", A, b, "half the columns planted, 5% noise"))
    A, b = planted(3000, 500, 0.5, 0.05)
    out.append(("3000x500", A, b, "half the columns planted, 5% noise"))
    A, b = planted(2284, 2067, 0.02, 0.01)
    out.append(("2284x2067 few free", A, b, "2% of columns planted, 1% noise"))
    A, b = planted(2284, 2067, 1.0, 1e-4, lo=0.5)
    out.append(("2284x2067 most free", A, b, "all columns planted, 0.01% noise"))
    m, n = 3000, 500
    t, c = np.arange(m) / m, np.arange(n) / n
    A = np.exp(-(((t[:, None] - c[None, :]) / 0.02) ** 2))
    b = np.sin(6 * t) + 1 + 0.1 * rng.standard_normal(m)
    out.append(("3000x500 bumps", A, b, "overlapping Gaussian columns, smooth b: ill-conditioned"))
    return out


def write_mtx(path, M):
    if os.path.exists(path):
        return
    M = np.atleast_2d(M.T).T if M.ndim == 1 else M
    rows, cols = M.shape
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("%%%%MatrixMarket matrix array real general\n%d %d\n" % (rows, cols))
        f.write("\n".join(map(repr, M.ravel(order="F").tolist())))
        f.write("\n")
    os.replace(tmp, path)


def read_x(path):
    with open(path) as f:
        lines = [l for l in f.read().split("\n")[2:] if l.strip()]
    return np.array([float(v) for v in lines])


def run_lux(lux, a, b, x, reps):
    best, keys = None, {}
    for _ in range(reps):
        p = subprocess.run([lux, "nnls", a, b, "-o", x], capture_output=True, text=True)
        if p.returncode not in (0, 4):
            raise RuntimeError("luxpaint nnls failed: " + p.stderr)
        kv = dict(l.split(" ", 1) for l in p.stdout.splitlines() if " " in l)
        t = float(kv["time_ms"]) / 1e3
        if best is None or t < best:
            best, keys = t, kv
    return best, keys, read_x(x)


def run_scipy(A, b, reps):
    Af = np.asfortranarray(A)
    best, x, capped = None, None, False
    for _ in range(reps):
        t0 = time.perf_counter()
        try:
            x, _ = so.nnls(Af, b)
        except RuntimeError:
            capped = True
            break
        t = time.perf_counter() - t0
        best = t if best is None else min(best, t)
    if capped:  # its default cap is 3n; run once more with room to finish, for the objective
        t0 = time.perf_counter()
        try:
            x, _ = so.nnls(Af, b, maxiter=100 * A.shape[1])
            best = time.perf_counter() - t0
        except RuntimeError:
            x, best = None, None
    return best, x, capped


def sweep(lux, outdir, datfile):
    """All columns free at the solution (the dearest case), n = 100 .. 1600, m = 1.1 n."""
    rng = np.random.default_rng(SEED + 1)
    with open(datfile, "w") as f:
        f.write("# n luxpaint_s scipy_s\n")
        for n in (100, 200, 400, 800, 1600):
            m = n + n // 10
            A = rng.random((m, n))
            b = A @ (0.5 + rng.random(n))
            b += 1e-4 * np.linalg.norm(b) / np.sqrt(m) * rng.standard_normal(m)
            pa, pb, px = (os.path.join(outdir, "nnls%d_sweep%d_%s.mtx" % (VERSION, n, k))
                          for k in ("A", "b", "x"))
            write_mtx(pa, A)
            write_mtx(pb, b)
            tl, _, _ = run_lux(lux, pa, pb, px, 3)
            ts, _, _ = run_scipy(A, b, 1 if n > 500 else 3)
            f.write("%d %.6g %.6g\n" % (n, tl, ts if ts else float("nan")))


def main():
    lux, outdir, datfile = sys.argv[1], sys.argv[2], sys.argv[3]
    os.makedirs(outdir, exist_ok=True)
    rows = []
    for name, A, b, note in problems():
        tag = name.replace(" ", "_")
        pa, pb, px = (os.path.join(outdir, "nnls%d_%s_%s.mtx" % (VERSION, tag, k))
                      for k in ("A", "b", "x"))
        write_mtx(pa, A)
        write_mtx(pb, b)
        big = A.shape[1] > 1000
        tl, kv, xl = run_lux(lux, pa, pb, px, 3 if big else 7)
        ts, xs, capped = run_scipy(A, b, 1 if big else 5)
        fl = float(np.sum((A @ xl - b) ** 2))
        fs = float(np.sum((A @ xs - b) ** 2)) if xs is not None else float("nan")
        rows.append((name, note, A.shape, tl, kv, fl, ts, fs, capped, int(np.sum(xl > 0))))
    print("## NNLS solver vs SciPy\n")
    print("Dense non-negative A (uniform [0,1) unless said), b = A x* + noise, seed %d; problems in %s/."
          % (SEED, outdir))
    print("luxpaint: `luxpaint nnls A.mtx b.mtx -o x.mtx`, solve time as printed (`time_ms`), "
          "best of 7 (3 for n > 1000). SciPy %s `scipy.optimize.nnls` (Fortran Lawson-Hanson, "
          "default cap 3n), best of 5 (1 for n > 1000), timed around the call on in-memory arrays. "
          "Both objectives ||Ax-b||^2 recomputed by numpy from each x.\n" % scipy.__version__)
    print("| problem | free at solution | luxpaint s | SciPy s | speed-up | luxpaint objective "
          "| SciPy objective | lux iterations | lux kkt_max | SciPy cap |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, note, shp, tl, kv, fl, ts, fs, capped, nfree in rows:
        ratio = ts / tl if ts else float("nan")
        print("| %s (%s) | %d of %d | %.4f | %s | %.1fx | %.10g | %.10g | %s | %s | %s |" % (
            name, note, nfree, shp[1], tl, "%.4f" % ts if ts else "n/a", ratio, fl, fs,
            kv.get("iterations"), kv.get("kkt_max"),
            "hit 3n (re-run with 100n)" if capped else "within 3n"))
    worst = min(r[6] / r[3] for r in rows if r[6])
    eq = all(r[5] <= r[7] * (1 + 1e-9) + 1e-12 for r in rows if r[7] == r[7])
    print("\nSmallest speed-up %.1fx (goal >= 3x); luxpaint objective <= SciPy's (to 1e-9 "
          "relative) on every problem: %s.\n" % (worst, "yes" if eq else "NO"))
    sweep(lux, outdir, datfile)


if __name__ == "__main__":
    main()
