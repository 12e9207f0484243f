#!/usr/bin/env python3
"""Quasi-steady temperature of a Gaussian beam moving over a 2D half-plane (reference for the
`moving-source` case), by the moving line source doubled by the adiabatic surface:

    T - T0 = int q(x') / (pi k) exp(-v (xi - x') / (2 alpha)) K0(v rho' / (2 alpha)) dx',

q(x') = A 2 P / (pi r_b^2) exp(-2 x'^2 / r_b^2), rho' = sqrt((xi - x')^2 + y^2), for the
defaults of the case (k = 20 W/(m K), rho = 4000 kg/m^3, c_p = 700 J/(kg K), P = 3.5 W,
A = 0.5, r_b = 50 um, T0 = 300 K) at Pe = v r_b / (2 alpha) = 1 and 10.

This is independent of the harness's evaluation (a time integral of the Green's function by
Gauss-Legendre quadrature, harness/src/analytic.rs): here the x' integral of the Bessel form is
taken by scipy's adaptive quadrature (the logarithmic singularity of K0 at rho' = 0 on the
surface split out as a breakpoint). Writes steady_Pe=<Pe>.csv: the surface profile
T(xi, y = 0) and the depth profile T(xi_peak, y) under the surface peak.

    python3 -m venv venv && venv/bin/pip install numpy scipy && venv/bin/python steady_reference.py
"""
import csv
import math
import os

import numpy as np
from scipy import integrate, special

K, RHO, CP = 20.0, 4000.0, 700.0
P, A, RB, T0 = 3.5, 0.5, 50.0e-6, 300.0
ALPHA = K / (RHO * CP)
Q0 = A * 2.0 * P / (math.pi * RB * RB)


def steady(xi, y, v):
    """T(xi, y) of the beam moving at v."""
    c = v / (2.0 * ALPHA)

    def f(xp):
        rho = math.hypot(xi - xp, y)
        if rho == 0.0:
            return 0.0
        # exp(-c (xi - x')) K0(c rho) = kve(0, c rho) exp(-c (xi - x' + rho)): no overflow.
        return (Q0 * math.exp(-2.0 * xp * xp / (RB * RB)) / (math.pi * K)
                * special.k0e(c * rho) * math.exp(-c * (xi - xp + rho)))

    lo, hi = -5.0 * RB, 5.0 * RB
    pts = [p for p in (xi,) if lo < p < hi]
    val, _ = integrate.quad(f, lo, hi, points=pts or None, limit=400, epsabs=0.0, epsrel=1e-11)
    return T0 + val


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    for pe in (1.0, 10.0):
        v = 2.0 * ALPHA * pe / RB
        xis = np.linspace(-6.0 * RB, 3.0 * RB, 181)
        surface = [steady(x, 0.0, v) for x in xis]
        k = int(np.argmax(surface))
        depths = np.linspace(0.0, 2.0 * RB, 81)
        column = [steady(xis[k], d, v) for d in depths]
        path = os.path.join(here, f"steady_Pe={pe:g}.csv")
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["profile", "xi_m", "depth_m", "temperature_K"])
            for x, t in zip(xis, surface):
                w.writerow(["surface", f"{x:.9e}", "0", f"{t:.12e}"])
            for d, t in zip(depths, column):
                w.writerow(["column", f"{xis[k]:.9e}", f"{d:.9e}", f"{t:.12e}"])
        print(f"Pe={pe:g}: v = {v:.6g} m/s, surface peak {max(surface):.6f} K at xi = {xis[k]*1e6:.2f} um -> {path}")


if __name__ == "__main__":
    main()
