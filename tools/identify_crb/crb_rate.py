"""Cramer-Rao bounds of one campaign trial at a multiple of the campaign's sample rate.

Why (docs/identify-crb.md, "Correction, 2026-12-24"): at the campaign's own rate (six times
V/a for the fast passes) seisig's synthesis carries small V-dependent artefacts, 1e-3 of
the derivative columns, that the Fisher matrix counts as information. At 4x and 8x the
rate (same one-sided noise PSD, so the same information per Hz) the bounds agree with each
other and with the identifier's own signal model; at 1x they are up to 2.3x smaller.

Nuisances: the closest approach's time, one complex gain per harmonic band (the vehicle's
harmonic amplitudes and phases are unknown for a vehicle outside the library), and the
layout: its scale (set S, shape known) or every spacing (set D). The bands are
m f_tr (1 +- 1.5 V/c_R) +- 2 Hz for m in (1,) or (1, 2, 4); the rest of the spectrum is left
out. The ground (sand, its loss factor) is known.

    python3 crb_rate.py VEHICLE SPEED OFFSET [MULTIPLE] [--sets S,D]

prints one JSON line: for each band choice and set, [sigma_V/V, sigma_a/a, sigma_ftr/ftr, sigma_d/d].
Needs the release binary (cargo build --release) or $SEISIG, numpy and scipy.
"""
import argparse
import json
import math

import numpy as np
from scipy.fft import irfft, rfft, rfftfreq
from scipy.signal import hilbert

import crbcore as cc

C_SAND = math.sqrt(2.0 - 2.0 / math.sqrt(3.0)) * math.sqrt(4.0e7 / 1800.0)   # exact c_R, nu = 0.25


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("vehicle")
    ap.add_argument("speed", type=float)
    ap.add_argument("offset", type=float)
    ap.add_argument("multiple", type=float, nargs="?", default=4.0)
    ap.add_argument("--sets", default="S,D")
    a = ap.parse_args()
    sets = a.sets.split(",")
    base_fs = cc.campaign_fs
    cc.campaign_fs = lambda v, pitch: a.multiple * base_fs(v, pitch)
    tr = cc.Trial(a.vehicle, a.speed, a.offset)
    s = tr.campaign_record()
    sigma2, _, _, _ = cc.noise_sigma2(s, tr.fs)   # N0 from the record's own B and mean square: rate-independent
    s0, D = cc.derivatives(tr, with_loss=False, with_layout="D" in sets)
    spacings = sorted((k for k in D if k.startswith("lnE")), key=lambda k: int(k[3:]))
    h = 4e-5
    up = [e * math.exp(h) for e in tr.spacings]
    dn = [e * math.exp(-h) for e in tr.spacings]
    D["lnS"] = (tr.model(spacings=up) - tr.model(spacings=dn)) / (2 * h)
    f = rfftfreq(len(s0), 1.0 / tr.fs)
    mach = a.speed / C_SAND

    def band(x, lo, hi):
        spec = rfft(x)
        spec[(f < lo) | (f >= hi)] = 0
        return irfft(spec, len(x))

    out = {"vehicle": a.vehicle, "V": a.speed, "d": a.offset, "multiple": a.multiple, "fs": tr.fs}
    for label, orders in [("h1", [1]), ("h124", [1, 2, 4])]:
        cols = {k: np.zeros_like(s0) for k in D}
        gains = []
        for m in orders:
            lo = m * tr.ftr * (1 - 1.5 * mach) - 2
            hi = m * tr.ftr * (1 + 1.5 * mach) + 2
            if hi >= tr.fs / 2:
                continue
            for k in D:
                cols[k] = cols[k] + band(D[k], lo, hi)
            sb = band(s0, lo, hi)
            cols["gr%d" % m] = sb
            cols["gi%d" % m] = np.imag(hilbert(sb))
            gains += ["gr%d" % m, "gi%d" % m]
        for st in sets:
            layout = ["lnS"] if st == "S" else spacings
            names = ["lnV", "lna", "lnd", "tau"] + gains + layout
            sv, sa, sf, sd, _ = cc.crb_rel(cc.fisher(cols, names, sigma2), names)
            out["%s_%s" % (label, st)] = [sv, sa, sf, sd]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
