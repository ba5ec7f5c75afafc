#!/usr/bin/python3
"""Write a consistent NNLS problem over a tight cluster of near-identical luminaires as
Matrix Market files A.mtx, b.mtx, x.mtx (the planted levels), for `luxpaint nnls`.

The kernel is direct transport from a point source to a line of caches on [-4, 4] m:
luminaire j hangs at height h above position c_j, cache i sits at t_i, and
    A[i, j] = h / (h^2 + (t_i - c_j)^2)^(3/2)          (cos^3 / d^2, peak 1 / h^2)
with h = 3 min(1, 10 / n) (so that wide clusters of many can be well conditioned). The
luminaires are spaced s apart around the centre; s is found by bisection so that the
2-norm condition number of A (numpy's SVD) is the one asked for. b = A x with planted
levels x in [0.5, 1.5], so the optimum has every column free and residual at rounding
level (about 1e-15 ||b||). tests/test_nnls.c builds the same family in C (there the
condition is nnls_condest's 1-norm estimate).

Usage: tools/mkcluster.py OUTDIR [N [COND [M [SEED]]]]   (defaults 10 4e7 60 1)
Prints the spacing and the condition number reached. Needs numpy.
"""
import math
import os
import sys

import numpy as np


def kernel(m, n, s, width=8.0):
    h = 3.0 * min(1.0, 10.0 / n)
    t = np.linspace(-width / 2, width / 2, m)
    c = s * (np.arange(n) - (n - 1) / 2.0)
    d = t[:, None] - c[None, :]
    return h / (h * h + d * d) ** 1.5


def cluster(m, n, cond, width_of_line=8.0):
    """Spacing s with cond(A) = cond (log-bisection; cond falls as s grows while the
    cluster is no longer than the line)."""
    lo, hi = 1e-9, width_of_line / max(n - 1, 1)
    for _ in range(100):
        s = math.sqrt(lo * hi)
        if np.linalg.cond(kernel(m, n, s)) > cond:
            lo = s
        else:
            hi = s
    return s, kernel(m, n, s)


def write(path, M):
    M = M.reshape(-1, 1) if M.ndim == 1 else M
    with open(path, "w") as f:
        f.write("%%%%MatrixMarket matrix array real general\n%d %d\n" % M.shape)
        f.write("\n".join(repr(v) for v in M.ravel(order="F").tolist()) + "\n")


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    cond = float(sys.argv[3]) if len(sys.argv) > 3 else 4e7
    m = int(sys.argv[4]) if len(sys.argv) > 4 else 60
    seed = int(sys.argv[5]) if len(sys.argv) > 5 else 1
    s, A = cluster(m, n, cond)
    x = 0.5 + np.random.default_rng(seed).random(n)
    os.makedirs(out, exist_ok=True)
    write(os.path.join(out, "A.mtx"), A)
    write(os.path.join(out, "b.mtx"), A @ x)
    write(os.path.join(out, "x.mtx"), x)
    print("m %d n %d spacing %.6g m cond %.4g" % (m, n, s, np.linalg.cond(A)))


if __name__ == "__main__":
    main()
