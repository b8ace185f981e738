#!/usr/bin/env python3
"""Cramer-Rao lower bounds for `seisig identify` on issue 15's campaign (V, a, f_tr = V/a, d).

Run from the repository root after `cargo build --release` (the binary: target/release/seisig, or
$SEISIG); trials.csv (the campaign's 100 speeds and offsets, ChaCha8 seeds 15000+k) is beside this file:

    nice -n 10 python3 tools/identify_crb/identify_crb.py                # all 4 vehicles x 100 trials
    nice -n 10 python3 tools/identify_crb/identify_crb.py --vehicles leopard1 light_tracked --trials 0-99
    nice -n 10 python3 tools/identify_crb/identify_crb.py --summary      # tables only, from crb_rows.jsonl
    nice -n 10 python3 tools/identify_crb/identify_crb.py --mc leopard1:5 --seeds 50   # Monte-Carlo check
    nice -n 10 python3 tools/identify_crb/identify_crb.py --noise-check  # what seisig's --noise variance is

Time, measured on the 2 shared cores at load average 11-12 (other jobs): leopard1 and light tracked
~10 min each for 100 trials with 2 workers; heavy tracked with --wheel ~35 min and the 6x6 truck
~35 min, with 1 worker each. Every 10th trial is done twice, with halved finite-difference steps.
Results are appended to crb_rows.jsonl (one line per vehicle and trial; a rerun skips the trials
done; delete the file to start over) and written to crb_trials.csv: set B unsuffixed, then sets A,
C, D, E. --summary prints the tables of REPORT.md, including sets S and F.

Model: s(t; theta) = the noise-free record of `seisig signal --vehicle VEH --ground sand
--rayleigh exact --offset d`, on the campaign's time grid (drive -X..X, X = max(3d, 40 m),
FS = ceil(max(6V/a, 250)/50)*50 Hz), computed from a wider symmetric drive -W..W (W = X + 4 s * V,
so the campaign window sees no fade) shifted (band-limited FFT shift) so that the first axle's
closest approach is at the campaign's t = X/V + tau. Noise: white, one-sided PSD
N0 = ms/(10 B), sample variance sigma^2 = N0 FS/2 (seisig's --noise convention, commands.md).
Fisher J = D^T D / sigma^2, D the derivative columns (central differences of seisig records).
Parameter sets (the interest parameters ln V, ln a, ln d always first):
  A: + tau0, ln gain                          (the brief's: phase of the links known)
  B: + tau0, ln gain, link phase phi          (BASELINE: layout and ground known)
  C: B + ln loss factor                       (ground loss unknown)
  D: B + ln E_k for every axle spacing        (layout unknown, number of axles known)
  E: B + ln loss + every ln E_k
  S: B + ln(layout scale), i.e. every spacing scaled together (the shape known)
  F: E + the quarter car's four wheel parameters (ln), with --wheel (the suspension unknown too)
Each row also stores the Gram matrix D^T D of all columns (with --wheel runs), so other subsets can
be bounded later without seisig.
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import crbcore as cc  # noqa: E402

ROWS = os.path.join(HERE, "crb_rows.jsonl")
CSV = os.path.join(HERE, "crb_trials.csv")
VEH_ORDER = ["leopard1", "light_tracked", "heavy_tracked", "truck6x6"]
TOL = {"V": 0.02, "a": 0.02, "f": 0.005, "d": 0.10}
OBSERVED = {  # docs/identify.md "Accuracy", after (axle sum): V 2%, a 2%, d 10%, f_tr 0.5%
    "light_tracked": {"V": 45, "a": 46, "d": 71, "f": 90},
    "heavy_tracked": {"V": 48, "a": 44, "d": 69, "f": 80},
    "truck6x6": {"V": 2, "a": 2, "d": 3, "f": 15},
    "leopard1": {"V": 37, "a": 37, "d": 55, "f": 81},
}


def param_sets(D):
    base = ["lnV", "lna", "lnd"]
    E = sorted([k for k in D if k.startswith("lnE")], key=lambda k: int(k[3:]))
    W = [k for k in D if k.startswith("lnW_")]
    sets = {
        "A": base + ["tau", "lng"],
        "B": base + ["tau", "lng", "phi"],
        "C": base + ["tau", "lng", "phi", "lnloss"],
        "D": base + ["tau", "lng", "phi"] + E,
        "E": base + ["tau", "lng", "phi", "lnloss"] + E,
    }
    if E:
        sets["S"] = base + ["tau", "lng", "phi", "lnS"]   # layout shape known, its scale free
    if W:
        sets["F"] = sets["E"] + W
    return sets


def prob(tol, sig):
    return math.erf(tol / (sig * math.sqrt(2.0))) if sig > 0 else 1.0


def crbs(D, sigma2):
    out = {}
    E = [k for k in D if k.startswith("lnE")]
    if E and "lnS" not in D:
        D = dict(D)
        D["lnS"] = sum(D[k] for k in E)      # every spacing scaled together: d/dln(scale)
    for key, names in param_sets(D).items():
        J = cc.fisher(D, names, sigma2)
        sv, sa, sf, sd, C = cc.crb_rel(J, names)
        out[key] = {"sV": sv, "sa": sa, "sf": sf, "sd": sd,
                    "PV": prob(TOL["V"], sv), "Pa": prob(TOL["a"], sa),
                    "Pf": prob(TOL["f"], sf), "Pd": prob(TOL["d"], sd),
                    "rho_Vd": C[0, 2] / math.sqrt(C[0, 0] * C[2, 2])}
    return out


def do_trial(task):
    veh, trial, V, d, wheel = task
    t0 = time.time()
    tr = cc.Trial(veh, V, d)
    s = tr.campaign_record()
    sigma2, N0, B, ms = cc.noise_sigma2(s, tr.fs)
    s0, D = cc.derivatives(tr, with_wheel=wheel)
    fit_err = float(np.linalg.norm(s0 - s) / np.linalg.norm(s))   # wide-drive model vs campaign record
    row = {"vehicle": veh, "trial": trial, "V": V, "d": d, "a": tr.pitch, "ftr": tr.ftr, "fs": tr.fs,
           "N": tr.N, "B_hz": B, "ms": ms, "N0": N0, "sigma2": sigma2, "snr_int_db": 10 * math.log10(2 * ms * tr.N / tr.fs / N0),
           "model_vs_record": fit_err, "crb": crbs(D, sigma2)}
    if wheel:
        names = list(D.keys())
        A = np.stack([D[n] for n in names], axis=1)
        row["gram_names"] = names
        row["gram"] = (A.T @ A).tolist()
    if trial % 10 == 0:   # FD check: every step halved
        _, D2 = cc.derivatives(tr, h=2e-6, h_phi=5e-4, h_loss=5e-4, h_E=2e-5, with_wheel=wheel)
        c2 = crbs(D2, sigma2)
        worst = 0.0
        for k in row["crb"]:
            for q in ("sV", "sa", "sf", "sd"):
                worst = max(worst, abs(c2[k][q] / row["crb"][k][q] - 1))
        row["halving_maxrel"] = worst
    row["seconds"] = time.time() - t0
    return row


def load_trials():
    rows = []
    with open(os.path.join(HERE, "trials.csv")) as f:
        next(f)
        for line in f:
            p = line.strip().split(",")
            if p and p[0]:
                rows.append((int(p[0]), float(p[3]), float(p[4])))
    return rows


def load_rows():
    out = {}
    if os.path.exists(ROWS):
        for line in open(ROWS):
            if line.strip():
                r = json.loads(line)
                out[(r["vehicle"], r["trial"])] = r
    return out


def write_csv(rows):
    keys = ["sV", "sa", "sf", "sd", "PV", "Pa", "Pf", "Pd"]
    with open(CSV, "w") as f:
        hdr = ["vehicle", "trial", "speed_m_s", "offset_m", "f_tr_hz", "pitch_m", "sample_rate_hz",
               "samples", "b99_hz", "noise_psd_one_sided", "noise_variance", "snr_integrated_db",
               "crb_V_rel", "crb_a_rel", "crb_ftr_rel", "crb_d_rel", "p_V", "p_a", "p_ftr", "p_d"]
        for s in "ACDE":
            hdr += ["%s_%s" % (n, s) for n in ["crb_V_rel", "crb_a_rel", "crb_ftr_rel", "crb_d_rel", "p_V", "p_a", "p_ftr", "p_d"]]
        hdr += ["halving_maxrel"]
        f.write(",".join(hdr) + "\n")
        for veh in VEH_ORDER:
            for (v, t), r in sorted(rows.items()):
                if v != veh:
                    continue
                vals = [veh, t, repr(r["V"]), repr(r["d"]), "%.6f" % r["ftr"], r["a"], r["fs"], r["N"], r["B_hz"],
                        "%.6e" % r["N0"], "%.6e" % r["sigma2"], "%.2f" % r["snr_int_db"]]
                for s in "BACDE":
                    vals += ["%.6e" % r["crb"][s][k] for k in keys[:4]] + ["%.6f" % r["crb"][s][k] for k in keys[4:]]
                vals += ["%.2e" % r["halving_maxrel"] if "halving_maxrel" in r else ""]
                f.write(",".join(str(x) for x in vals) + "\n")


def prob_at_least(ps, k):
    """P(at least k successes) for independent trials with probabilities ps (Poisson binomial)."""
    dist = np.zeros(len(ps) + 1)
    dist[0] = 1.0
    for p in ps:
        dist[1:] = dist[1:] * (1 - p) + dist[:-1] * p
        dist[0] *= (1 - p)
    return float(dist[k:].sum())


def add_scale_set(r):
    """Set S (layout shape known, scale free) from a row's stored Gram matrix."""
    if "S" in r["crb"] or "gram" not in r:
        return
    names = r["gram_names"]
    G = np.array(r["gram"])
    E = [i for i, n in enumerate(names) if n.startswith("lnE")]
    keep = [names.index(n) for n in ["lnV", "lna", "lnd", "tau", "lng", "phi"]]
    T = np.zeros((len(names), len(keep) + 1))
    for j, i in enumerate(keep):
        T[i, j] = 1.0
    T[E, -1] = 1.0
    J = T.T @ G @ T / r["sigma2"]
    sv, sa, sf, sd, C = cc.crb_rel(J, ["lnV", "lna", "lnd", "tau", "lng", "phi", "lnS"])
    r["crb"]["S"] = {"sV": sv, "sa": sa, "sf": sf, "sd": sd, "PV": prob(TOL["V"], sv), "Pa": prob(TOL["a"], sa),
                     "Pf": prob(TOL["f"], sf), "Pd": prob(TOL["d"], sd), "rho_Vd": C[0, 2] / math.sqrt(C[0, 0] * C[2, 2])}


def summary(rows):
    out = []
    for r in rows.values():
        add_scale_set(r)
    P = lambda r, s, q: r["crb"][s]["P" + q]
    for s, label in [("B", "baseline B (layout, ground known; nuisances tau0, gain, link phase)"),
                     ("A", "set A (the brief's: link phase known too)"),
                     ("C", "set C (B + ground loss factor)"),
                     ("S", "set S (B + the layout's scale: its shape known, as the identifier's even-layout fit with free scale; only trials with a stored Gram matrix or run after it was added)"),
                     ("D", "set D (B + every axle spacing: layout unknown)"),
                     ("E", "set E (B + loss factor + every axle spacing)"),
                     ("F", "set F (E + the four wheel parameters: suspension unknown; only the trials run with --wheel)")]:
        if not any(s in r["crb"] for r in rows.values()):
            continue
        out.append("\n### %s\n" % label)
        out.append("Each criterion's cell: expected count Σ P_i / trials with P_i ≥ 0.95 / Pr(count ≥ 95 % of the trials) / observed (identify.md, of 100).\n")
        out.append("| vehicle | trials | V ±2% | a ±2% | f_tr ±0.5% | d ±10% | median σ_V/V | median σ_a/a | median σ_f/f | median σ_d/d | max σ_V/V | max σ_d/d |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for veh in VEH_ORDER:
            rr = [r for (v, t), r in sorted(rows.items()) if v == veh and s in r["crb"]]
            if not rr:
                continue
            cells = []
            for q in "Vafd":
                e = sum(P(r, s, q) for r in rr)
                c = sum(P(r, s, q) >= 0.95 for r in rr)
                pk = prob_at_least([P(r, s, q) for r in rr], math.ceil(0.95 * len(rr)))
                cells.append("%.1f / %d / %.2f / %s" % (e, c, pk, OBSERVED[veh][q]))
            med = [np.median([r["crb"][s][k] for r in rr]) for k in ("sV", "sa", "sf", "sd")]
            mx = [max(r["crb"][s][k] for r in rr) for k in ("sV", "sd")]
            out.append("| %s | %d | %s | %s | %s | %s | %.2g%% | %.2g%% | %.2g%% | %.2g%% | %.2g%% | %.2g%% |" % (
                veh, len(rr), *cells, *(100 * m for m in med), *(100 * m for m in mx)))
    # breakdown by speed and offset for baseline and the hardest set
    for s in ["B", "D", "E", "F"]:
        if not any(s in r["crb"] for r in rows.values()):
            continue
        out.append("\n### breakdown, set %s: E[count] of trials meeting V / a / f_tr / d (n trials in the bin); median σ_V/V, σ_d/d\n" % s)
        out.append("| vehicle | bin | n | V | a | f_tr | d | median σ_V/V | median σ_d/d | max σ_V/V | max σ_d/d |")
        out.append("|---|---|---|---|---|---|---|---|---|---|---|")
        for veh in VEH_ORDER:
            rr = [r for (v, t), r in sorted(rows.items()) if v == veh and s in r["crb"]]
            if not rr:
                continue
            bins = [("V < 8", lambda r: r["V"] < 8), ("V ≥ 8", lambda r: r["V"] >= 8),
                    ("d < 15", lambda r: r["d"] < 15), ("15 ≤ d < 30", lambda r: 15 <= r["d"] < 30),
                    ("d ≥ 30", lambda r: r["d"] >= 30)]
            for name, fn in bins:
                b = [r for r in rr if fn(r)]
                if not b:
                    continue
                e = ["%.1f" % sum(P(r, s, q) for r in b) for q in "Vafd"]
                out.append("| %s | %s | %d | %s | %.2g%% | %.2g%% | %.2g%% | %.2g%% |" % (
                    veh, name, len(b), " | ".join(e),
                    100 * np.median([r["crb"][s]["sV"] for r in b]), 100 * np.median([r["crb"][s]["sd"] for r in b]),
                    100 * max(r["crb"][s]["sV"] for r in b), 100 * max(r["crb"][s]["sd"] for r in b)))
    # FD check
    hv = [(r["vehicle"], r["trial"], r["halving_maxrel"]) for r in rows.values() if "halving_maxrel" in r]
    if hv:
        out.append("\nFD check (every step halved): %d trials, largest relative change of any CRB (any set) %.2e (%s trial %d)"
                   % (len(hv), max(h[2] for h in hv), *max(hv, key=lambda h: h[2])[:2]))
    mv = max(r["model_vs_record"] for r in rows.values())
    out.append("Model (wide drive, cut) against the campaign record: largest relative L2 difference %.2e" % mv)
    sn = [r["snr_int_db"] for r in rows.values()]
    out.append("Integrated SNR 2E/N0 over the record: %.1f-%.1f dB (median %.1f)" % (min(sn), max(sn), np.median(sn)))
    return "\n".join(out)


def monte_carlo(veh, trial, nseeds, iters=8, pset="B"):
    trials = {t: (V, d) for t, V, d in load_trials()}
    V, d = trials[trial]
    tr = cc.Trial(veh, V, d)
    s = tr.campaign_record()
    sigma2, N0, B, ms = cc.noise_sigma2(s, tr.fs)
    s0, D = cc.derivatives(tr, with_loss=False, with_layout=(pset == "D"))
    names = param_sets(D)[pset]
    A = np.stack([D[n] for n in names], axis=1)
    J = A.T @ A / sigma2
    sv, sa, sf, sd, C = cc.crb_rel(J, names)
    sc = np.linalg.norm(A, axis=0)
    Q, R = np.linalg.qr(A / sc)                  # fixed-Jacobian Gauss-Newton step, equilibrated
    crb_sd = np.sqrt(np.diag(C))
    theta0 = np.zeros(len(names))                # offsets from the truth in (lnV, lna, lnd, tau, lng, phi, ...)

    def model(th):
        sp = None
        if pset == "D":
            sp = [e * math.exp(x) for e, x in zip(tr.spacings, th[6:])]
        return tr.model(V=V * math.exp(th[0]), a=tr.pitch * math.exp(th[1]), d=d * math.exp(th[2]),
                        tau=th[3], g=math.exp(th[4]), phi=th[5], spacings=sp)

    rng = np.random.default_rng(1000 + trial)
    est = []
    t0 = time.time()
    for k in range(nseeds):
        x = s0 + rng.normal(0.0, math.sqrt(sigma2), size=len(s0))
        # start away from the truth: a draw from N(0, CRB covariance) (tau and phi are nearly
        # degenerate, a shift along one alone is far outside the linear regime)
        th = theta0 + rng.multivariate_normal(np.zeros(len(names)), C)
        for it in range(iters):
            r = x - model(th)
            step = np.linalg.solve(R, Q.T @ r) / sc
            th = th + step
            if np.max(np.abs(step) / crb_sd) < 1e-3:
                break
        est.append(th.copy())
    est = np.array(est)
    f_est = est[:, 0] - est[:, 1]
    res = {"vehicle": veh, "trial": trial, "set": pset, "V": V, "d": d, "seeds": nseeds, "seconds": time.time() - t0,
           "crb": {"sV": sv, "sa": sa, "sf": sf, "sd": sd},
           "mc_std": {"sV": float(np.std(est[:, 0], ddof=1)), "sa": float(np.std(est[:, 1], ddof=1)),
                      "sf": float(np.std(f_est, ddof=1)), "sd": float(np.std(est[:, 2], ddof=1))},
           "mc_mean": {"V": float(np.mean(est[:, 0])), "a": float(np.mean(est[:, 1])),
                       "f": float(np.mean(f_est)), "d": float(np.mean(est[:, 2]))}}
    return res


def noise_check():
    """Is seisig's --noise N0 a one-sided PSD with sample variance N0 fs/2?"""
    out = []
    for fs, N0 in [(250.0, 1e-12), (1000.0, 1e-12)]:
        args = dict(vehicle_path=cc.VEHICLES["leopard1"], speed=3.9, offset=20.0, x_from=-60.0, x_to=60.0, fs=fs)
        _, clean = cc.run_signal(**args)
        path = os.path.join(cc.TMP, "noisy.csv")
        import subprocess
        subprocess.run([cc.SEISIG, "signal", "--vehicle", cc.VEHICLES["leopard1"], "--ground", "sand", "--speed", "3.9",
                        "--offset", "20", "--from", "-60", "--to", "60", "--sample-rate", repr(fs), "--noise", repr(N0),
                        "--seed", "3", "--csv", path], check=True, capture_output=True)
        noisy = np.loadtxt(path, delimiter=",", skiprows=1)[:, 1]
        n = noisy - clean
        from scipy import signal as sps
        f, p = sps.welch(n, fs=fs, nperseg=int(fs))
        out.append("fs %g N0 %g: samples %d, var/(N0 fs/2) = %.4f, mean %.2e, median Welch PSD/N0 (one-sided) = %.4f"
                   % (fs, N0, len(n), np.var(n) / (N0 * fs / 2), np.mean(n), np.median(p[1:-1]) / N0))
    return "\n".join(out)


def parse_range(s):
    out = []
    for part in s.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vehicles", nargs="+", default=VEH_ORDER)
    ap.add_argument("--trials", default="0-99")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--summary", action="store_true")
    ap.add_argument("--mc", nargs="*")
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--noise-check", action="store_true")
    ap.add_argument("--wheel", action="store_true", help="also the wheel parameters (set F) and the Gram matrix")
    ap.add_argument("--set", default="B", help="parameter set of the Monte-Carlo (B or D)")
    args = ap.parse_args()
    if args.noise_check:
        print(noise_check())
        return
    if args.mc:
        for spec in args.mc:
            veh, t = spec.split(":")
            res = monte_carlo(veh, int(t), args.seeds, pset=args.set)
            print(json.dumps(res))
            with open(os.path.join(HERE, "crb_mc.jsonl"), "a") as f:
                f.write(json.dumps(res) + "\n")
        return
    rows = load_rows()
    if not args.summary:
        want = set(parse_range(args.trials))
        tasks = [(veh, t, V, d, args.wheel) for veh in args.vehicles for (t, V, d) in load_trials()
                 if t in want and ((veh, t) not in rows or (args.wheel and "F" not in rows[(veh, t)]["crb"]))]
        print("%d trials to do" % len(tasks), flush=True)
        import multiprocessing as mp
        with mp.Pool(args.jobs) as pool, open(ROWS, "a") as f:
            for r in pool.imap_unordered(do_trial, tasks):
                f.write(json.dumps(r) + "\n")
                f.flush()
                rows[(r["vehicle"], r["trial"])] = r
                print("%s %3d V %.2f d %.1f: sV %.2e sd %.2e (E: %.2e %.2e) %.1fs" % (
                    r["vehicle"], r["trial"], r["V"], r["d"], r["crb"]["B"]["sV"], r["crb"]["B"]["sd"],
                    r["crb"]["E"]["sV"], r["crb"]["E"]["sd"], r["seconds"]), flush=True)
    write_csv(rows)
    print(summary(rows))


if __name__ == "__main__":
    main()
