"""An STZ record made without stzlab's solver: the equations of Lieou et al. (2017) written
out again here from the paper (eqs (2), (3), (6), (7), (9), (10), (A11), (C1)-(C2)), with
no vibration (rho = 0), integrated by scipy's ``solve_ivp`` BDF at rtol 1e-10 and sampled
at the lab's rate with Gaussian load-cell noise. Only the parameter values (an STZParams)
and the unit converters come from stzlab; every equation below is this file's own.

Used by ``benchmarks/fit_stz_benchmark.py`` as records "we did not write" for the STZ fit.
"""

import math

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


def chihat_of_q(q, c):
    """Steady-state compactivity chi_hat(q) [-] of the dimensionless rate q = tau gdot_pl,
    the inverse of (C1) q = q0 exp(-A/chi_hat - alpha_eff(chi_hat)), (C2) alpha_eff =
    chihat1/(chi_hat - chihat0) exp(-3 (chi_hat - chihat0)/(chihatA - chihat0)); chihat0
    as q -> 0; infinite (1/chi_hat = 0) for q >= q0 exp(-A/inf)."""
    if q <= 0:
        return c.chihat0
    lq = math.log(q)

    def f(s):  # s = log(chi_hat - chihat0); f increases with s
        d = math.exp(s)
        x = c.chihat0 + d
        return math.log(c.q0) - c.A / x - c.chihat1 / d * math.exp(-3 * d / (c.chihatA - c.chihat0)) - lq

    lo, hi = -80.0, 8.0
    if f(lo) >= 0:
        return c.chihat0
    if f(hi) <= 0:
        return math.inf
    return c.chihat0 + math.exp(brentq(f, lo, hi, xtol=1e-15, rtol=1e-14))


def rhs_factory(c, p, v):
    """d(mu, chi)/dt of the paper's spring-slider at normal stress p [Pa], load-point
    velocity v [m/s]: eq (6) with G/p from eq (7), eq (9) with xi from eq (10)."""
    tau = c.a * math.sqrt(c.rho_g / p)
    gdot = v / c.h
    xi0, tau_f = c.p1 / p, c.r0 * math.sqrt(p)

    def rhs(t, y):
        mu, chi = y
        mu0 = c.mu1 + c.mu2 * math.tanh(c.B * (chi - c.chi2))  # eq (3)
        T = math.tanh(c.eps0 * mu / (c.epsZ * chi))  # eq (2)
        m = T if (mu / mu0) * T < 1 else mu0 / mu  # eq (A11)
        gpl = 4 * c.eps0 / tau * math.exp(-1 / chi) * c.R0 * (T - m)  # eq (2)
        g_over_p = c.G0 - c.G1 * min(chi, c.chi4)  # eq (7)
        dmu = g_over_p / (1 + c.r) * (gdot - gpl)  # eq (6)
        xi = xi0 * math.tanh((tau_f * gpl) ** 2)  # eq (10)
        ch = chihat_of_q(tau * abs(gpl), c)
        ratio = 0.0 if math.isinf(ch) else chi / ch
        dchi = (mu * gpl * (1 - ratio) - 2 * c.eps0 * mu0 * math.exp(-1 / chi) / tau * xi * ratio) / c.eps1  # eq (9)
        return [dmu, dchi]

    return rhs


def _bdf(params, p_mpa, velocity_um_s, y0, duration, t_eval, rtol):
    """scipy BDF from state ``y0`` (mu, chi) at one loading (normal stress [MPa], velocity
    [µm/s]) over ``duration`` s, sampled at ``t_eval`` [s]; RuntimeError when it fails."""
    sol = solve_ivp(
        rhs_factory(params, p_mpa * 1e6, velocity_um_s * 1e-6),
        (0.0, duration),
        y0,
        method="BDF",
        rtol=rtol,
        atol=[1e-12, 1e-12],
        t_eval=t_eval,
        first_step=1e-9,
    )
    if not sol.success:
        raise RuntimeError(f"independent BDF run failed: {sol.message}")
    return sol


def record(params, velocity_um_s, p_mpa, duration, rate_hz=10.0, noise_mpa=2e-3, seed=0, rtol=1e-10):
    """A lab-units table (time [s], shear_stress [MPa], normal_stress [MPa], lp_disp [µm],
    mu [-]) of ``params`` (STZParams: values only) at velocity [µm/s] and normal stress
    [MPa] for ``duration`` s from the paper's initial state (mu_init, chi_init), sampled at
    rate_hz with noise_mpa Gaussian noise on the shear stress; and the solver's statistics."""
    t_eval = np.arange(0.0, duration + 1e-9, 1.0 / rate_hz)
    sol = _bdf(params, p_mpa, velocity_um_s, [params.mu_init, params.chi_init], duration, t_eval, rtol)
    rng = np.random.default_rng(seed)
    shear = sol.y[0] * p_mpa + rng.normal(0.0, noise_mpa, sol.t.size)
    table = pd.DataFrame(
        {
            "time": sol.t,
            "shear_stress": shear,
            "normal_stress": np.full(sol.t.size, p_mpa),
            "lp_disp": velocity_um_s * sol.t,
        }
    )
    table["mu"] = table["shear_stress"] / p_mpa
    return table, {"nfev": int(sol.nfev), "njev": int(sol.njev), "steps": int(sol.t.size)}


def stepped_record(params, loadings, rate_hz=10.0, noise_mpa=2e-3, seed=0, rtol=1e-10):
    """A lab-units table as :func:`record` of ``params`` under several constant loadings in
    turn, ``loadings`` [(velocity [µm/s], normal stress [MPa], duration [s])]: the first from
    the paper's initial state, each next one from where the last ended (the load point moves
    on continuously, the normal stress steps at once), sampled at rate_hz with noise_mpa
    Gaussian noise on the shear stress."""
    rows, y, t0, x0 = [], [params.mu_init, params.chi_init], 0.0, 0.0
    for k, (v_um, p_mpa, duration) in enumerate(loadings):
        t_eval = np.arange(0.0, duration + 1e-9, 1.0 / rate_hz)
        if k:
            t_eval = t_eval[1:]  # the step's first sample is the last one of the loading before
        sol = _bdf(params, p_mpa, v_um, y, duration, t_eval, rtol)
        rows.append(
            pd.DataFrame({"time": t0 + sol.t, "mu": sol.y[0], "normal_stress": p_mpa, "lp_disp": x0 + v_um * sol.t})
        )
        y, t0, x0 = [sol.y[0][-1], sol.y[1][-1]], t0 + duration, x0 + v_um * duration
    table = pd.concat(rows, ignore_index=True)
    rng = np.random.default_rng(seed)
    table["shear_stress"] = table["mu"] * table["normal_stress"] + rng.normal(0.0, noise_mpa, len(table))
    table["mu"] = table["shear_stress"] / table["normal_stress"]
    return table[["time", "shear_stress", "normal_stress", "lp_disp", "mu"]]
