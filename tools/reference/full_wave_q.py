#!/usr/bin/env python3
"""Reference full-wave Green's functions with constant-Q damping from pygrt-kit,
for tests/integration/full_wave.rs (`constant_q_*` tests).

Writes tests/data/full_wave_q_pygrt.csv and, beside it, full_wave_q_pygrt.md
(versions, settings, the exact grt command of every run). Run from the
repository root:

    python3 -m venv /tmp/ref && /tmp/ref/bin/pip install pygrt-kit==0.18.0 obspy numpy
    /tmp/ref/bin/python tools/reference/full_wave_q.py

The method is that of tools/reference/full_wave.py (read its docstring);
what differs is the damping law and how its reference frequency is set.

* pygrt-kit's attenuation law (C_extension/src/common/attenuation.c,
  `grt_attenuation_law`) multiplies every P speed by
  1 + ln(w/w_ref)/(pi Qp) + i/(2 Qp) and every S speed by the same with Qs,
  the density fixed (model.c, `grt_update_mod1d_state_omega`:
  mu = rho (Vs atnb)^2, lambda = rho (Vp atna)^2 - 2 mu), e^{+iwt}
  convention. w_ref is 2 pi times its highest computed frequency
  (grn.c: `omgref = PI2*freqs[nf2]`, nf2 the last bin inside -H).
  seisig's `damping = "constant-q"` is the same law with
  w_ref = 2 pi reference_frequency_hz.
* So each run computes two bins: nt = 6 samples of dt = 1/(6 f0), bins
  f0 and 2 f0 inside -H f0/2 / 5 f0/2. The reference frequency is 2 f0:
  bin 2 f0 has ln(w/w_ref) = 0 (the loss alone), bin f0 has ln(1/2) (the
  dispersion too). Both are written, with their reference frequency.
* The time series are single precision (SAC): a bin's value carries an
  error up to 2^-24 sum|x_j| / |X_k| relative. That bound, and the change
  between the two accuracy settings A and B of full_wave.py, are both
  written (`pygrt_change` is the larger); the Rust test uses only points
  where it is below 0.2%.
"""

import concurrent.futures
import math
import pathlib
import subprocess
import sys
import tempfile
import tomllib
import warnings

import numpy as np
import obspy
import pygrt

warnings.filterwarnings("ignore", message="Sample spacing read from SAC")

ROOT = pathlib.Path(__file__).resolve().parents[2]
GRT = pathlib.Path(pygrt.__file__).parent / "C_extension" / "bin" / "grt"
RANGES_KM = ["0.0118", "0.03", "0.1"]
# The lower bin of each run, Hz; the upper (and reference) is twice it.
BASE_FREQS = [float(f"{f:.4g}") for f in np.geomspace(1.0, 100.0, 24)]
ZETA = 2e-6
NT = 6

CASES = [
    # (case name, ground file with damping = "constant-q")
    ("q_sand", "tests/data/q_sand.toml"),
    ("q_layers", "tests/data/q_layers.toml"),
]


def material(table):
    """(vp km/s, vs km/s, rho g/cm3, Qp, Qs) of one TOML material table."""
    rho = table["density_kg_m3"]
    vs = math.sqrt(table["shear_modulus_pa"] / rho)
    nu = table["poisson_ratio"]
    vp = vs * math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))
    return vp / 1e3, vs / 1e3, rho / 1e3, table["q_p"], table["q_s"]


def model_rows(path):
    """Model-file rows (thickness km, vp, vs, rho, Qp, Qs), surface first."""
    ground = tomllib.loads(pathlib.Path(path).read_text())
    assert ground["damping"] == "constant-q"
    rows = [(layer["thickness_m"] / 1e3, *material(layer)) for layer in ground.get("layers", [])]
    rows.append((0.0, *material(ground)))
    return rows


def length_for(f, rows):
    """Length (in units of r_max) so that source images are damped by e^-12."""
    gamma = min(1.0 / (2.0 * r[5]) for r in rows)
    vs_max = max(r[2] for r in rows) * 1e3
    k_slow = 2.0 * math.pi * f / vs_max
    r_max = float(RANGES_KM[-1]) * 1e3
    return max(200.0, 12.0 / (gamma * k_slow * r_max))


def run_point(model_path, f0, length, ampk, workdir):
    """u_z/F (complex, m/N) and its single-precision bound at bins f0 and 2 f0, each range."""
    dt = 1.0 / (NT * f0)
    out = pathlib.Path(workdir) / f"{pathlib.Path(model_path).stem}_{f0}_{length}_{ampk}"
    cmd = [
        str(GRT), "greenfn", f"-M{model_path}", "-D0/0", f"-N{NT}/{dt!r}+w{ZETA}",
        "-R" + ",".join(RANGES_KM), f"-O{out}", f"-H{0.5 * f0!r}/{2.5 * f0!r}", "-Gv", "-P1",
        f"-L{length!r}", f"-K+k50+s{ampk}+f", "-s",
    ]
    subprocess.run(cmd, check=True)
    name = pathlib.Path(model_path).name
    values = []
    for r in RANGES_KM:
        data = obspy.read(str(out / f"{name}_0_0_{r}" / "VFZ.sac"))[0].data.astype(float)
        spectrum = np.fft.rfft(data)
        floor = 2.0**-24 * np.abs(data).sum()
        values.append([(complex(spectrum[k]) * dt * 1e-12, floor / abs(spectrum[k])) for k in (1, 2)])
    return values, " ".join(cmd[1:]).replace(str(out), "OUT").replace(f"{workdir}/", "")


def main():
    lines = ["case,frequency_hz,reference_frequency_hz,range_m,re_u_m_per_n,im_u_m_per_n,abs_v_m_s_per_n,pygrt_change"]
    commands = []
    with tempfile.TemporaryDirectory() as tmp, concurrent.futures.ThreadPoolExecutor(2) as pool:
        for case, path in CASES:
            rows = model_rows(ROOT / path)
            model = pathlib.Path(tmp) / f"{case}.mod"
            model.write_text("".join(" ".join(f"{v!r}" for v in row) + "\n" for row in rows))
            jobs = []
            for f0 in BASE_FREQS:
                length = length_for(f0, rows)
                jobs.append((f0, pool.submit(run_point, model, f0, length, 10, tmp),
                             pool.submit(run_point, model, f0, 2.0 * length, 20, tmp)))
            for f0, job_a, job_b in jobs:
                (a, _), (b, cmd_b) = job_a.result(), job_b.result()
                commands.append(f"{case}: grt {cmd_b}")
                for r_km, bins_a, bins_b in zip(RANGES_KM, a, b):
                    for j, ((ua, fa), (ub, fb)) in enumerate(zip(bins_a, bins_b)):
                        f = (j + 1) * f0
                        change = max(abs(ua - ub) / abs(ub), fa, fb)
                        v = 2.0 * math.pi * f * abs(ub)
                        lines.append(f"{case},{f!r},{2.0 * f0!r},{float(r_km) * 1e3:g},{ub.real!r},{ub.imag!r},{v!r},{change:.3e}")
            print(case, "done", file=sys.stderr)
            commands.append(f"{case} model file (H km, vp km/s, vs km/s, rho g/cm3, Qp, Qs):")
            commands.extend("    " + " ".join(f"{v!r}" for v in row) for row in rows)
    (ROOT / "tests/data/full_wave_q_pygrt.csv").write_text("\n".join(lines) + "\n")
    header = f"""# tests/data/full_wave_q_pygrt.csv

Made by `python tools/reference/full_wave_q.py` (from the repository root;
the method, pygrt-kit's attenuation law and the accuracy control are in
the script's docstring).

python {sys.version.split()[0]}, numpy {np.__version__}, obspy {obspy.__version__},
pygrt-kit {pygrt.__version__} (`grt greenfn`, generalised reflection-transmission
coefficients, discrete wavenumber integration with DCM).

Cases: tests/data/q_sand.toml (the paper's sand, Qp = 20, Qs = 10) and
tests/data/q_layers.toml (the three-layer profile, Qp = 2 Qs per layer).
Ranges 11.8, 30, 100 m; each run gives the frequencies f0 and 2 f0 with the
reference frequency 2 f0, {len(BASE_FREQS)} values of f0 from 1 to 100 Hz (geometric).

Columns: case, frequency_hz, reference_frequency_hz (pygrt-kit's w_ref/2pi,
seisig's reference_frequency_hz), range_m, re/im of u_z/F (m/N, setting B),
abs_v_m_s_per_n = 2 pi f |u_z/F|, pygrt_change = the larger of |A - B|/|B|
and the single-precision bound. Read by tests/integration/full_wave.rs.

## Commands (setting B; setting A has Length/2 and +s10)

""" + "\n".join(commands) + "\n"
    (ROOT / "tests/data/full_wave_q_pygrt.md").write_text(header)


if __name__ == "__main__":
    main()
