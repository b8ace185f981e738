#!/usr/bin/env python3
"""Reference fundamental Rayleigh dispersion curves for seisig's tests, from disba.

Writes tests/data/dispersion_disba.csv (profile,frequency_hz,phase_velocity_m_s)
for the two layered profiles of tests/data/*.toml; the provenance goes to
tests/data/dispersion_disba.md.
Run:  pip install disba && python3 tools/reference/dispersion_disba.py
"""
import sys

import numpy as np
import disba
from disba import PhaseDispersion

# (thickness m, density kg/m3, shear modulus Pa, Poisson ratio); thickness 0 = half space.
PROFILES = {
    "soft_layer": [(2.0, 1700.0, 2.0e7, 0.3), (0.0, 1800.0, 4.0e7, 0.25)],
    "three_layers": [(1.5, 1600.0, 1.5e7, 0.3), (4.0, 1750.0, 3.0e7, 0.28), (0.0, 1900.0, 8.0e7, 0.25)],
}
FREQS = np.array([1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0, 80.0, 120.0, 200.0])


def model(layers):
    rows = []
    for h, rho, mu, s in layers:
        vs = np.sqrt(mu / rho)
        vp = vs * np.sqrt(2 * (1 - s) / (1 - 2 * s))
        rows.append([h / 1000, vp / 1000, vs / 1000, rho / 1000])  # km, km/s, g/cm3
    return np.array(rows)


def main():
    with open("tests/data/dispersion_disba.csv", "w") as out:
        out.write("profile,frequency_hz,phase_velocity_m_s\n")
        for name, layers in PROFILES.items():
            pd = PhaseDispersion(*model(layers).T, dc=0.0001)
            c = pd(np.sort(1.0 / FREQS), mode=0, wave="rayleigh")
            for p, v in sorted(zip(c.period, c.velocity), key=lambda t: -t[0]):
                out.write(f"{name},{float(1 / p)!r},{float(v * 1000)!r}\n")
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}, disba {disba.__version__}")
    print("PhaseDispersion(thickness_km, vp_km_s, vs_km_s, rho_g_cm3, dc=0.0001)(periods, mode=0, wave='rayleigh')")


if __name__ == "__main__":
    main()
