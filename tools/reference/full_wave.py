#!/usr/bin/env python3
"""Reference full-wave Green's functions from pygrt-kit, for tests/integration/full_wave.rs.

Writes tests/data/full_wave_pygrt.csv and, beside it, full_wave_pygrt.md
(versions, settings, the exact grt command of every point). Run from the
repository root:

    python3 -m venv /tmp/ref && /tmp/ref/bin/pip install pygrt-kit==0.18.0 obspy numpy
    /tmp/ref/bin/python tools/reference/full_wave.py

pygrt-kit (Zhu Dengda, GPL-3.0) computes Green's functions of layered
half spaces by the generalised reflection-transmission method and discrete
wavenumber integration; with source and receiver both on the surface it
applies its direct convergence method (DCM). Only its `grt` executable is
run: none of its code is in this repository.

How a frequency-domain value at real frequency f is obtained from a program
that writes time series (each point is one `grt greenfn` run):

* The time window is T = 1/f with nt = 4 samples, and the band is limited
  to (f/2, 3f/2) (-H): the one frequency computed is bin 1 = f, and its
  complex value comes back exactly from the 4 samples by a forward FFT
  (times dt). The imaginary-frequency compensation is irrelevant because
  only that bin is read.
* pygrt-kit evaluates at the complex frequency w - i wI, wI = zeta pi / T.
  zeta = 2e-6 makes wI / w = 1e-6: a change far below the 2% tested.
* Loss: pygrt-kit's speeds are c (1 + ln(w/w_ref) / (pi Q) + i / (2Q)),
  with w_ref its highest computed frequency, here f itself, so the
  logarithm vanishes and the speeds are c (1 + i/(2Q)): seisig's c(1 + i
  gamma) with Q = 1/(2 gamma), in the same e^{+i w t} convention.
* Units: grt writes 1e-15 cm/dyne = 1e-12 m/N; "VFZ" is the vertical
  (upward) displacement for a downward vertical force, which is seisig's
  u_z/F sign as well (the phases agree).

Accuracy control: every point is computed twice, with the integration
step dk = 2 pi / (Length r_max) and the wavenumber limit
k_max = sqrt((k0 pi / 0.1 km)^2 + (ampk w / v_min)^2) of setting A, and with
half that step and twice ampk (setting B). B is the reference; |A - B|/|B|
is written as `pygrt_change` and the Rust test only uses points where it is
below 0.2% (elsewhere the value is at pygrt-kit's numerical floor, which
for the far, lossy points is 1e-14 to 1e-18 m/N). Length is chosen so that
the images of the source that discrete wavenumber integration implies
(at distance Length r_max) are damped by at least e^-12 through the loss.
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

# obspy rounds the SAC sample spacing to microseconds when it builds its
# header; only the samples are used here.
warnings.filterwarnings("ignore", message="Sample spacing read from SAC")

ROOT = pathlib.Path(__file__).resolve().parents[2]
GRT = pathlib.Path(pygrt.__file__).parent / "C_extension" / "bin" / "grt"
RANGES_KM = ["0.0118", "0.03", "0.1"]
FREQS = [float(f"{f:.4g}") for f in np.geomspace(1.0, 200.0, 40)]
ZETA = 2e-6


def material(table):
    """(vp km/s, vs km/s, rho g/cm3, Q) of one TOML material table."""
    rho = table["density_kg_m3"]
    vs = math.sqrt(table["shear_modulus_pa"] / rho)
    nu = table["poisson_ratio"]
    vp = vs * math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))
    q = 1.0 / (2.0 * table["loss_factor"])
    return vp / 1e3, vs / 1e3, rho / 1e3, q


def model_rows(path, loss_factor=None):
    """Model-file rows (thickness km, vp, vs, rho, Qp, Qs), surface first."""
    ground = tomllib.loads(pathlib.Path(path).read_text())
    if loss_factor is not None:
        ground["loss_factor"] = loss_factor
    rows = []
    for layer in ground.get("layers", []):
        vp, vs, rho, q = material(layer)
        rows.append((layer["thickness_m"] / 1e3, vp, vs, rho, q, q))
    vp, vs, rho, q = material(ground)
    rows.append((0.0, vp, vs, rho, q, q))
    return rows, ground


CASES = [
    # (case name, ground file, loss-factor override)
    ("sand_g0.05", "grounds/sand.toml", 0.05),
    ("sand_g0.001", "grounds/sand.toml", 0.001),
    ("soft_layer", "tests/data/soft_layer.toml", None),
    ("three_layers", "tests/data/three_layers.toml", None),
    # Poisson ratios near 1/2, where the Rayleigh function has leaky roots
    # on the integration sheet (a homogeneous and a layered case).
    ("wet_clay", "tests/data/wet_clay.toml", None),
    ("saturated_layer", "tests/data/saturated_layer.toml", None),
]


def length_for(f, rows):
    """Length (in units of r_max) so that source images are damped by e^-12."""
    gamma = min(1.0 / (2.0 * r[5]) for r in rows)
    vs_max = max(r[2] for r in rows) * 1e3
    k_slow = 2.0 * math.pi * f / vs_max  # the least damped shear-type wave
    r_max = float(RANGES_KM[-1]) * 1e3
    return max(200.0, 12.0 / (gamma * k_slow * r_max))


def run_point(model_path, f, length, ampk, workdir):
    """u_z/F (complex, m/N) at each range for one frequency."""
    dt = 1.0 / f / 4.0
    out = pathlib.Path(workdir) / f"{pathlib.Path(model_path).stem}_{f}_{length}_{ampk}"
    cmd = [
        str(GRT), "greenfn", f"-M{model_path}", "-D0/0", f"-N4/{dt!r}+w{ZETA}",
        "-R" + ",".join(RANGES_KM), f"-O{out}", f"-H{0.5 * f!r}/{1.5 * f!r}", "-Gv", "-P1",
        f"-L{length!r}", f"-K+k50+s{ampk}+f", "-s",
    ]
    subprocess.run(cmd, check=True)
    name = pathlib.Path(model_path).name
    values = []
    for r in RANGES_KM:
        trace = obspy.read(str(out / f"{name}_0_0_{r}" / "VFZ.sac"))[0]
        x = np.fft.rfft(trace.data.astype(float))[1] * dt * 1e-12
        values.append(complex(x))
    return values, " ".join(cmd[1:]).replace(str(out), "OUT").replace(f"{workdir}/", "")


def main():
    lines = ["case,frequency_hz,range_m,re_u_m_per_n,im_u_m_per_n,abs_v_m_s_per_n,pygrt_change"]
    commands = []
    with tempfile.TemporaryDirectory() as tmp, concurrent.futures.ThreadPoolExecutor(2) as pool:
        for case, path, loss in CASES:
            rows, _ = model_rows(ROOT / path, loss)
            model = pathlib.Path(tmp) / f"{case}.mod"
            model.write_text("".join(" ".join(f"{v!r}" for v in row) + "\n" for row in rows))
            jobs = []
            for f in FREQS:
                length = length_for(f, rows)
                jobs.append((f, pool.submit(run_point, model, f, length, 10, tmp),
                             pool.submit(run_point, model, f, 2.0 * length, 20, tmp)))
            for f, job_a, job_b in jobs:
                (a, _), (b, cmd_b) = job_a.result(), job_b.result()
                commands.append(f"{case}: grt {cmd_b}")
                for r_km, ua, ub in zip(RANGES_KM, a, b):
                    change = abs(ua - ub) / abs(ub)
                    v = 2.0 * math.pi * f * abs(ub)
                    lines.append(f"{case},{f!r},{float(r_km) * 1e3:g},{ub.real!r},{ub.imag!r},{v!r},{change:.3e}")
            print(case, "done", file=sys.stderr)
            commands.append(f"{case} model file (H km, vp km/s, vs km/s, rho g/cm3, Qp, Qs):")
            commands.extend("    " + " ".join(f"{v!r}" for v in row) for row in rows)
    (ROOT / "tests/data/full_wave_pygrt.csv").write_text("\n".join(lines) + "\n")
    header = f"""# tests/data/full_wave_pygrt.csv

Made by `python tools/reference/full_wave.py` (from the repository root;
the method and its accuracy control are in the script's docstring).

python {sys.version.split()[0]}, numpy {np.__version__}, obspy {obspy.__version__},
pygrt-kit {pygrt.__version__} (`grt greenfn`, generalised reflection-transmission
coefficients, discrete wavenumber integration with DCM).

Cases: homogeneous sand (grounds/sand.toml, Table 2) with loss factor 0.05
and 0.001; tests/data/soft_layer.toml; tests/data/three_layers.toml;
tests/data/wet_clay.toml and tests/data/saturated_layer.toml (Poisson
ratios 0.45 and 0.48). Ranges 11.8, 30, 100 m; {len(FREQS)} frequencies from 1 to 200 Hz (geometric).
Loss: Qp = Qs = 1/(2 gamma) per layer.

Columns: case, frequency_hz, range_m, re/im of u_z/F (m/N, setting B),
abs_v_m_s_per_n = 2 pi f |u_z/F|, pygrt_change = |A - B|/|B| (the
difference between the two accuracy settings). Read by
tests/integration/full_wave.rs.

## Commands (setting B; setting A has Length/2 and +s10)

""" + "\n".join(commands) + "\n"
    (ROOT / "tests/data/full_wave_pygrt.md").write_text(header)


if __name__ == "__main__":
    main()
