"""Integration of the friction models under a loading history: :func:`simulate`.

``simulate(params, loading)`` integrates segment by segment (restarting cleanly at every
velocity or normal-stress discontinuity) with an implicit adaptive method and the
model's analytic Jacobian, locates slip events (the model's slip-rate indicator crossing
the imposed rate), samples the solution at requested times and returns an immutable
:class:`Simulation` that reports failure instead of returning garbage.

The model is chosen by the type of ``params`` (``STZParams`` -> ``model.stz.SPEC``; other
models register theirs in ``MODELS``); the method by name from the backend registry
(:mod:`stzlab.integrate.backends`: "radau5" compiled, the default; scipy's "Radau", "BDF",
"LSODA").
"""

import math
import os
import time as _time
import warnings
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pandas as pd

from .. import units
from ..errors import ParameterError, SolverError
from ..loading import Loading
from ..model import rsf, stz
from ..model.params import STZParams
from ..recordmeta import RecordMeta, with_record_meta
from .backends import DEFAULT_METHOD, backend
from .contract import Status
from .crossings import pair_crossings
from .radau.segment import rates

LOOSEST_TRUSTED_RTOL = 1e-5  # looser: wrong event counts for every method (reports/work_precision.md)
DEFAULT_RTOL = 1e-8  # from reports/work_precision.md (model.md §7)
#: params type -> ModelSpec
MODELS = {STZParams: stz.SPEC, rsf.RSFParams: rsf.SPEC}


def model_spec(params):
    """The ModelSpec for a parameter object (by its type)."""
    for kind, spec in MODELS.items():
        if isinstance(params, kind):
            return spec
    raise ParameterError(f"no model registered for parameters of type {type(params).__name__}")


@dataclass(frozen=True)
class Simulation:
    """Immutable result of :func:`simulate`: output times, states, rates and the events.

    ``table()`` gives the run as a lab-unit DataFrame, ``events`` the model-native slip
    events, ``raise_for_status()`` raises SolverError when the run failed. Arrays are
    read-only.

    Attributes
    ----------
    t : numpy.ndarray
        Output times [s].
    y : numpy.ndarray
        States at ``t``, one column per ``spec.state_names`` (STZ: mu [-], chi [-], s_pl [m]).
    rate : numpy.ndarray
        The slip-rate indicator (STZ: gdot_pl [1/s]).
    normal_stress, lp_disp : numpy.ndarray
        Normal stress [MPa] and load-point displacement [µm] at ``t`` (properties; the
        fields ``normal_stress_si`` [Pa] and ``lp_disp_si`` [m] are what the model's
        ``table`` reads).
    crossings : numpy.ndarray
        Rows (time [s], +1 up / -1 down) of the rate through the imposed rate.
    crossing_peaks : numpy.ndarray
        Peak rate since the previous crossing over the imposed rate (down-crossings; NaN
        for up-crossings).
    crossing_states : numpy.ndarray
        The state at each crossing (STZ: mu is extremal there, dmu/dt = 0: the up-crossing
        is the peak friction, the down-crossing the trough).
    status : Status
        :class:`~stzlab.integrate.contract.Status`: SUCCESS, or why the run stopped, with
        ``message`` saying it for the user.
    stats : dict
        Step and evaluation counts.
    wall_time : float
        Wall time of the run [s].
    """

    t: np.ndarray
    y: np.ndarray
    rate: np.ndarray
    normal_stress_si: np.ndarray
    lp_disp_si: np.ndarray
    crossings: np.ndarray
    crossing_peaks: np.ndarray
    crossing_states: np.ndarray
    status: Status
    message: str
    method: str
    rtol: float
    stats: dict = field(default_factory=dict)
    wall_time: float = 0.0
    params: object = None
    loading: Loading = None

    @property
    def spec(self):
        return model_spec(self.params)

    @property
    def ok(self):
        """True when the integration reached the end of the loading history."""
        return self.status == Status.SUCCESS

    @property
    def normal_stress(self):
        """Normal stress at ``t`` [MPa]."""
        return units.pa_to_mpa(self.normal_stress_si)

    @property
    def lp_disp(self):
        """Load-point displacement at ``t`` [µm]."""
        return units.m_to_um(self.lp_disp_si)

    @property
    def gdot_pl(self):
        """STZ plastic shear rate [1/s] (alias of ``rate``)."""
        return self.rate

    def raise_for_status(self):
        """Raise SolverError when the run failed: where it stopped, the loading asked, the
        solver's reason and what to try."""
        if self.ok:
            return self
        t_end = self.t[-1] if len(self.t) else 0.0
        asked = ""
        if self.loading is not None:
            segs = self.loading.segments
            v = _span_text([s.velocity for s in segs])
            p = _span_text([s.normal_stress for s in segs])
            asked = f" of the {self.loading.duration:g} s asked (velocity {v} µm/s, normal stress {p} MPa)"
        if self.status == Status.MAX_STEPS:
            hint = "the run needs more steps than allowed: shorten it or split it into several runs"
        elif self.status == Status.STEP_TOO_SMALL:
            hint = (
                f"at t={t_end:.3g} s float64 resolves steps of {10 * math.ulp(t_end):.2g} s at best, coarser "
                f"than this state needs: split the run into shorter ones, or lower the velocity"
            )
        else:
            hint = "try another method (Radau, BDF), a tighter rtol, a lower velocity or a shorter run"
        raise SolverError(f"{self.method} stopped at t={t_end:.6g} s{asked}: {self.message}; {hint}")

    @property
    def events(self):
        """Model-native slip events (:func:`stzlab.integrate.crossings.pair_crossings` of the recorded
        crossings): onset (rate crosses up through the imposed rate), end (crosses back down),
        duration [s], peak rate over imposed rate, the states at both crossings and, named
        ``<column>_onset`` and ``<column>_end``, the table's other columns there
        (:meth:`crossing_table`: layer_thickness [µm], shear_stress [MPa], ...)."""
        names, states = self.spec.state_names, self.crossing_states
        inner = ()
        if self.loading is not None:
            inner = self.loading.boundaries[1:-1]
            extra = {k: v for k, v in self.crossing_table().items() if k != "time" and k not in names}
            names = tuple(names) + tuple(extra)
            states = np.column_stack([states, *extra.values()]) if extra else states
        return pair_crossings(self.crossings, self.crossing_peaks, states, names, boundaries=inner)

    def crossing_table(self):
        """{canonical column: array} in lab units, as :meth:`table` has them, at each recorded
        rate crossing: the model's table function of the states there, so an event's values
        at its onset and end are exact, not sampled."""
        t = np.ascontiguousarray(self.crossings[:, 0])
        y = np.ascontiguousarray(self.crossing_states)
        at = SimpleNamespace(
            t=t,
            y=y,
            params=self.params,
            rate=_rates(self.spec, self.params, self.loading, t, y),
            normal_stress_si=self.loading.normal_stress_at_si(t),
            lp_disp_si=self.loading.lp_disp_at_si(t),
        )
        return self.spec.table(at)

    def table(self):
        """The canonical output table in lab units (one row per output time)."""
        df = pd.DataFrame(self.spec.table(self))
        source = f"stzlab simulate ({self.spec.name}, {self.method}, rtol={self.rtol:g})"
        return with_record_meta(df, RecordMeta(units={c: units.unit_of(c) for c in df.columns}, source=source))


def _span_text(values):
    """'5' or '2-20': the range of a loading quantity, for messages."""
    lo, hi = min(values), max(values)
    return f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"


def _freeze(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


#: bytes held per output row while a run is assembled (states, table columns, copies), an
#: upper estimate used to refuse an output that cannot fit before allocating it
BYTES_PER_ROW = 512


def max_output_rows():
    """Output rows that fit in half the memory available now (all of it when unknown: 2**40 B)."""
    try:
        avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        avail = 2**40
    return avail / 2 / BYTES_PER_ROW


def output_times(loading, dt):
    """Uniform output times k*dt within [0, duration] (the end included), or None for adaptive."""
    if dt is None:
        return None
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ParameterError(f"output interval dt={dt!r} s must be a positive number")
    rows = loading.duration / dt + 1
    limit = max_output_rows()
    if not rows <= limit:
        raise ParameterError(
            f"a {loading.duration:g} s run at dt={dt:g} s has {rows:.3g} output rows; at most "
            f"{limit:.3g} fit in the available memory: raise dt or shorten the run"
        )
    n = int(math.floor(loading.duration / dt + 1e-9))
    t = np.arange(n + 1) * dt
    if loading.duration - t[-1] > 1e-9 * min(dt, loading.duration):  # the end is always an output time
        t = np.append(t, loading.duration)
    return t


def _output_request(loading, dt, t_eval):
    """Checked output times [s] (None: every accepted step)."""
    if t_eval is None:
        return output_times(loading, dt)
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.size and (np.any(np.diff(t_eval) < 0) or t_eval[0] < 0 or t_eval[-1] > loading.duration * (1 + 1e-12)):
        raise ParameterError("t_eval must be sorted and inside [0, loading duration]")
    return t_eval


def _check_rtol(rtol):
    if not isinstance(rtol, (int, float)) or not 1e-14 <= rtol <= 1e-1:
        raise ParameterError(f"rtol={rtol!r} must be between 1e-14 and 1e-1")
    if rtol > LOOSEST_TRUSTED_RTOL:
        warnings.warn(
            f"rtol={rtol:g} is looser than {LOOSEST_TRUSTED_RTOL:g}: event counts of this stiff system "
            "are unreliable there (reports/work_precision.md)",
            stacklevel=3,
        )


def _segment_output(t_eval, t0, t1, last):
    """The output times of segment [t0, t1]. A time on a segment boundary belongs to the segment
    that starts there (right-continuous, like Loading.segment_index): its row is the state
    after the step."""
    if t_eval is None:
        return None
    lo = np.searchsorted(t_eval, t0, side="left")
    return t_eval[lo : np.searchsorted(t_eval, t1, side="right" if last else "left")]


def simulate(params, loading, *, method=None, rtol=DEFAULT_RTOL, dt=None, t_eval=None, max_steps=5_000_000):
    """Integrate the model selected by ``params`` under ``loading``.

    The model is chosen by the type of ``params`` (``MODELS``); segments are integrated one
    after another, restarting at every discontinuity of the loading.

    Parameters
    ----------
    params : STZParams or RSFParams
        The model's parameters (SI), or another registered model's.
    loading : Loading
        The loading history (lab-unit constructors; SI inside).
    method : str, optional
        A name in :data:`stzlab.integrate.backends.METHODS`: "radau5" (compiled, the
        default), "Radau", "BDF", "LSODA" (scipy).
    rtol : float
        Relative tolerance (absolute tolerance = rtol * ``spec.atol_scale``).
    dt : float, optional
        Uniform output interval [s].
    t_eval : array_like, optional
        Explicit output times [s]. Neither ``dt`` nor ``t_eval``: output at every accepted
        solver step (adaptive output).
    max_steps : int
        Work limit per segment (steps; scipy: 20x as many right-hand-side evaluations).

    Returns
    -------
    Simulation
        The run, also when it failed (``ok`` False, ``status`` and ``message`` say why;
        ``raise_for_status`` raises SolverError).
    """
    spec = model_spec(params)
    method = method or DEFAULT_METHOD
    integrate = backend(method)
    _check_rtol(rtol)
    if not isinstance(loading, Loading):
        raise ParameterError(f"loading must be a Loading, got {type(loading).__name__}")
    t_eval = _output_request(loading, dt, t_eval)
    start = _time.perf_counter()
    run = _run_segments(spec, params, loading, integrate, rtol, t_eval, max_steps)
    t, Y = run.t, run.y
    return Simulation(
        t=_freeze(t),
        y=_freeze(Y),
        rate=_freeze(_rates(spec, params, loading, t, Y)),
        normal_stress_si=_freeze(loading.normal_stress_at_si(t)),
        lp_disp_si=_freeze(loading.lp_disp_at_si(t)),
        crossings=_freeze(run.crossings),
        crossing_peaks=_freeze(run.crossing_peaks),
        crossing_states=_freeze(run.crossing_states),
        status=run.status,
        message=run.message,
        method=method,
        rtol=float(rtol),
        stats=run.stats,
        wall_time=_time.perf_counter() - start,
        params=params,
        loading=loading,
    )


@dataclass(frozen=True)
class _Segments:
    """The loading's segments integrated one after another (:func:`_run_segments`): the output
    times [s] and states (SI) joined, the rate crossings, their peaks (over the imposed rate)
    and states, the solver's counts, and the status of the first segment that failed."""

    t: np.ndarray
    y: np.ndarray
    crossings: np.ndarray
    crossing_peaks: np.ndarray
    crossing_states: np.ndarray
    stats: dict
    status: Status
    message: str


def _run_segments(spec, params, loading, integrate, rtol, t_eval, max_steps):
    """Integrate every segment of ``loading`` with backend ``integrate``, restarting at each
    discontinuity (the state carried over, ``spec.transfer`` at a change of normal stress),
    and stop at the first segment that fails."""
    y = np.asarray(spec.initial_state(params, loading), dtype=float)
    bounds = loading.boundaries
    ts, ys, crossings, peaks, cstates = [], [], [], [], []
    stats = {"nsteps": 0, "nfev": 0, "njev": 0, "nlu": 0}
    status, message = Status.SUCCESS, "success"
    p_prev = None
    for i, seg in enumerate(loading.segments):
        if p_prev is not None and seg.normal_stress_si != p_prev:
            y = spec.transfer(y, p_prev, seg.normal_stress_si)
        p_prev = seg.normal_stress_si
        t0, t1 = bounds[i], bounds[i + 1]
        last = i == len(loading.segments) - 1
        th = spec.pack(params, seg.normal_stress_si, seg.velocity_si)
        res = integrate(spec, th, t0, t1, y, rtol, _segment_output(t_eval, t0, t1, last), max_steps)
        for k in stats:
            stats[k] += res.stats.get(k, 0)
        seg_t, seg_y = res.t, res.y
        if t_eval is None and not last and res.status == Status.SUCCESS and len(seg_t) and seg_t[-1] == t1:
            seg_t, seg_y = seg_t[:-1], seg_y[:-1]  # the next segment's first row is this time
        ts.append(seg_t)
        ys.append(seg_y)
        imposed = spec.imposed(th)
        if imposed > 0:
            crossings.append(res.crossings)
            peaks.append(res.peaks / imposed)
            cstates.append(res.crossing_states)
        y = res.y_last
        if res.status != Status.SUCCESS:
            status, message = Status(res.status), f"segment {i} (t={t0:g}-{t1:g} s): {res.message}"
            break
    return _Segments(
        t=np.concatenate(ts) if ts else np.zeros(0),
        y=np.concatenate(ys) if ys else np.zeros((0, spec.n_state)),
        crossings=np.concatenate(crossings) if crossings else np.zeros((0, 2)),
        crossing_peaks=np.concatenate(peaks) if peaks else np.zeros(0),
        crossing_states=np.concatenate(cstates) if cstates else np.zeros((0, spec.n_state)),
        stats=stats,
        status=status,
        message=message,
    )


def _rates(spec, params, loading, t, Y):
    """The rate indicator at output states (it depends on the segment through th)."""
    g = np.empty(len(t))
    idx = loading.segment_index(t)
    for i in np.unique(idx):
        seg = loading.segments[i]
        th = spec.pack(params, seg.normal_stress_si, seg.velocity_si)
        sel = np.nonzero(idx == i)[0]
        g[sel] = rates(spec.model_id, th, spec.imposed(th), np.ascontiguousarray(Y[sel]))
    return g
