"""Test problems for the compiled Radau IIA integrator (model ids 90-93).

Each problem is four plain functions ``*_rhs(t, y, th, out)``, ``*_jac(t, y, th, out)``,
``*_event(t, y, th) -> float`` and ``*_guard(t, y, th) -> int`` decorated with
:func:`numba.extending.register_jitable`, so they run as pure Python (tests, scipy
references) and inline into the compiled solver through the test build's dispatch built
from :data:`KERNELS`. They are dimensionless textbook problems; they exist to verify the
integrator against closed forms and independent references, not to model friction, so they
are not compiled into the package's dispatch: tests/integrate/radau_testbuild.py compiles a copy of the
integrator whose dispatch holds them.

Ids (:data:`KERNELS`):
  90  van der Pol, y'' = mu (1 - y^2) y' - y as a first-order system; th = [mu].
      Stiff for mu = 1e3 (relaxation oscillation, period ~ (3 - 2 ln 2) mu ~ 1615 for mu = 1e3).
      Event g = y[0].
  91  Robertson chemical kinetics; th = [k1, k2, k3, level] with the classical rates
      k1 = 0.04, k2 = 3e7, k3 = 1e4 (Hairer & Wanner II, §IV.1, eq. (1.3)). Event g = y[0] - level.
  92  linear stiff system with a closed form (:func:`linear_exact`); th = [a, omega, lam]:
      a damped rotation (y0, y1) driving a stiff relaxation y2' = -lam (y2 - y0).
      Event g = y[0], whose zeros are known in closed form (:func:`linear_event_times`).
  93  fault injection for robustness tests, y' = y + (jump if t >= t_jump else 0) (n = 1);
      th = [t_nan, y_guard, level, t_jump, jump]: the RHS and Jacobian return NaN for
      t >= t_nan, the guard trips for y[0] > y_guard, event g = y[0] - level; a huge ``jump``
      makes the error test fail at t_jump for every representable step (STEP_TOO_SMALL).
"""

import math

import numpy as np
from numba.extending import register_jitable


# ---------------------------------------------------------------- 90: van der Pol
@register_jitable
def vdp_rhs(t, y, th, out):
    mu = th[0]
    out[0] = y[1]
    out[1] = mu * (1.0 - y[0] * y[0]) * y[1] - y[0]


@register_jitable
def vdp_jac(t, y, th, out):
    mu = th[0]
    out[0, 0] = 0.0
    out[0, 1] = 1.0
    out[1, 0] = -2.0 * mu * y[0] * y[1] - 1.0
    out[1, 1] = mu * (1.0 - y[0] * y[0])


@register_jitable
def vdp_event(t, y, th):
    return y[0]


@register_jitable
def vdp_guard(t, y, th):
    return 0


# ---------------------------------------------------------------- 91: Robertson
@register_jitable
def robertson_rhs(t, y, th, out):
    k1, k2, k3 = th[0], th[1], th[2]
    r1 = k1 * y[0]
    r2 = k2 * y[1] * y[1]
    r3 = k3 * y[1] * y[2]
    out[0] = -r1 + r3
    out[1] = r1 - r3 - r2
    out[2] = r2


@register_jitable
def robertson_jac(t, y, th, out):
    k1, k2, k3 = th[0], th[1], th[2]
    out[0, 0] = -k1
    out[0, 1] = k3 * y[2]
    out[0, 2] = k3 * y[1]
    out[1, 0] = k1
    out[1, 1] = -k3 * y[2] - 2.0 * k2 * y[1]
    out[1, 2] = -k3 * y[1]
    out[2, 0] = 0.0
    out[2, 1] = 2.0 * k2 * y[1]
    out[2, 2] = 0.0


@register_jitable
def robertson_event(t, y, th):
    return y[0] - th[3]


@register_jitable
def robertson_guard(t, y, th):
    return 0


# ---------------------------------------------------------------- 92: linear stiff system
@register_jitable
def linear_rhs(t, y, th, out):
    a, om, lam = th[0], th[1], th[2]
    out[0] = -a * y[0] - om * y[1]
    out[1] = om * y[0] - a * y[1]
    out[2] = -lam * (y[2] - y[0])


@register_jitable
def linear_jac(t, y, th, out):
    a, om, lam = th[0], th[1], th[2]
    out[0, 0] = -a
    out[0, 1] = -om
    out[0, 2] = 0.0
    out[1, 0] = om
    out[1, 1] = -a
    out[1, 2] = 0.0
    out[2, 0] = lam
    out[2, 1] = 0.0
    out[2, 2] = -lam


@register_jitable
def linear_event(t, y, th):
    return y[0]


@register_jitable
def linear_guard(t, y, th):
    return 0


def linear_exact(t, y0, th):
    """Closed-form solution of problem 92 at times ``t`` (array), from ``y0`` at t = 0.

    With s = -a + i omega and z0 = y0[0] + i y0[1]: y0 + i y1 = z0 exp(s t) and
    y2 = Re(lam z0 exp(s t) / (s + lam)) + (y0[2] - Re(lam z0 / (s + lam))) exp(-lam t).
    Returns an array of shape (len(t), 3).
    """
    a, om, lam = float(th[0]), float(th[1]), float(th[2])
    t = np.atleast_1d(np.asarray(t, dtype=float))
    s = complex(-a, om)
    z0 = complex(y0[0], y0[1])
    z = z0 * np.exp(s * t)
    p = lam * z0 / (s + lam)
    y2 = (p * np.exp(s * t)).real + (y0[2] - p.real) * np.exp(-lam * t)
    return np.column_stack([z.real, z.imag, y2])


def linear_event_times(t_end, y0, th):
    """Zeros of g = y[0] of problem 92 in (0, t_end] and their directions (+1 up, -1 down).

    y[0] = |z0| exp(-a t) cos(omega t + phi) with phi = arg(z0), so the zeros are
    t_k = (pi/2 - phi + k pi) / omega; the direction is the sign of -sin(omega t_k + phi).
    """
    om = float(th[1])
    phi = math.atan2(y0[1], y0[0])
    k0 = math.ceil((phi - math.pi / 2) / math.pi)
    times, dirs = [], []
    k = k0
    while True:
        tk = (math.pi / 2 - phi + k * math.pi) / om
        if tk > t_end:
            break
        if tk > 0:
            times.append(tk)
            dirs.append(1 if -math.sin(om * tk + phi) > 0 else -1)
        k += 1
    return np.array(times), np.array(dirs, dtype=np.int64)


# ---------------------------------------------------------------- 93: fault injection
@register_jitable
def faulty_rhs(t, y, th, out):
    jump = th[4] if t >= th[3] else 0.0
    out[0] = y[0] + jump if t < th[0] else np.nan


@register_jitable
def faulty_jac(t, y, th, out):
    out[0, 0] = 1.0 if t < th[0] else np.nan


@register_jitable
def faulty_event(t, y, th):
    return y[0] - th[2]


@register_jitable
def faulty_guard(t, y, th):
    return 1 if y[0] > th[1] else 0


def python_functions(rhs, jac, th, n):
    """scipy-style ``f(t, y)`` and ``jac(t, y)`` calling the kernels ``rhs`` / ``jac`` as pure Python.

    Used for the scipy references and benchmarks (same model code, interpreted).
    """
    th = np.asarray(th, dtype=float)

    def f(t, y):
        out = np.empty(n)
        rhs(t, y, th, out)
        return out

    def j(t, y):
        out = np.empty((n, n))
        jac(t, y, th, out)
        return out

    return f, j


#: model id -> (rhs, jac, event, guard), the ids of the module docstring (the compiled
#: dispatch, ``stzlab.integrate.radau.dispatch``, is built from this table)
VDP, ROBERTSON, LINEAR, FAULTY = 90, 91, 92, 93
KERNELS = {
    VDP: (vdp_rhs, vdp_jac, vdp_event, vdp_guard),
    ROBERTSON: (robertson_rhs, robertson_jac, robertson_event, robertson_guard),
    LINEAR: (linear_rhs, linear_jac, linear_event, linear_guard),
    FAULTY: (faulty_rhs, faulty_jac, faulty_event, faulty_guard),
}
