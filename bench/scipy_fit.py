#!/usr/bin/env python3
"""The same fit as `magcal calibrate --aux ... --ref-column bref_nT`, written as a user would with
SciPy: read the CSV, then least_squares on the magnitude residual |A (z - b - S u)| - R (A lower
triangular: scale and non-orthogonality; b hard-iron bias; S the bias per unit of each channel).

Usage: scipy_fit.py DATA.csv CHANNEL[,CHANNEL...]   (prints the fit's parameters and time)
"""
import sys
import time

import numpy as np
from scipy.optimize import least_squares


def main():
    path, channels = sys.argv[1], sys.argv[2].split(",")
    t0 = time.perf_counter()
    header = open(path).readline().strip().split(",")
    cols = [header.index(c) for c in ["bx_nT", "by_nT", "bz_nT", *channels, "bref_nT"]]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=cols, comments="#")
    z, u, ref = data[:, :3], data[:, 3:-1], data[:, -1]
    k = u.shape[1]
    t_read = time.perf_counter() - t0

    tril = np.tril_indices(3)

    def residual(p):
        a = np.zeros((3, 3))
        a[tril] = p[:6]
        b = p[6:9]
        s = p[9:].reshape(3, k)
        v = (z - b - u @ s.T) @ a.T
        return np.linalg.norm(v, axis=1) - ref

    p0 = np.concatenate([np.eye(3)[tril], np.zeros(3 + 3 * k)])
    sol = least_squares(residual, p0, method="lm", x_scale="jac")
    t_all = time.perf_counter() - t0
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    print(f"scipy least_squares: {len(ref)} samples, K={k}, rms {rms:.1f} nT, "
          f"read {t_read:.3f} s, total {t_all:.3f} s, status {sol.status}")
    print("bias_nT", np.round(sol.x[6:9], 1))


if __name__ == "__main__":
    main()
