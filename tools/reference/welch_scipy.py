#!/usr/bin/env python3
"""Reference Welch PSD for seisig's tests, computed once with scipy.

Writes tests/data/welch_scipy.csv (frequency_hz,psd) and prints the
provenance recorded in tests/data/welch_scipy.md.

The test signal is a sinusoid in white noise whose noise comes from a
64-bit linear congruential generator (Knuth's MMIX constants) that the Rust
test reimplements bit for bit, so no random numbers need to be stored:
    state <- state * 6364136223846793005 + 1442695040888963407  (mod 2^64)
    u      = (state >> 11) / 2^53                               in [0, 1)
    x_j    = A sin(2 pi f0 j / fs) + sigma * sqrt(12) * (u_j - 0.5)
Run:  pip install scipy numpy && python3 tools/reference/welch_scipy.py
"""
import math
import sys

import numpy
import scipy
import scipy.signal

FS, N, F0, A, SIGMA, SEED = 1000.0, 8192, 125.0, 2.0, 0.5, 12345
NPERSEG, NOVERLAP = 256, 128


def signal():
    state = SEED
    out = []
    for j in range(N):
        state = (state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        u = (state >> 11) / float(1 << 53)
        out.append(A * math.sin(2 * math.pi * F0 * j / FS) + SIGMA * math.sqrt(12.0) * (u - 0.5))
    return numpy.array(out)


def main():
    f, p = scipy.signal.welch(signal(), fs=FS, window="hann", nperseg=NPERSEG, noverlap=NOVERLAP,
                              detrend="constant", scaling="density")
    with open("tests/data/welch_scipy.csv", "w") as out:
        out.write("frequency_hz,psd\n")
        for a, b in zip(f, p):
            out.write(f"{float(a)!r},{float(b)!r}\n")
    print(f"python {sys.version.split()[0]}, numpy {numpy.__version__}, scipy {scipy.__version__}")
    print(f"scipy.signal.welch(x, fs={FS}, window='hann', nperseg={NPERSEG}, noverlap={NOVERLAP}, "
          f"detrend='constant', scaling='density')")


if __name__ == "__main__":
    main()
