"""Steady sliding states of the STZ model, solved algebraically (dmu/dt = dchi/dt = 0).

At steady state gdot_pl equals the imposed rate gdot (eq (6)), so q = tau gdot and
chi_hat(q) are fixed; eq (9) = 0 then gives chi = chi_hat W / (W + K xi) with
W = mu gdot and K = 2 eps0 mu0(chi) e^{-1/chi} / tau, where mu(chi) solves
gdot_pl(mu, chi) = gdot (gdot_pl increases with mu above the yield surface). We scan chi
for sign changes and polish each root with Brent's method; the rheology can be
non-monotonic, so all roots are returned. Uses scipy.optimize (docs/architecture.md).
"""

import math

import numpy as np
from scipy.optimize import brentq

from . import stz


def friction_at_rate(chi, th, gdot):
    """mu > 0 such that gdot_pl(mu, chi) = gdot [1/s] (None if unreachable)."""
    lo, hi = 1e-12, 1.0
    while stz.plastic_rate(hi, chi, th)[0] < gdot:
        hi *= 2.0
        if hi > 1e6:
            return None
    return brentq(lambda m: stz.plastic_rate(m, chi, th)[0] - gdot, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=500)


def _chi_residual(chi, th, gdot):
    mu = friction_at_rate(chi, th, gdot)
    if mu is None:
        return math.nan
    dy = np.empty(3)
    stz.rhs(0.0, np.array([mu, chi, 0.0]), th, dy)
    return dy[1]


def steady_states(th, chi_min=0.02, chi_max=None, n_scan=400):
    """All steady sliding states (mu_ss, chi_ss) at the imposed rate th[GDOT] > 0."""
    gdot = th[stz.GDOT]
    if not gdot > 0:
        raise ValueError("steady sliding needs a positive imposed shear rate")
    if chi_max is None:
        inv, _ = stz._inv_chihat_of_rate(gdot, th)
        chi_max = 1.0 / inv if inv > 0 else 5.0
    grid = np.linspace(chi_min, chi_max * (1 - 1e-12), n_scan)
    vals = np.array([_chi_residual(c, th, gdot) for c in grid])
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if np.isfinite(fa) and np.isfinite(fb) and fa * fb < 0:
            chi = brentq(_chi_residual, a, b, args=(th, gdot), xtol=1e-15, rtol=1e-15, maxiter=500)
            roots.append((friction_at_rate(chi, th, gdot), chi))
    return roots
