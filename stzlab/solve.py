"""Integration of the friction models under a loading history.

``simulate(params, loading)`` integrates segment by segment (restarting cleanly at every
velocity or normal-stress discontinuity) with an implicit adaptive method and the
model's analytic Jacobian, locates slip events (gdot_pl crossing the imposed shear rate),
samples the solution at requested times and returns an immutable :class:`Simulation`
that reports failure instead of returning garbage.

Methods: ``"Radau"``, ``"BDF"``, ``"LSODA"`` (scipy.integrate.solve_ivp with the
pure-Python right-hand side); the compiled ``"radau5"`` fast path is added in
``stzlab._radau`` (see docs/architecture.md).
"""

import functools
import math
import time as _time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from . import units
from .errors import ParameterError, SolverError
from .loading import Loading
from .model import stz
from .params import STZParams

SCIPY_METHODS = ("Radau", "BDF", "LSODA")
DEFAULT_RTOL = 1e-8
#: absolute tolerance per state = rtol * scale (mu [-], chi [-], s_pl [m]), model.md §7
ATOL_SCALE = np.array([1e-3, 1e-3, 1e-9])
#: a crossing pair counts as a slip event when the peak plastic rate exceeds this multiple
#: of the imposed rate (model.md §8); smaller excursions are creep oscillations
SLIP_FACTOR = 2.0

STATUS_MESSAGES = {0: "success", -1: "integration failed", -3: "state left the physical range"}


@dataclass(frozen=True)
class Simulation:
    """Immutable result of :func:`simulate`.

    ``crossing_peaks`` holds, for each down-crossing, the peak gdot_pl since the previous
    crossing divided by the imposed rate (NaN for up-crossings).

    Arrays are read-only. ``t`` [s]; ``y`` states (mu [-], chi [-], s_pl [m]) at ``t``;
    ``gdot_pl`` [1/s]; ``normal_stress`` [Pa]; ``lp_disp`` [m]; ``crossings`` (time [s],
    direction +1/-1) of gdot_pl through the imposed rate; ``status`` 0 on success,
    negative on failure with ``message`` saying why; ``stats`` step and evaluation counts.
    """

    t: np.ndarray
    y: np.ndarray
    gdot_pl: np.ndarray
    normal_stress: np.ndarray
    lp_disp: np.ndarray
    crossings: np.ndarray
    crossing_peaks: np.ndarray
    status: int
    message: str
    method: str
    rtol: float
    stats: dict = field(default_factory=dict)
    wall_time: float = 0.0
    params: STZParams = None
    loading: Loading = None

    @property
    def ok(self):
        """True when the integration reached the end of the loading history."""
        return self.status == 0

    def raise_for_status(self):
        """Raise SolverError with the solver's reason when the run failed."""
        if not self.ok:
            raise SolverError(f"{self.method} failed at t={self.t[-1] if len(self.t) else 0:.6g} s: {self.message}")
        return self

    @property
    def events(self):
        """Model-native slip events: onset (gdot_pl crosses up through the imposed rate),
        end (crosses back down), duration [s] and the peak gdot_pl over the imposed rate;
        pairs whose peak ratio is below SLIP_FACTOR are creep oscillations, not events (model.md §8)."""
        return _pair_crossings(self.crossings, self.crossing_peaks)

    def table(self):
        """The canonical output table in lab units (one row per output time)."""
        p = self.params
        mu, chi, s_pl = self.y[:, 0], self.y[:, 1], self.y[:, 2]
        df = pd.DataFrame(
            {
                "time": self.t,
                "mu": mu,
                "chi": chi,
                "gdot_pl": self.gdot_pl,
                "shear_stress": units.pa_to_mpa(mu * self.normal_stress),
                "normal_stress": units.pa_to_mpa(self.normal_stress),
                "lp_disp": units.m_to_um(self.lp_disp),
                "layer_thickness": units.m_to_um(stz.layer_thickness(chi, p.h0, p.h1)),
                "slip": units.m_to_um(s_pl),
            }
        )
        df.attrs["units"] = {c: units.unit_of(c) for c in df.columns}
        df.attrs["source"] = f"stzlab simulate ({self.method}, rtol={self.rtol:g})"
        return df


def _pair_crossings(crossings, peaks):
    rows = []
    onset = None
    for (t, direction), peak in zip(crossings, peaks):
        if direction > 0:
            onset = t
        elif onset is not None:
            if peak >= SLIP_FACTOR:
                rows.append((onset, t, t - onset, peak))
            onset = None
    return pd.DataFrame(rows, columns=["t_onset", "t_end", "duration", "peak_rate_ratio"])


def _freeze(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def output_times(loading, dt):
    """Uniform output times k*dt within [0, duration] (the end included), or None for adaptive."""
    if dt is None:
        return None
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ParameterError(f"output interval dt={dt!r} s must be a positive number")
    n = int(math.floor(loading.duration / dt + 1e-9))
    t = np.arange(n + 1) * dt
    if loading.duration - t[-1] > 1e-9 * dt:
        t = np.append(t, loading.duration)
    return t


def transfer_state(y, p_old, p_new):
    """State after a normal-stress step p_old -> p_new [Pa]: shear stress continuous
    (mu scaled by p_old/p_new), chi and s_pl continuous (model.md §4)."""
    y = np.array(y, dtype=float)
    y[0] *= p_old / p_new
    return y


def simulate(params, loading, *, method="Radau", rtol=DEFAULT_RTOL, dt=None, t_eval=None, max_steps=5_000_000):
    """Integrate the STZ model under ``loading``.

    params: STZParams. loading: Loading (SI). method: "Radau", "BDF", "LSODA" (scipy) or
    "radau5" (compiled). rtol: relative tolerance (absolute tolerance = rtol * ATOL_SCALE).
    dt: uniform output interval [s]; t_eval: explicit output times [s]; neither = output
    at every accepted solver step (adaptive output). Returns a :class:`Simulation`.
    """
    if not isinstance(params, STZParams):
        raise ParameterError(f"params must be STZParams, got {type(params).__name__}")
    if not (isinstance(rtol, float) or isinstance(rtol, int)) or not 1e-14 <= rtol <= 1e-1:
        raise ParameterError(f"rtol={rtol!r} must be between 1e-14 and 1e-1")
    if t_eval is None:
        t_eval = output_times(loading, dt)
    else:
        t_eval = np.asarray(t_eval, dtype=float)
        if np.any(np.diff(t_eval) < 0) or t_eval[0] < 0 or t_eval[-1] > loading.duration * (1 + 1e-12):
            raise ParameterError("t_eval must be sorted and inside [0, loading duration]")
    if method in SCIPY_METHODS:
        integrate = functools.partial(_scipy_segment, method)
    elif method == "radau5":
        from ._fast import integrate_segment as integrate
    else:
        raise ParameterError(f"unknown method {method!r}; use radau5, Radau, BDF or LSODA")
    start = _time.perf_counter()
    y = np.array([params.mu_init, params.chi_init, 0.0])
    bounds = loading.boundaries
    ts, ys, crossings, peaks = [], [], [], []
    stats = {"nsteps": 0, "nfev": 0, "njev": 0, "nlu": 0}
    status, message = 0, STATUS_MESSAGES[0]
    p_prev = None
    for i, seg in enumerate(loading.segments):
        if p_prev is not None and seg.normal_stress != p_prev:
            y = transfer_state(y, p_prev, seg.normal_stress)
        p_prev = seg.normal_stress
        t0, t1 = bounds[i], bounds[i + 1]
        if t_eval is None:
            seg_out = None
        else:
            lo = np.searchsorted(t_eval, t0, side="left" if i == 0 else "right")
            hi = np.searchsorted(t_eval, t1, side="right")
            seg_out = t_eval[lo:hi]
        th = stz.pack(params, seg.normal_stress, seg.velocity)
        res = integrate(th, t0, t1, y, rtol, seg_out, max_steps)
        for k in stats:
            stats[k] += res["stats"].get(k, 0)
        ts.append(res["t"])
        ys.append(res["y"])
        if seg.velocity > 0:
            crossings.extend(res["crossings"])
            peaks.extend(np.asarray(res["peaks"]) / th[stz.GDOT])
        y = res["y_last"]
        if res["status"] != 0:
            status, message = res["status"], f"segment {i} (t={t0:g}-{t1:g} s): {res['message']}"
            break
    t = np.concatenate(ts) if ts else np.zeros(0)
    Y = np.concatenate(ys) if ys else np.zeros((0, 3))
    pn = loading.normal_stress_at(t)
    g = _plastic_rates(params, loading, t, Y)
    cr = np.array(crossings, dtype=float).reshape(-1, 2)
    return Simulation(
        t=_freeze(t), y=_freeze(Y), gdot_pl=_freeze(g), normal_stress=_freeze(pn),
        lp_disp=_freeze(loading.lp_disp_at(t)), crossings=_freeze(cr),
        crossing_peaks=_freeze(np.array(peaks, dtype=float)), status=status, message=message,
        method=method, rtol=float(rtol), stats=stats, wall_time=_time.perf_counter() - start,
        params=params, loading=loading,
    )


def _plastic_rates(params, loading, t, Y):
    """gdot_pl at output states (it depends on p through tau, so per segment)."""
    g = np.empty(len(t))
    idx = loading.segment_index(t)
    for i in np.unique(idx):
        seg = loading.segments[i]
        th = stz.pack(params, seg.normal_stress, seg.velocity)
        sel = np.nonzero(idx == i)[0]
        g[sel] = [stz.plastic_rate(Y[k, 0], Y[k, 1], th)[0] for k in sel]
    return g


def _scipy_segment(method, th, t0, t1, y0, rtol, t_out, max_steps):
    """One segment with scipy.integrate.solve_ivp; returns the common segment dict."""
    atol = rtol * ATOL_SCALE
    nfev = [0]

    def f(t, y):
        out = np.empty(3)
        stz.rhs(t, y, th, out)
        nfev[0] += 1
        return out

    def J(t, y):
        out = np.empty((3, 3))
        stz.jac(t, y, th, out)
        return out

    def up(t, y):
        return stz.event(t, y, th)

    def down(t, y):
        return stz.event(t, y, th)

    up.direction, down.direction = 1.0, -1.0

    def unphysical(t, y):
        return min(th[stz.MU_MAX] - abs(y[0]), y[1])

    unphysical.terminal = True
    sol = solve_ivp(f, (t0, t1), y0, method=method, rtol=rtol, atol=atol, jac=J,
                    events=[up, down, unphysical], dense_output=True)
    out = {"stats": {"nsteps": len(sol.t) - 1, "nfev": sol.nfev, "njev": sol.njev, "nlu": sol.nlu}}
    # crossing times and the peak rate reached between consecutive crossings (at solver steps)
    out["crossings"] = sorted([(tt, 1.0) for tt in sol.t_events[0]] + [(tt, -1.0) for tt in sol.t_events[1]])
    tc = [c[0] for c in out["crossings"]]
    steps_g = np.array([stz.plastic_rate(sol.y[0, k], sol.y[1, k], th)[0] for k in range(sol.t.size)])
    peaks = []
    for j, (tt, d) in enumerate(out["crossings"]):
        if d < 0:
            prev = tc[j - 1] if j > 0 else t0
            sel = (sol.t >= prev) & (sol.t <= tt)
            peaks.append(float(steps_g[sel].max()) if sel.any() else th[stz.GDOT])
        else:
            peaks.append(float("nan"))
    out["peaks"] = peaks
    if t_out is None:
        out["t"], out["y"] = sol.t, sol.y.T
    else:
        t_out = t_out[t_out <= sol.t[-1]]
        out["t"], out["y"] = t_out, sol.sol(t_out).T if len(t_out) else np.zeros((0, 3))
    out["y_last"] = sol.y[:, -1].copy()
    if sol.t_events[2].size:
        out["status"], out["message"] = -3, (
            f"the state left the physical range (|mu| > {th[stz.MU_MAX]:g} or chi <= 0) at t={sol.t[-1]:.6g} s: "
            "the layer does not yield (plastic rate ~0); is chi_init too small?")
    elif sol.status != 0:
        out["status"], out["message"] = -1, sol.message
    else:
        out["status"], out["message"] = 0, "success"
    return out
