#!/usr/bin/python3
"""Write luxpaint's sample IES LM-63-2002 files (scenes/ies/*.ies) from analytic
intensity distributions. Standard library only.

Each distribution is a shape s(gamma, C) with peak 1, scaled so that its exact integral
over the sphere is the luminaire's intended flux; that flux goes into the user keyword
[_FLUX] (lm), with [_PEAK] (cd) and, for round beams, [_BEAM] / [_FIELD] (full angles at
50 % / 10 % of peak). The candela table samples the same function, so a parser's
zonal-constant flux of the table must come out within a fraction of a percent of [_FLUX]
(tests/test_ies.c checks that). Absolute photometry throughout (lumens = -1,
multiplier 1). These are sample data, not measurements of any product.

Usage: tools/mkies.py [OUTDIR]      (default: scenes/ies next to this script's parent)
"""
import math
import os
import sys

LN2, LN10 = math.log(2.0), math.log(10.0)
DATE = "2026-12-12"


def super_gauss(beam_deg, field_deg):
    """Axial shape exp(-ln2 (t/tb)^p), exactly 0.5 at beam/2 and 0.1 at field/2."""
    tb, tf = math.radians(beam_deg / 2), math.radians(field_deg / 2)
    p = math.log(LN10 / LN2) / math.log(tf / tb)
    return lambda g, c: math.exp(-LN2 * (g / tb) ** p) if g < math.pi / 2 else 0.0


def cyc_flood():
    """Asymmetric cyc flood, bilateral about the C0-C180 plane: the peak sits 15 deg off
    the axis towards C0 and the light spreads far towards C0 (down the cyc from a top
    unit: set `across` to the direction the cyc runs away from the unit), little towards
    C180, and wide (flat-topped) across in C90/C270. Fades to 0 at gamma 90."""
    a0, wfar, wnear = math.radians(15), math.radians(38), math.radians(14)
    wside = math.radians(48)

    def s(g, c):
        if g >= math.pi / 2:
            return 0.0
        dx = math.sin(g) * math.cos(c)
        dy = math.sin(g) * math.sin(c)
        dz = math.cos(g)
        alpha = math.atan2(dx, dz)                      # in the C0-C180 plane
        beta = math.atan2(dy, math.hypot(dx, dz))       # across it
        w = wfar if alpha > a0 else wnear
        f = math.exp(-((alpha - a0) / w) ** 2)
        h = math.exp(-LN2 * (abs(beta) / wside) ** 4)
        return f * h * math.sqrt(dz)
    return s


def simpson(f, a, b, n):
    h = (b - a) / n
    s = f(a) + f(b)
    for i in range(1, n):
        s += (4 if i % 2 else 2) * f(a + i * h)
    return s * h / 3


def solid_angle(shape, planes):
    """Exact (to ~1e-7) integral of shape over the sphere, sr."""
    if planes == "axial":
        return 2 * math.pi * simpson(lambda g: shape(g, 0.0) * math.sin(g), 0, math.pi / 2,
                                     20000)
    # bilateral: integrate C over 0..pi and double
    ring = lambda g: simpson(lambda c: shape(g, c), 0, math.pi, 360)
    return 2 * simpson(lambda g: ring(g) * math.sin(g), 0, math.pi / 2, 720)


def peak_of(shape, planes):
    if planes == "axial":
        return 1.0
    return max(shape(math.radians(g / 4), math.radians(c))
               for g in range(0, 361) for c in range(0, 181, 5))


def wrap(values, per_line=10):
    out = []
    for i in range(0, len(values), per_line):
        out.append(" ".join(values[i:i + per_line]))
    return out


def fmt(x):
    s = "%.6g" % x
    return s


SAMPLES = [
    # name, keywords, planes, shape, flux lm, watts, opening (w, l, h) m, gamma step
    dict(file="profile-26deg.ies", lumcat="LP-PROF26",
         luminaire="Ellipsoidal profile spot, 26 deg field (theatre FOH), sample",
         lamp="575 W tungsten halogen (HPL-type), 1 lamp",
         beam=17.0, field=26.0, flux=7400.0, watts=575, opening=(-0.15, 0, 0), step=0.5),
    dict(file="profile-36deg.ies", lumcat="LP-PROF36",
         luminaire="Ellipsoidal profile spot, 36 deg field (theatre FOH), sample",
         lamp="575 W tungsten halogen (HPL-type), 1 lamp",
         beam=24.0, field=36.0, flux=7800.0, watts=575, opening=(-0.15, 0, 0), step=0.5),
    dict(file="fresnel-50deg.ies", lumcat="LP-FRES50",
         luminaire="Fresnel wash, 50 deg beam at full flood, sample",
         lamp="650 W tungsten halogen, 1 lamp",
         beam=50.0, field=84.0, flux=5200.0, watts=650, opening=(-0.15, 0, 0), step=1.0),
    dict(file="gallery-spot-15deg.ies", lumcat="LP-TRK15",
         luminaire="Gallery track spot, 15 deg beam, LED, sample",
         lamp="LED module 3000 K, 20 W",
         beam=15.0, field=30.0, flux=1400.0, watts=20, opening=(-0.05, 0, 0), step=0.5),
    dict(file="cyc-flood-asym.ies", lumcat="LP-CYC1",
         luminaire="Asymmetric cyclorama flood (throw towards C0), LED, sample",
         lamp="LED RGBW array, 150 W",
         beam=None, field=None, flux=7000.0, watts=150, opening=(0.30, 0.20, 0), step=1.0),
]


def write(sample, outdir):
    if sample["beam"] is not None:
        shape, planes = super_gauss(sample["beam"], sample["field"]), "axial"
    else:
        shape, planes = cyc_flood(), "bilateral"
    omega = solid_angle(shape, planes)
    pk = peak_of(shape, planes)
    scale = sample["flux"] / omega           # cd per unit of shape
    step = sample["step"]
    gammas = [i * step for i in range(int(round(90 / step)) + 1)]
    cplanes = [0.0] if planes == "axial" else [5.0 * i for i in range(37)]
    lines = [
        "IESNA:LM-63-2002",
        "[TEST] luxpaint-%s" % sample["lumcat"],
        "[TESTLAB] none: generated from an analytic distribution by tools/mkies.py",
        "[ISSUEDATE] %s" % DATE,
        "[MANUFAC] luxpaint sample data",
        "[LUMCAT] %s" % sample["lumcat"],
        "[LUMINAIRE] %s" % sample["luminaire"],
        "[LAMP] %s" % sample["lamp"],
        "[OTHER] Not a measurement of any product: plausible sample photometry for",
        "[MORE] luxpaint's sample venues. Absolute photometry at full output.",
        "[_FLUX] %.6g" % sample["flux"],
        "[_PEAK] %.6g" % (scale * pk),
    ]
    if sample["beam"] is not None:
        lines += ["[_BEAM] %g" % sample["beam"], "[_FIELD] %g" % sample["field"]]
    lines += [
        "TILT=NONE",
        "1 -1 1 %d %d 1 2 %s %s %s" % ((len(gammas), len(cplanes)) +
                                       tuple(fmt(v) for v in sample["opening"])),
        "1 1 %g" % sample["watts"],
    ]
    lines += wrap([fmt(g) for g in gammas])
    lines += wrap([fmt(c) for c in cplanes])
    for c in cplanes:
        row = [fmt(scale * shape(math.radians(g), math.radians(c))) for g in gammas]
        lines += wrap(row)
    path = os.path.join(outdir, sample["file"])
    tmp = path + ".tmp"
    with open(tmp, "w", newline="\r\n") as f:   # CRLF, as LM-63 prescribes
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)
    print("%s: %d x %d, peak %.0f cd, flux %.0f lm" % (path, len(gammas), len(cplanes),
                                                      scale * pk, sample["flux"]))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    outdir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "scenes", "ies")
    os.makedirs(outdir, exist_ok=True)
    for s in SAMPLES:
        write(s, outdir)


if __name__ == "__main__":
    main()
