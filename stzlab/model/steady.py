"""Steady sliding states of the STZ model, solved algebraically (dmu/dt = dchi/dt = 0).

At steady state gdot_pl equals the imposed rate gdot (eq (6)), so q = tau gdot and
chi_hat(q) are fixed; eq (9) = 0 then gives chi = chi_hat W / (W + K xi) with
W = mu gdot and K = 2 eps0 mu0(chi) e^{-1/chi} / tau, where mu(chi) solves
gdot_pl(mu, chi) = gdot (gdot_pl increases with mu above the yield surface). We scan chi
for sign changes and polish each root with Brent's method; the rheology can be
non-monotonic, so all roots are returned. Uses scipy.optimize (docs/architecture.md).

The two compiled scans are cached on disk (``cache=True``), so a process with a warm cache
loads them instead of compiling (~2.8 CPU-s each time before). They inline kernels of
``stz.py`` and ``chihat.py``, which numba's cache does not track, so
:func:`stzlab.jitcache.ensure_fresh` runs at import over every file of ``stzlab/model``.
"""

import math
import pathlib

import numpy as np
from numba import njit
from scipy.optimize import brentq

from .. import jitcache
from . import stz


@njit(cache=True)
def _friction_at_rate(chi, th, gdot):
    """Bisection to |dmu| <= 1e-15 (1 + mu) for gdot_pl(mu, chi) = gdot; NaN if unreachable.
    gdot_pl is 0 below the yield surface and increases with mu above it."""
    lo, hi = 1e-12, 1.0
    while stz.plastic_rate(hi, chi, th)[0] < gdot:
        hi *= 2.0
        if hi > 1e6:
            return math.nan
    while hi - lo > 1e-15 * (1.0 + hi):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if stz.plastic_rate(mid, chi, th)[0] < gdot:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True)
def _chi_residuals(chis, th, gdot):
    """dchi/dt at the friction where gdot_pl = gdot, for every chi of ``chis`` (NaN if none)."""
    out = np.empty(chis.shape[0])
    dy = np.empty(3)
    y = np.zeros(3)
    for i in range(chis.shape[0]):
        mu = _friction_at_rate(chis[i], th, gdot)
        if math.isnan(mu):
            out[i] = math.nan
            continue
        y[0], y[1] = mu, chis[i]
        stz.rhs(0.0, y, th, dy)
        out[i] = dy[1]
    return out


def friction_at_rate(chi, th, gdot):
    """mu > 0 such that gdot_pl(mu, chi) = gdot [1/s] (None if unreachable)."""
    mu = _friction_at_rate(float(chi), th, float(gdot))
    return None if math.isnan(mu) else float(mu)


def _chi_residual(chi, th, gdot):
    return float(_chi_residuals(np.array([float(chi)]), th, float(gdot))[0])


def steady_states(th, chi_min=0.02, chi_max=None, n_scan=400):
    """All steady sliding states (mu_ss, chi_ss) at the imposed rate th[GDOT] > 0."""
    gdot = th[stz.GDOT]
    if not gdot > 0:
        raise ValueError("steady sliding needs a positive imposed shear rate")
    if chi_max is None:
        inv, _ = stz._inv_chihat_of_rate(gdot, th)
        chi_max = 1.0 / inv if inv > 0 else 5.0
    # up to just past chi_hat: with xi = 0 the steady state is chi = chi_hat exactly (eq (9))
    grid = np.linspace(chi_min, chi_max * (1 + 1e-9), n_scan)
    vals = _chi_residuals(grid, th, float(gdot))
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if np.isfinite(fa) and np.isfinite(fb) and fa * fb < 0:
            chi = brentq(_chi_residual, a, b, args=(th, gdot), xtol=1e-15, rtol=1e-15, maxiter=500)
            roots.append((friction_at_rate(chi, th, gdot), chi))
    return roots


def sliding_state(th):
    """(mu_ss, chi_ss) of the steady state the sliding layer settles to: the root of
    :func:`steady_states` with the largest chi; None when there is none."""
    roots = steady_states(th)
    return max(roots, key=lambda r: r[1]) if roots else None


def source_files():
    """Source files whose code is compiled into this module's cached functions."""
    return sorted(pathlib.Path(__file__).resolve().parent.glob("*.py"))


jitcache.ensure_fresh([_friction_at_rate, _chi_residuals], source_files())
