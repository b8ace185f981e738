#!/usr/bin/env python3
"""Cramer-Rao bounds for a wheeled vehicle whose axles each carry their own complex gain (set G).

Background: docs/identify-crb.md, sections "Correction, 2026-12-24" and "Wheeled vehicles with a
gain per axle (set G), 2026-12-24". crb_rate.py's set S takes one complex gain per harmonic band
shared by every axle and the layout's shape as known. seisig's wheeled identifier instead gives
every axle's burst its own complex gain per band and leaves every axle position free. This
script bounds that model:

    band m:  s_m(t) = sum_n g_{m,n} u_m(t - tau - D_n)

u_m the first axle's band-m signal, taken from seisig itself: `seisig signal` of a one-axle copy of
the vehicle file (axle_spacings_m = []), so the axle's own Doppler, geometry, loss and quarter-car
response are seisig's. D_1 = 0, D_n (n >= 2) free, g_{m,n} free complex (real part: the band
signal, imaginary part: its Hilbert transform). Parameters of interest ln V and ln d; nuisances
ln a (the pitch, so f_tr), tau, D_2..D_N and the 2*N*M gain components. The bands, the rate (4x the
campaign's) and the noise (one-sided PSD N0 = ms/(10 B) of the campaign record at that rate,
sample variance N0 fs/2) are crb_rate.py's. Harmonics 1, 2, 4 (those below Nyquist); the main
result uses a band only if its noise-free energy is >= SNR_MIN * sigma^2 (a band far below the
noise holds only seisig's numerical floor, which the finite differences turn into spurious
information); the *_allbands fields keep every band, as crb_rate.py does.

Also computed per trial, for comparison on the same trials:
  S   crb_rate.py's set S, from full-vehicle records (shared gain per band, layout scale free);
  SP  set S rebuilt from the one-axle pieces (nested in G exactly: a check on S);
  GK  per-axle gains, the layout known (D_n = E_1n/V);
  GS  per-axle gains, the layout's scale free (shape known);
  G   per-axle gains, every axle position free (the identifier's model).
and a check that the one-axle pieces, delayed by E_1n/V and summed with g = 1, reproduce the
full record's band signals (rel_err_sum, per band), and the per-band least-squares gains of each
axle against the full record (their modulus and phase).

Run from the repository root (needs target/release/seisig or $SEISIG, numpy, scipy):

    nice -n 10 python3 tools/identify_crb/crb_gain.py truck6x6 --trials 0-99 --workers 2
    nice -n 10 python3 tools/identify_crb/crb_gain.py fuchs --trials 0-99 --workers 2
    python3 tools/identify_crb/crb_gain.py --summary        # tables from crb_gain_rows.jsonl

Rows go to tools/identify_crb/crb_gain_rows.jsonl (a rerun skips trials done) and, with
--summary, to crb_gain_trials.csv. Every 10th trial is also done with every finite-difference
step halved (the *_half fields). About 20-40 s per trial on one core (the truck), more for fuchs.
"""
import argparse
import json
import math
import os
import sys
from multiprocessing import Pool

import numpy as np
from scipy.fft import irfft, rfft, rfftfreq
from scipy.signal import hilbert
from scipy.special import erf

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import crbcore as cc  # noqa: E402

cc.VEHICLES.setdefault("fuchs", os.path.join(cc.REPO, "vehicles", "fuchs.toml"))
ROWS = os.environ.get("CRB_GAIN_ROWS", os.path.join(HERE, "crb_gain_rows.jsonl"))
CSV = os.environ.get("CRB_GAIN_CSV", os.path.join(HERE, "crb_gain_trials.csv"))
C_SAND = math.sqrt(2.0 - 2.0 / math.sqrt(3.0)) * math.sqrt(4.0e7 / 1800.0)   # exact c_R, nu = 0.25
ORDERS = [1, 2, 4]
MULT = float(os.environ.get("CRB_MULT", "4.0"))
H = 4e-6       # ln V, ln a, ln d steps (crbcore's)
H_S = 4e-5     # ln(layout scale) step (crb_rate.py's)
SETS = ["S", "SP", "GK", "GS", "G"]
SNR_MIN = 1.0   # a band is used if its energy over sigma^2 is at least this


def read_trials():
    rows = []
    with open(os.path.join(HERE, "trials.csv")) as f:
        next(f)
        for line in f:
            k, _, _, v, d = line.strip().split(",")
            rows.append((int(k), float(v), float(d)))
    return rows


class Trial4(cc.Trial):
    """crbcore.Trial at MULT x the campaign rate, with a cache of wide seisig records."""

    def __init__(self, vehicle, speed, offset):
        super().__init__(vehicle, speed, offset)
        self.fs = MULT * cc.campaign_fs(speed, self.pitch)
        self.E1n = [0.0] + list(np.cumsum(self.spacings))
        # one-axle wide drive: long enough that the last axle's delayed copy starts >= 4 s early
        self.W1 = self.X + self.V * cc.M_START + self.E1n[-1]

    def wide(self, V, a, d, one_axle):
        W = self.W1 if one_axle else self.X + V * 0 + self.V * cc.M_START
        path = cc.vehicle_file(self.vehicle, a, [] if one_axle else None)
        _, v = cc.run_signal(path, V, d, -W, W, self.fs)
        return v, W / V      # record, closest approach (first axle, emission) in it

    def place(self, rec, tau):
        """The wide record on the campaign grid, its closest approach at t_ca + tau."""
        v, tca_rec = rec
        k0 = int(math.floor((tca_rec - self.t_ca - tau) * self.fs)) - 8
        if k0 < 0:
            raise RuntimeError("wide drive too short")
        delay = (self.t_ca + tau) - (tca_rec - k0 / self.fs)
        return cc.fft_shift(v[k0:], delay, self.fs, self.N)


def bands(tr):
    mach = tr.V / C_SAND
    out = []
    for m in ORDERS:
        lo = m * tr.ftr * (1 - 1.5 * mach) - 2
        hi = m * tr.ftr * (1 + 1.5 * mach) + 2
        if hi < tr.fs / 2:
            out.append((m, lo, hi))
    return out


def crb(cols, names, sigma2):
    A = np.stack([cols[n] for n in names], axis=1)
    J = A.T @ A / sigma2
    sc = np.sqrt(np.diag(J))
    C = np.linalg.inv(J / np.outer(sc, sc)) / np.outer(sc, sc)
    iv, ia, idd = names.index("lnV"), names.index("lna"), names.index("lnd")
    sv, sa, sd = math.sqrt(C[iv, iv]), math.sqrt(C[ia, ia]), math.sqrt(C[idd, idd])
    sf = math.sqrt(max(C[iv, iv] + C[ia, ia] - 2 * C[iv, ia], 0.0))
    rho = C[iv, idd] / (sv * sd)
    return [sv, sa, sf, sd, rho]


def bounds(tr, sigma2, h, with_s=True):
    """Relative CRBs of sets S, GK, GS, G at FD step h (and H_S*h/H for the scale)."""
    fs, N = tr.fs, tr.N
    f = rfftfreq(N, 1.0 / fs)
    bl = bands(tr)
    V, a, d = tr.V, tr.pitch, tr.d
    nax = len(tr.E1n)
    D0 = [e / V for e in tr.E1n]

    def bandpass(x, lo, hi):
        X = rfft(x)
        X[(f < lo) | (f >= hi)] = 0
        return irfft(X, N)

    # one-axle records: truth and +-h in ln V, ln a, ln d, placed at each axle's delay
    one = {"0": tr.wide(V, a, d, True)}
    for p in ["V", "a", "d"]:
        for sgn in (1, -1):
            kw = {"V": V, "a": a, "d": d}
            kw[p] = kw[p] * math.exp(sgn * h)
            one[p + ("+" if sgn > 0 else "-")] = tr.wide(kw["V"], kw["a"], kw["d"], True)
    u = [tr.place(one["0"], Dn) for Dn in D0]
    du = {p: [(tr.place(one[p + "+"], Dn) - tr.place(one[p + "-"], Dn)) / (2 * h) for Dn in D0]
          for p in ["V", "a", "d"]}
    ud = [cc.fft_deriv(x, fs) for x in u]          # d/dt of each axle's piece

    out = {}
    # full-vehicle record (truth) and, for set S, its derivatives as crb_rate.py takes them
    full0 = tr.place(tr.wide(V, a, d, False), 0.0)
    fullcols = {}
    if with_s:
        for p in ["V", "a", "d"]:
            kp = {"V": V, "a": a, "d": d}
            km = dict(kp)
            kp[p] *= math.exp(h)
            km[p] *= math.exp(-h)
            fullcols["ln" + p] = (tr.place(tr.wide(kp["V"], kp["a"], kp["d"], False), 0.0)
                                  - tr.place(tr.wide(km["V"], km["a"], km["d"], False), 0.0)) / (2 * h)
        hs = H_S * h / H
        rp = cc.run_signal(cc.vehicle_file(tr.vehicle, a, [e * math.exp(hs) for e in tr.spacings]),
                           V, d, -(tr.X + V * cc.M_START), tr.X + V * cc.M_START, fs)[1]
        rm = cc.run_signal(cc.vehicle_file(tr.vehicle, a, [e * math.exp(-hs) for e in tr.spacings]),
                           V, d, -(tr.X + V * cc.M_START), tr.X + V * cc.M_START, fs)[1]
        tca = (tr.X + V * cc.M_START) / V
        fullcols["lnS"] = (tr.place((rp, tca), 0.0) - tr.place((rm, tca), 0.0)) / (2 * hs)
        fullcols["tau"] = -cc.fft_deriv(full0, fs)

    # the check: sum of the one-axle pieces with g = 1 against the full record, band by band
    check = []
    for m, lo, hi in bl:
        sb = bandpass(full0, lo, hi)
        pieces = [bandpass(x, lo, hi) for x in u]
        ssum = np.sum(pieces, axis=0)
        # per-axle complex gains fitted by least squares (real part and quadrature)
        A = np.stack([c for x in pieces for c in (x, np.imag(hilbert(x)))], axis=1)
        coef, *_ = np.linalg.lstsq(A, sb, rcond=None)
        g = coef[0::2] + 1j * coef[1::2]
        res = sb - A @ coef
        check.append({"m": m, "rel_err_sum": float(np.linalg.norm(sb - ssum) / np.linalg.norm(sb)),
                      "rel_err_fit": float(np.linalg.norm(res) / np.linalg.norm(sb)),
                      "g_abs": [float(abs(x)) for x in g],
                      "g_deg": [float(np.degrees(np.angle(x))) for x in g]})
    out["check"] = check
    out["rel_full_vs_campaign"] = float(np.linalg.norm(full0 - tr.s_campaign) / np.linalg.norm(tr.s_campaign))

    # columns of each set, band by band (the per-axle model at g = 1, which the check confirms)
    names_int = ["lnV", "lna", "lnd"]
    delays = ["D%d" % n for n in range(1, nax)]
    perband = []   # (m, energy/sigma2, colsG, gains_axle, colsS, gains_shared)
    for m, lo, hi in bl:
        bp = lambda x: bandpass(x, lo, hi)  # noqa: E731
        ub = [bp(x) for x in u]
        udb = [bp(x) for x in ud]
        cG = {"ln" + p: np.sum([bp(x) for x in du[p]], axis=0) for p in ["V", "a", "d"]}
        cG["tau"] = -np.sum(udb, axis=0)
        for n in range(1, nax):                       # D_n free (n >= 2)
            cG["D%d" % n] = -udb[n]
        # known layout: D_n = E_1n / V moves with V: d/dlnV u(t - D_n) gains + D_n u'(t - D_n)
        cG["lnV_K"] = np.sum([D0[n] * udb[n] for n in range(nax)], axis=0)
        # layout scale free: D_n = s E_1n / V: d/dln s u(t - D_n) = - D_n u'(t - D_n)
        cG["lnS1"] = -cG["lnV_K"]
        ga = []
        for n in range(nax):
            cG["g%d_%dr" % (m, n)] = ub[n]
            cG["g%d_%di" % (m, n)] = np.imag(hilbert(ub[n]))
            ga += ["g%d_%dr" % (m, n), "g%d_%di" % (m, n)]
        # set S rebuilt from the one-axle pieces (shared gain per band): nested in G exactly
        cG["p%dr" % m] = np.sum(ub, axis=0)
        cG["p%di" % m] = np.imag(hilbert(cG["p%dr" % m]))
        sb = bp(full0)
        cS, gs = {}, []
        if with_s:
            cS = {k: bp(fullcols[k]) for k in fullcols}
            cS["gr%d" % m] = sb
            cS["gi%d" % m] = np.imag(hilbert(sb))
            gs = ["gr%d" % m, "gi%d" % m]
        perband.append((m, float(np.sum(sb ** 2) / sigma2), cG, ga, cS, gs))
    out["band_snr"] = {str(pb[0]): pb[1] for pb in perband}

    def assemble(sel):
        colsG, colsS, gains_axle, gains_shared = {}, {}, [], []
        for m, en, cG, ga, cS, gs in perband:
            if m not in sel:
                continue
            for k, v in cG.items():
                colsG[k] = colsG[k] + v if k in colsG else v
            for k, v in cS.items():
                colsS[k] = colsS[k] + v if k in colsS else v
            gains_axle += ga
            gains_shared += gs
        res = {}
        if with_s:
            res["S"] = crb(colsS, names_int + ["tau"] + gains_shared + ["lnS"], sigma2)
        colsK = dict(colsG)
        colsK["lnV"] = colsG["lnV"] + colsG["lnV_K"]   # GK, GS: ln V moves the delays too
        res["GK"] = crb(colsK, names_int + ["tau"] + gains_axle, sigma2)
        res["GS"] = crb(colsK, names_int + ["tau"] + gains_axle + ["lnS1"], sigma2)
        res["G"] = crb(colsG, names_int + ["tau"] + gains_axle + delays, sigma2)
        gains_p = sorted(k for k in colsG if k[0] == "p")
        res["SP"] = crb(colsK, names_int + ["tau"] + gains_p + ["lnS1"], sigma2)
        return res

    # main result: only the bands that carry signal above the noise (E_band/sigma2 >= SNR_MIN);
    # a band far below it is seisig's numerical floor, which the 1/(2h) of the differences
    # turns into spurious information (it fails the step-halving check)
    sel = [pb[0] for pb in perband if pb[1] >= SNR_MIN]
    out["bands_used"] = sel
    out.update(assemble(sel))
    allb = assemble([pb[0] for pb in perband])    # crb_rate.py's choice: every band below Nyquist
    for k, v in allb.items():
        out[k + "_allbands"] = v
    return out


def run_one(args):
    vehicle, k, V, d = args
    tr = Trial4(vehicle, V, d)
    s = tr.campaign_record()
    sigma2, N0, B, ms = cc.noise_sigma2(s, tr.fs)
    row = {"vehicle": vehicle, "trial": k, "V": V, "d": d, "fs": tr.fs, "N": tr.N,
           "sigma2": sigma2, "B": B, "ms": ms}
    row.update(bounds(tr, sigma2, H))
    if k % 10 == 0:
        half = bounds(tr, sigma2, H / 2)
        for st in SETS:
            row[st + "_half"] = half[st]
            row[st + "_allbands_half"] = half[st + "_allbands"]
    return row


def parse_range(s):
    out = []
    for part in s.split(","):
        if "-" in part:
            lo, hi = part.split("-")
            out += list(range(int(lo), int(hi) + 1))
        else:
            out.append(int(part))
    return out


def pb_at_least(ps, k):
    dist = np.zeros(len(ps) + 1)
    dist[0] = 1.0
    for p in ps:
        dist[1:] = dist[1:] * (1 - p) + dist[:-1] * p
        dist[0] *= 1 - p
    return float(dist[k:].sum())


def summary():
    rows = [json.loads(x) for x in open(ROWS)]
    byv = {}
    for r in rows:
        byv.setdefault(r["vehicle"], {})[r["trial"]] = r
    P = lambda s, tol: float(erf(tol / (s * math.sqrt(2))))  # noqa: E731
    # crb_rate.py's published set S (harmonics 1, 2, 4), for the same trials
    pub = {}
    pubcsv = os.path.join(HERE, "crb_rate_trials.csv")
    if os.path.exists(pubcsv):
        with open(pubcsv) as f:
            hdr = next(f).strip().split(",")
            for line in f:
                x = dict(zip(hdr, line.strip().split(",")))
                if x.get("h124_S_sV"):
                    pub[(x["vehicle"], int(x["trial"]))] = float(x["h124_S_sV"])
    with open(CSV, "w") as f:
        hdr = ["vehicle", "trial", "speed_m_s", "offset_m", "fs", "bands_used"]
        for st in SETS:
            hdr += ["%s_sV" % st, "%s_sa" % st, "%s_sftr" % st, "%s_sd" % st, "%s_rhoVd" % st]
        hdr += ["S_allbands_sV", "G_allbands_sV", "G_sV_half", "S_sV_half", "max_rel_err_sum_used_bands"]
        f.write(",".join(hdr) + "\n")
        for v in sorted(byv):
            for k in sorted(byv[v]):
                r = byv[v][k]
                vals = [v, str(k), repr(r["V"]), repr(r["d"]), repr(r["fs"]),
                        "+".join(str(m) for m in r["bands_used"])]
                for st in SETS:
                    vals += ["%.6e" % x for x in r[st]] if st in r else [""] * 5
                vals += ["%.6e" % r["S_allbands"][0], "%.6e" % r["G_allbands"][0]]
                vals += ["%.6e" % r["G_half"][0] if "G_half" in r else "",
                         "%.6e" % r["S_half"][0] if "S_half" in r else ""]
                vals.append("%.3e" % max(c["rel_err_sum"] for c in r["check"] if c["m"] in r["bands_used"]))
                f.write(",".join(vals) + "\n")
    for v in sorted(byv):
        for label, sel in [("all", lambda k: True), ("even", lambda k: k % 2 == 0), ("odd", lambda k: k % 2 == 1)]:
            ks = [k for k in sorted(byv[v]) if sel(k)]
            if not ks:
                continue
            need = math.ceil(0.95 * len(ks))
            print("%s, %s trials (%d): E[count V within 2%%] / Pr(count >= %d) / median sigma_V/V / max / "
                  "E[count d within 10%%] / median sigma_d/d" % (v, label, len(ks), need))
            keys = SETS + ["S_allbands", "G_allbands"]
            for st in keys:
                if not all(st in byv[v][k] for k in ks):
                    continue
                sv = [byv[v][k][st][0] for k in ks]
                sd = [byv[v][k][st][3] for k in ks]
                pv = [P(s, 0.02) for s in sv]
                pd = [P(s, 0.10) for s in sd]
                extra = ""
                if label == "even" and len(ks) == 50:   # each even trial standing for two
                    extra = "  [x2: E %.1f, Pr(>= 95 of 100) %.3f]" % (2 * sum(pv), pb_at_least(pv + pv, 95))
                print("   %-10s %6.1f  %.3f  %.3f%%  %.3f%%  %6.1f  %.2f%%%s" % (
                    st, sum(pv), pb_at_least(pv, need), 100 * np.median(sv), 100 * max(sv), sum(pd),
                    100 * np.median(sd), extra))
            kp = [k for k in ks if (v, k) in pub]
            if kp:
                pv = [P(pub[(v, k)], 0.02) for k in kp]
                print("   %-10s %6.1f  %.3f  %.3f%%  (crb_rate_trials.csv h124_S, %d trials)" % (
                    "S_pub", sum(pv), pb_at_least(pv, math.ceil(0.95 * len(kp))),
                    100 * np.median([pub[(v, k)] for k in kp]), len(kp)))
                mine = [byv[v][k]["S_allbands"][0] / pub[(v, k)] - 1 for k in kp]
                print("   my S_allbands / published S - 1: max |.| %.1e" % max(abs(x) for x in mine))
            kq = [k for k in ks if "SP" in byv[v][k]]
            if kq:
                r1 = [byv[v][k]["G"][0] / byv[v][k]["SP"][0] for k in kq]
                r2 = [byv[v][k]["S"][0] / byv[v][k]["SP"][0] for k in kq]
                print("   sigma_V(G)/sigma_V(SP) (nested, must be >= 1): median %.4f, range %.4f-%.4f; "
                      "sigma_V(S)/sigma_V(SP): median %.4f, range %.4f-%.4f (%d trials)"
                      % (np.median(r1), min(r1), max(r1), np.median(r2), min(r2), max(r2), len(kq)))
            ratio = [byv[v][k]["G"][0] / byv[v][k]["S"][0] for k in ks]
            print("   sigma_V(G)/sigma_V(S): median %.3f, range %.3f-%.3f; G-S correlation rho_Vd median %.3f / %.3f"
                  % (np.median(ratio), min(ratio), max(ratio), np.median([byv[v][k]["G"][4] for k in ks]),
                     np.median([byv[v][k]["S"][4] for k in ks])))
        fd = {}
        for k in byv[v]:
            r = byv[v][k]
            for st in SETS + ["S_allbands", "G_allbands"]:
                if st + "_half" in r:
                    fd.setdefault(st, []).extend(abs(r[st + "_half"][i] / r[st][i] - 1) for i in (0, 3))
        for st in fd:
            print("  FD halving %-10s (sigma_V, sigma_d; %d values): max rel change %.2e, median %.2e"
                  % (st, len(fd[st]), max(fd[st]), np.median(fd[st])))
        used = [(c, byv[v][k]["band_snr"][str(c["m"])]) for k in byv[v] for c in byv[v][k]["check"]
                if c["m"] in byv[v][k]["bands_used"]]
        es = [c["rel_err_sum"] for c, _ in used]
        eo = [c["rel_err_sum"] ** 2 * e for c, e in used]
        ga = [x for c, _ in used for x in c["g_abs"]]
        gd = [x for c, _ in used for x in c["g_deg"]]
        nb = {}
        for k in byv[v]:
            key = "+".join(str(m) for m in byv[v][k]["bands_used"])
            nb[key] = nb.get(key, 0) + 1
        print("  bands used: %s" % nb)
        print("  sum check (g = 1), used bands: rel err median %.2e max %.2e; misfit energy / sigma^2 max %.2e; "
              "fitted |g| %.5f-%.5f, phase %.3f..%.3f deg" % (np.median(es), max(es), max(eo), min(ga), max(ga),
                                                             min(gd), max(gd)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("vehicle", nargs="?")
    ap.add_argument("--trials", default="0-99")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--summary", action="store_true")
    a = ap.parse_args()
    if a.summary:
        summary()
        return
    done = set()
    if os.path.exists(ROWS):
        for x in open(ROWS):
            r = json.loads(x)
            done.add((r["vehicle"], r["trial"]))
    want = set(parse_range(a.trials))
    jobs = [(a.vehicle, k, V, d) for k, V, d in read_trials() if k in want and (a.vehicle, k) not in done]
    with Pool(a.workers) as pool, open(ROWS, "a") as out:
        for row in pool.imap_unordered(run_one, jobs):
            out.write(json.dumps(row) + "\n")
            out.flush()
            print(row["vehicle"], row["trial"], "S %.3f%% G %.3f%%" % (100 * row["S"][0], 100 * row["G"][0]),
                  "sum-check %.1e" % max(c["rel_err_sum"] for c in row["check"]), flush=True)


if __name__ == "__main__":
    main()
