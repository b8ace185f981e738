#!/usr/bin/env python3
"""The set-G Cramer-Rao bound from the model's formula, not from seisig's records.

Background: docs/identify-crb.md, "Correction, 2026-12-24 (eighth session)". crb_gain.py takes
each axle's band signal and its derivatives in ln V, ln a, ln d from `seisig signal` records at
4x the campaign's rate, by central differences. On a far pass on sand (kappa d = gamma omega d/c_R
above about 20) V and d are correlated at rho = 0.9998 and what separates them lies at about 1e-4
of the derivative's norm, the level of the generator's own interpolation (the one-axle record
matches the moving-source formula to 2.2e-4 rms): there the differences count the generator's
error as information. Fuchs campaign trial 14 (14.2 m/s, 45 m, kappa d 59): sigma_V/V 0.83% from
the 4x records, 0.85% with the ladder 10 times finer, 1.76% from 8x records, 2.22% here.

Here the band signal of each axle is the formula itself (PHYSICS.md's moving source, Eq 11's
amplitude rho^-1/2 beta^-5/2 and the loss e^(-gamma omega rho/(beta c_R)), c_R sand's exact
Rayleigh speed, gamma = 0.05), as a complex baseband sampled at 4x its sweep's width; per band m
(f = m V/a, the bands crb_gain.py keeps: energy/sigma^2 >= SNR_MIN, from the seisig campaign
record at 4x the rate, as there) and per axle a free complex gain; (tau0, f0, V, d) shared, the
delays D_2.. free: crb_gain.py's set G. Where kappa d < 10 the two agree within 1% (the truck's
100 trials, bands 1, 2 and 4); see the doc for the comparison.

    nice python3 tools/identify_crb/crb_analytic.py fuchs tools/identify_crb/crb_analytic_rows.jsonl
    nice python3 tools/identify_crb/crb_analytic.py truck6x6 tools/identify_crb/crb_analytic_rows.jsonl

(needs target/release/seisig or $SEISIG for the band SNRs, numpy, scipy; a few seconds a trial).
"""

import sys, math, json, os
import numpy as np
from multiprocessing import Pool
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import crb_gain as cg, crbcore as cc
from scipy.fft import rfft, irfft, rfftfreq
c = cg.C_SAND; gamma = 0.05
def z1(t, tau0, f0, V, d, m):
    w = 2*math.pi*m*f0
    s = t - tau0; M = V/c
    A = 1-M*M; B = -2*s; C = s*s-(d/c)**2
    q = (-B - np.sqrt(B*B-4*A*C))/(2*A)
    x = V*q; rho = np.sqrt(x*x+d*d); beta = 1+V*x/(c*rho)
    lnA = -gamma*w*rho/(beta*c) - 0.5*np.log(rho) - 2.5*np.log(beta) + gamma*w*d/c + 0.5*math.log(d)
    return np.exp(lnA + 1j*w*q)
def analytic_G(V, d, a, E, snr):   # snr: {m: band energy / sigma^2}
    f0 = V/a
    names = ['tau0','f0','V','d'] + ['D%d'%n for n in range(1,len(E))]
    th0 = np.array([0.0, f0, V, d] + [e/V for e in E[1:]])
    hs = [1e-6, 1e-6*f0, 1e-6*V, 1e-6*d] + [1e-6]*(len(E)-1)
    J = None
    for m, e in snr.items():
        span = 8*math.sqrt(d/(max(gamma*2*math.pi*m*f0/c, 1e-3)))/V + 6 + E[-1]/V
        fb = 4*(2*m*f0*V/c + 20)
        t = np.arange(-span, span + E[-1]/V, 1/fb) + d/c
        def pieces(th):
            return [z1(t - (0 if n == 0 else th[3+n]), th[0], th[1], th[2], th[3], m) for n in range(len(E))]
        zs = pieces(th0)
        esnr = 0.5*e
        scale2 = esnr/(0.5*np.sum(np.abs(sum(zs))**2)/fb)
        cols = []
        for i, h in enumerate(hs):
            up = th0.copy(); up[i] += h; dn = th0.copy(); dn[i] -= h
            cols.append((sum(pieces(up)) - sum(pieces(dn)))/(2*h))
        ng = 0
        gcols = []
        for zn in zs:
            gcols += [zn, 1j*zn]
        A = np.stack(cols + gcols, 1)
        Jm = scale2*np.real(A.conj().T @ A)/fb
        # embed: shared block first len(hs), then this band's gains
        k = len(hs); g = len(gcols)
        if J is None:
            J = Jm
        else:
            n0 = J.shape[0]
            Jn = np.zeros((n0+g, n0+g))
            Jn[:n0,:n0] = J
            Jn[:k,:k] += Jm[:k,:k]
            Jn[:k,n0:] = Jm[:k,k:]; Jn[n0:,:k] = Jm[k:,:k]; Jn[n0:,n0:] = Jm[k:,k:]
            J = Jn
    sc = np.sqrt(np.diag(J))
    C = np.linalg.inv(J/np.outer(sc,sc))/np.outer(sc,sc)
    return math.sqrt(C[2,2])/V, math.sqrt(C[3,3])/d
def band_snr(vehicle, V, d):
    tr = cg.Trial4(vehicle, V, d)
    s = tr.campaign_record()
    sigma2, N0, B, ms = cc.noise_sigma2(s, tr.fs)
    f = rfftfreq(tr.N, 1/tr.fs)
    out = {}
    for m, lo, hi in cg.bands(tr):
        X = rfft(s); X[(f<lo)|(f>=hi)] = 0
        out[m] = float(np.sum(irfft(X, tr.N)**2)/sigma2)
    return out
def one(args):
    vehicle, k, V, d = args
    tr = cg.Trial4(vehicle, V, d)
    snr = band_snr(vehicle, V, d)
    used = {m: e for m, e in snr.items() if e >= cg.SNR_MIN}
    sv, sd = analytic_G(V, d, tr.pitch, tr.E1n, used)
    return {'vehicle': vehicle, 'trial': k, 'V': V, 'd': d, 'band_snr': snr, 'aG_sV': sv, 'aG_sd': sd}
if __name__ == '__main__':
    vehicle = sys.argv[1]; out = sys.argv[2]
    done = set()
    if os.path.exists(out):
        done = {json.loads(x)['trial'] for x in open(out) if json.loads(x)['vehicle'] == vehicle}
    jobs = [(vehicle, k, V, d) for k, V, d in cg.read_trials() if k not in done]
    with Pool(int(sys.argv[3]) if len(sys.argv) > 3 else 1) as p, open(out, 'a') as f:
        for r in p.imap_unordered(one, jobs):
            f.write(json.dumps(r)+'\n'); f.flush()
            print(r['trial'], '%.3f%%' % (100*r['aG_sV']), flush=True)
