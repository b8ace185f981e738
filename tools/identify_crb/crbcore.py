"""Core of identify_crb.py: the seisig signal model s(t; theta) on a fixed time grid."""
import math
import os
import re
import subprocess
import tempfile

import numpy as np
from scipy import signal as sps
from scipy.fft import next_fast_len, rfft, irfft, rfftfreq

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
# The release binary of this checkout (cargo build --release), or $SEISIG.
SEISIG = os.environ.get("SEISIG", os.path.join(REPO, "target", "release", "seisig"))
TMP = tempfile.mkdtemp(prefix="crb_")

VEHICLES = {
    "light_tracked": os.path.join(REPO, "tests", "data", "vehicles", "light_tracked.toml"),
    "heavy_tracked": os.path.join(REPO, "tests", "data", "vehicles", "heavy_tracked.toml"),
    "truck6x6": os.path.join(REPO, "tests", "data", "vehicles", "truck6x6.toml"),
    "leopard1": os.path.join(REPO, "vehicles", "leopard1.toml"),
}

M_START = 4.0   # s of drive before the campaign's start (fade 1 s + far arrivals)
M_END = 4.0     # s of drive after the campaign's end


def read_vehicle(name):
    txt = open(VEHICLES[name]).read()
    pitch = float(re.search(r"^pitch_m\s*=\s*([0-9.eE+-]+)", txt, re.M).group(1))
    sp = re.search(r"^axle_spacings_m\s*=\s*\[([^\]]*)\]", txt, re.M).group(1)
    spacings = [float(s) for s in sp.split(",") if s.strip()]
    return txt, pitch, spacings


_toml_cache = {}


WHEEL_KEYS = ["mass_kg", "suspension_stiffness_n_m", "tyre_stiffness_n_m", "suspension_damping_n_s_m"]


def wheel_values(name):
    txt = open(VEHICLES[name]).read()
    w = txt[txt.index("[wheel]"):]
    w = w[:w.index("[profile]")] if "[profile]" in w else w
    return {k: float(re.search(r"^%s\s*=\s*([0-9.eE+-]+)" % k, w, re.M).group(1)) for k in WHEEL_KEYS}


def vehicle_file(name, pitch, spacings=None, wheel=None):
    """A copy of the vehicle's TOML with pitch_m (and axle_spacings_m, [wheel] keys) replaced (exact repr)."""
    key = (name, repr(pitch), repr(spacings), repr(sorted(wheel.items())) if wheel else None)
    if key in _toml_cache:
        return _toml_cache[key]
    txt, p0, sp0 = read_vehicle(name)
    if pitch == p0 and (spacings is None or list(spacings) == sp0) and not wheel:
        path = VEHICLES[name]
    else:
        new = re.sub(r"^pitch_m\s*=.*$", "pitch_m = %r" % pitch, txt, flags=re.M)
        if spacings is not None:
            new = re.sub(r"^axle_spacings_m\s*=.*$", "axle_spacings_m = [%s]"
                         % ", ".join(repr(float(e)) for e in spacings), new, flags=re.M)
        if wheel:
            i = new.index("[wheel]")
            head, tail = new[:i], new[i:]
            for k, v in wheel.items():
                tail = re.sub(r"^%s\s*=.*$" % k, "%s = %r" % (k, float(v)), tail, count=1, flags=re.M)
            new = head + tail
        path = os.path.join(TMP, "%s_%d_%d.toml" % (name, os.getpid(), len(_toml_cache)))
        with open(path, "w") as f:
            f.write(new)
    _toml_cache[key] = path
    return path


def run_signal(vehicle_path, speed, offset, x_from, x_to, fs, loss=None):
    """seisig signal (noise-free), returns (t, v) parsed from full-precision CSV."""
    out = os.path.join(TMP, "rec_%d.csv" % os.getpid())
    cmd = [SEISIG, "signal", "--vehicle", vehicle_path, "--ground", "sand",
           "--rayleigh", "exact", "--speed", repr(float(speed)), "--offset", repr(float(offset)),
           "--from", repr(float(x_from)), "--to", repr(float(x_to)),
           "--sample-rate", repr(float(fs)), "--csv", out]
    if loss is not None:
        cmd += ["--loss-factor", repr(float(loss))]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("seisig failed: %s\n%s" % (" ".join(cmd), r.stderr))
    d = np.loadtxt(out, delimiter=",", skiprows=1)
    return d[:, 0], d[:, 1]


def campaign_fs(speed, pitch):
    return math.ceil(max(6.0 * speed / pitch, 250.0) / 50.0) * 50.0


def fft_shift(x, delay_s, fs, n_out):
    """x delayed by delay_s (band-limited, zero-padded), first n_out samples."""
    n = len(x)
    pad = int(abs(delay_s) * fs) + 64
    nfft = next_fast_len(max(n, n_out) + pad)
    X = rfft(x, nfft)
    f = rfftfreq(nfft, 1.0 / fs)
    y = irfft(X * np.exp(-2j * np.pi * f * delay_s), nfft)
    return y[:n_out]


def fft_deriv(x, fs):
    n = len(x)
    nfft = next_fast_len(n + 128)
    X = rfft(x, nfft)
    f = rfftfreq(nfft, 1.0 / fs)
    return irfft(X * (2j * np.pi * f), nfft)[:n]


class Trial:
    """One campaign trial of one vehicle: the campaign record and the model s(theta) on its grid.

    theta = dict with keys V (m/s), a (m), d (m), tau (s, shift of the closest approach
    from its true time), g (gain), phi (track phase at the closest approach, in links),
    loss (ground loss factor; None = sand's 0.05).
    """

    def __init__(self, vehicle, speed, offset):
        self.vehicle = vehicle
        _, self.pitch, self.spacings = read_vehicle(vehicle)
        self.V = speed
        self.d = offset
        self.X = max(3.0 * offset, 40.0)
        self.fs = campaign_fs(speed, self.pitch)
        self.ftr = speed / self.pitch

    def campaign_record(self):
        t, v = run_signal(VEHICLES[self.vehicle], self.V, self.d, -self.X, self.X, self.fs)
        self.N = len(v)
        self.t = t
        self.s_campaign = v
        # The wide drive: symmetric, -W..W, so its midpoint (where seisig references the
        # track's link phase, measured) is the closest approach, as in the campaign's -X..X.
        self.W = self.X + self.V * M_START
        # closest approach (first axle, emission) on the campaign's grid
        self.t_ca = self.X / self.V
        return v

    def model(self, V=None, a=None, d=None, tau=0.0, g=1.0, phi=0.0, loss=None, spacings=None, wheel=None):
        V = self.V if V is None else V
        a = self.pitch if a is None else a
        d = self.d if d is None else d
        # phi (in links) moves the drive's midpoint, i.e. the link pattern, by phi*a
        x_from = -self.W + phi * a
        x_to = self.W + phi * a
        tca_rec = -x_from / V        # closest approach (emission) in the wide record
        _, v = run_signal(vehicle_file(self.vehicle, a, spacings, wheel), V, d, x_from, x_to, self.fs, loss)
        # shift so that its closest approach is at t_ca + tau on the campaign grid
        k0 = int(math.floor((tca_rec - self.t_ca) * self.fs)) - 8   # integer pre-cut
        if k0 < 0:
            raise RuntimeError("wide drive too short")
        v = v[k0:]
        delay = (self.t_ca + tau) - (tca_rec - k0 / self.fs)
        return g * fft_shift(v, delay, self.fs, self.N)


def b99(s, fs, frac=0.99, nperseg=None):
    if nperseg is None:
        nperseg = int(fs)   # 1 s Hann segments
    nperseg = min(nperseg, len(s))
    f, p = sps.welch(s, fs=fs, nperseg=nperseg, window="hann", detrend="constant", scaling="density")
    c = np.cumsum(p)
    c /= c[-1]
    i = np.searchsorted(c, frac)
    return f[min(i, len(f) - 1)]


def noise_sigma2(s, fs, snr_db=10.0, nperseg=None):
    """Campaign's noise: one-sided PSD N0 = ms/(10 B); sample variance N0 fs/2."""
    ms = float(np.mean(s ** 2))
    B = b99(s, fs, nperseg=nperseg)
    N0 = ms / (10 ** (snr_db / 10) * B)
    return N0 * fs / 2.0, N0, B, ms


PARAMS = ["lnV", "lna", "lnd", "tau", "lng", "phi", "lnloss"]
SAND_LOSS = 0.05


def derivatives(tr, h=4e-6, h_phi=1e-3, h_loss=1e-3, h_E=4e-5, with_loss=True, with_layout=True,
                with_wheel=False):
    """Columns ds/dtheta on the campaign grid, theta = PARAMS (central differences of seisig
    records; tau and the gain analytically)."""
    s0 = tr.model()
    D = {}
    D["lnV"] = (tr.model(V=tr.V * math.exp(h)) - tr.model(V=tr.V * math.exp(-h))) / (2 * h)
    D["lna"] = (tr.model(a=tr.pitch * math.exp(h)) - tr.model(a=tr.pitch * math.exp(-h))) / (2 * h)
    D["lnd"] = (tr.model(d=tr.d * math.exp(h)) - tr.model(d=tr.d * math.exp(-h))) / (2 * h)
    D["tau"] = -fft_deriv(s0, tr.fs)
    D["lng"] = s0.copy()
    D["phi"] = (tr.model(phi=h_phi) - tr.model(phi=-h_phi)) / (2 * h_phi)
    if with_loss:
        D["lnloss"] = (tr.model(loss=SAND_LOSS * math.exp(h_loss))
                       - tr.model(loss=SAND_LOSS * math.exp(-h_loss))) / (2 * h_loss)
    if with_layout:
        # every axle spacing E_k,k+1 free (log), step h_E: the layout unknown
        for k, e in enumerate(tr.spacings):
            up = list(tr.spacings); up[k] = e * math.exp(h_E)
            dn = list(tr.spacings); dn[k] = e * math.exp(-h_E)
            D["lnE%d" % (k + 1)] = (tr.model(spacings=up) - tr.model(spacings=dn)) / (2 * h_E)
    if with_wheel:
        # the quarter car's four parameters free (log), step h_loss: the suspension unknown
        w0 = wheel_values(tr.vehicle)
        for k in WHEEL_KEYS:
            up = {k: w0[k] * math.exp(h_loss)}
            dn = {k: w0[k] * math.exp(-h_loss)}
            D["lnW_" + k] = (tr.model(wheel=up) - tr.model(wheel=dn)) / (2 * h_loss)
    return s0, D


def fisher(D, names, sigma2):
    A = np.stack([D[n] for n in names], axis=1)
    return A.T @ A / sigma2


def crb_rel(J, names):
    """Relative CRBs (sigma_V/V, sigma_a/a, sigma_ftr/ftr, sigma_d/d) from J over names."""
    sc = np.sqrt(np.diag(J))
    C = np.linalg.inv(J / np.outer(sc, sc)) / np.outer(sc, sc)   # equilibrated inverse
    iv, ia, idd = names.index("lnV"), names.index("lna"), names.index("lnd")
    sv = math.sqrt(C[iv, iv])
    sa = math.sqrt(C[ia, ia])
    sd = math.sqrt(C[idd, idd])
    sf = math.sqrt(C[iv, iv] + C[ia, ia] - 2 * C[iv, ia])
    return sv, sa, sf, sd, C
