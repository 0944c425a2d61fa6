"""Appendix C: the rate-dependent steady-state compactivity chi_hat(q), inverted.

Eq (C1)-(C2) give q(chi_hat) = q0 exp[-A/chi_hat - alpha_eff(chi_hat)] with
alpha_eff = chihat1/(chi_hat - chihat0) exp(-3 (chi_hat - chihat0)/(chihatA - chihat0)).
q(chi_hat) increases monotonically from 0 (chi_hat -> chihat0+) to q0 (chi_hat -> inf),
so chi_hat(q) exists for 0 < q < q0; chi_hat = chihat0 at q = 0 and chi_hat = inf for q >= q0.

The model needs 1/chi_hat (finite everywhere: 0 for q >= q0) and its derivative with
respect to ln q. We solve F(s) = 0 for s = ln(chi_hat - chihat0) by Newton's method
safeguarded by a bracket that is proved valid (see ``_bracket``), so the inversion never
fails for any q >= 0. Functions are numba ``register_jitable``: pure Python when called
from Python, compiled when called from compiled code.
"""

import math

from numba.extending import register_jitable

_MAX_ITER = 100
_S_TOL = 1e-14


@register_jitable
def _residual(s, log_ratio, chihat0, chihat1, D, A):
    """F(s) = A/chi + alpha_eff(chi) - ln(q0/q) (decreasing in s) and dF/ds, chi = chihat0 + e^s."""
    delta = math.exp(s)
    chi = chihat0 + delta
    alpha = chihat1 / delta * math.exp(-3.0 * delta / D)
    f = A / chi + alpha - log_ratio
    # dF/d delta = -A/chi^2 - alpha (1/delta + 3/D); times d delta/ds = delta
    dfds = -(A / (chi * chi) + alpha * (1.0 / delta + 3.0 / D)) * delta
    return f, dfds


@register_jitable
def _bracket(log_ratio, chihat1, D, A):
    """(s_lo, s_hi) with F(s_lo) > 0 > F(s_hi) for L = ln(q0/q) > 0.

    Lower: for delta <= D/3, alpha >= chihat1/(e delta) so delta = min(D/3, chihat1/(e L))
    gives alpha >= L, hence F > 0. Upper: A/chi + alpha <= (A + chihat1)/delta, so
    delta = (A + chihat1)/L gives F <= 0.
    """
    d_lo = min(D / 3.0, chihat1 / (math.e * log_ratio))
    d_hi = (A + chihat1) / log_ratio
    return math.log(d_lo) - 1e-12, math.log(d_hi) + 1e-12


@register_jitable
def inverse_chihat(log_q, chihat0, chihat1, chihatA, A, q0):
    """1/chi_hat(q) and d(1/chi_hat)/d(ln q), for ln q = ``log_q`` (may be -inf).

    Returns (1/chihat0, 0) at q = 0 and (0, 0) for q >= q0 (chi_hat infinite).
    """
    log_ratio = math.log(q0) - log_q
    if not log_ratio > 0.0:
        return 0.0, 0.0
    if math.isinf(log_ratio):
        return 1.0 / chihat0, 0.0
    D = chihatA - chihat0
    s_lo, s_hi = _bracket(log_ratio, chihat1, D, A)
    # starting guess: the small-delta asymptote alpha ~ chihat1/delta ~ L - A/chihat0
    excess = log_ratio - A / chihat0
    s = math.log(chihat1 / excess) if excess > chihat1 / D else 0.5 * (s_lo + s_hi)
    if not s_lo < s < s_hi:
        s = 0.5 * (s_lo + s_hi)
    for _ in range(_MAX_ITER):
        f, dfds = _residual(s, log_ratio, chihat0, chihat1, D, A)
        if f > 0.0:
            s_lo = s
        else:
            s_hi = s
        step = f / dfds
        s_new = s - step
        if not s_lo < s_new < s_hi:  # Newton left the bracket: bisect instead
            s_new = 0.5 * (s_lo + s_hi)
        if abs(s_new - s) < _S_TOL * max(1.0, abs(s)):
            s = s_new
            break
        s = s_new
    f, dfds = _residual(s, log_ratio, chihat0, chihat1, D, A)
    delta = math.exp(s)
    chi = chihat0 + delta
    # F(chi_hat; L) = 0 with L = ln q0 - ln q: d chi_hat / d ln q = (dF/dL)/(dF/dchi) = 1/(dF/dchi)... sign:
    # dF/dchi = dfds/delta < 0 and dF/dL = -1, so d chi/d ln q = -(dF/d ln q)/(dF/dchi) = -1/(dF/dchi) > 0
    dchi_dlogq = -delta / dfds
    inv = 1.0 / chi
    return inv, -inv * inv * dchi_dlogq


@register_jitable
def q_of_chihat(chihat, chihat0, chihat1, chihatA, A, q0):
    """Eq (C1) forward: q(chi_hat) (0 for chi_hat <= chihat0)."""
    delta = chihat - chihat0
    if delta <= 0.0:
        return 0.0
    alpha = chihat1 / delta * math.exp(-3.0 * delta / (chihatA - chihat0))
    return q0 * math.exp(-A / chihat - alpha)
