"""Drops at the loading steps of a record: a step of the load-point velocity
(:mod:`.velocity_changes`) or of the normal stress (:mod:`.segments`) makes the friction
respond (the rate-and-state direct effect and its evolution over a few Dc, the shear stress
following a normal-stress change); a drop there is that response, not a slip event, unless it
is as large as the record's slip events. The plain catalogue leaves such artefacts out and
names them in one warning (docs/events.md §Loading steps). Units: s, MPa, µm, µm/s.
"""

import math
from dataclasses import dataclass

import numpy as np

from . import definitions as D
from . import segments, velocity_changes

#: a rate-and-state step response changes friction by at most a |ln(v2/v1)| (direct effect,
#: step down) or b |ln(v2/v1)| (evolution, step up), and lab gouges have a, b <= 0.03: a drop
#: at a velocity step whose friction drop is within RSF_BOUND |ln(v2/v1)| is that response
RSF_BOUND = 0.03
#: without friction (no mu, no normal stress) the bound is on the relative stress drop,
#: friction taken as this typical lab value (RSF_BOUND / 0.6 per unit of |ln(v2/v1)|)
TYPICAL_FRICTION = 0.6
#: a drop at a step is also its artefact when its friction drop is below this fraction of the
#: median friction drop of the record's events away from steps (not like its slip events)
EVENT_FRACTION = 0.5
#: the normal-stress column is searched for steps on every k-th row, at most this many rows
NORMAL_ROWS = 200_000


@dataclass(frozen=True)
class LoadingStep:
    """One step of a control: ``control`` ("load-point velocity" or "normal stress"),
    ``t_step`` [s], the window [s] before and after it in which a drop is the step's, and
    ``ln_ratio``: |ln(v2/v1)| of a velocity step (0 for a normal-stress step)."""

    control: str
    t_step: float
    before: float
    after: float
    ln_ratio: float


def loading_steps(store, smooth):
    """The :class:`LoadingStep` of a column store: its load-point velocity steps (from
    ``lp_disp``: ``smooth`` plus twice the change time's resolution before, TRANSIENT_SLIP of
    travel after) and its normal-stress steps (``segments.plateaus``: the step's interval,
    ``smooth`` before and TRANSIENT_SLIP of travel at the load-point velocity after)."""
    out = []
    if "lp_disp" in store.names and not _one_velocity(store):
        found, interval = velocity_changes.store_transients(store)
        for s in found:
            ratio = abs(math.log(s.v_after / s.v_before)) if s.v_after > 0 and s.v_before > 0 else math.inf
            out.append(LoadingStep("load-point velocity", s.t_step, smooth + 2 * interval, s.t_end - s.t_step, ratio))
    if "normal_stress" in store.names and not _one_level(store, "normal_stress"):
        names = ("time", "normal_stress") + (("lp_disp",) if "lp_disp" in store.names else ())
        cols, _ = velocity_changes.every_kth(store, names, NORMAL_ROWS)  # one read: the speed's lp_disp too
        t, sn = (c.astype(float) for c in cols[:2])
        good = np.isfinite(t) & np.isfinite(sn)
        if good.sum() >= 3 and np.ptp(sn[good]) > 0:
            _, steps = segments.plateaus(t[good], sn[good])
            speed = _speed(t, cols[2].astype(float)) if steps and len(cols) > 2 else None
            for a, b in steps:
                v = speed(a) if speed else 0.0
                travel = velocity_changes.TRANSIENT_SLIP / v if v > velocity_changes.HOLD_VELOCITY else 0.0
                out.append(LoadingStep("normal stress", a, smooth, b - a + travel, 0.0))
    return out


#: row-group load-point velocities (from the file's statistics) within this ratio of each other
#: rule a velocity step out (velocity_changes finds changes of 1.5x and more)
ONE_VELOCITY_RATIO = 1.2


def _one_level(store, name):
    """True when the file's column statistics (``store.group_ranges``) show column ``name``
    within segments.STEP_FRACTION of its level over the whole record: no step (plateaus'
    threshold is at least that), and the column need not be read."""
    ranges = store.group_ranges(name) if hasattr(store, "group_ranges") else None
    if ranges is None or not np.isfinite(ranges).all():
        return False
    lo, hi = float(ranges[:, 0].min()), float(ranges[:, 1].max())
    return lo * hi > 0 and hi - lo <= segments.STEP_FRACTION * min(abs(lo), abs(hi))


def _one_velocity(store):
    """True when the statistics of every row group (at least 3) give load-point velocities,
    (lp_disp max - min) / (time max - min), all positive and within ONE_VELOCITY_RATIO of each
    other: no velocity step, and time and lp_disp need not be read."""
    get = getattr(store, "group_ranges", None)
    t, lp = (get("time"), get("lp_disp")) if get else (None, None)
    if t is None or lp is None or len(t) < 3:
        return False
    with np.errstate(divide="ignore", invalid="ignore"):
        v = (lp[:, 1] - lp[:, 0]) / (t[:, 1] - t[:, 0])
    return bool(np.isfinite(v).all() and v.min() > 0 and v.max() <= ONE_VELOCITY_RATIO * v.min())


def _speed(t, lp):
    """The load-point velocity [µm/s] at a time [s] from time [s] and lp_disp [µm] on every
    k-th row: the lp_disp slope over the 5 s around it."""
    good = np.isfinite(t) & np.isfinite(lp)
    t, lp = t[good], lp[good]

    def at(x):
        if t.size < 2:
            return 0.0
        lo, hi = max(x - 5.0, t[0]), min(x + 5.0, t[-1])
        return (np.interp(hi, t, lp) - np.interp(lo, t, lp)) / (hi - lo) if hi > lo else 0.0

    return at


def friction_drops(plan, ev):
    """Each event's friction drop [-] as the catalogue's mu_drop (``definitions``), or without
    friction its relative stress drop times TYPICAL_FRICTION."""
    if plan.friction is not None:
        mu_peak = D.friction_at(ev.peak, ev.local["mu_before"], ev.local["tau_before"])
        mu_trough = D.friction_at(ev.trough, ev.local["mu_after"], ev.local["tau_after"])
        return np.asarray(D.friction_drop(mu_peak, mu_trough), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return TYPICAL_FRICTION * (ev.peak - ev.trough) / np.abs(ev.peak)


def artefacts(steps, t_on, t_end, drops):
    """(mask of the events that are step artefacts, the control each one's step moved): an
    event whose onset or end is in a step's window (``velocity_changes.boundary_artefacts``)
    is an artefact when its friction drop (``drops``) is below EVENT_FRACTION of the median of
    the events in no step's window, or, at a velocity step, within RSF_BOUND |ln(v2/v1)|."""
    near = np.zeros((len(steps), t_on.size), dtype=bool)
    for i, s in enumerate(steps):
        near[i] = velocity_changes.boundary_artefacts(t_on, t_end, [s.t_step], s.before, s.after)
    away = ~near.any(axis=0)
    typical = float(np.nanmedian(drops[away])) if np.isfinite(drops[away]).any() else math.nan
    small = drops < EVENT_FRACTION * typical if math.isfinite(typical) else np.zeros(t_on.size, dtype=bool)
    bound = np.array([RSF_BOUND * s.ln_ratio for s in steps]).reshape(-1, 1)
    with np.errstate(invalid="ignore"):
        out = near & (small | ~(drops > bound))  # NaN friction drop: as the step's response
    controls = [next((steps[i].control for i in np.flatnonzero(out[:, j])), "") for j in range(t_on.size)]
    return out.any(axis=0), controls


def warning(onsets, controls, shown=5):
    """The one warning line naming the drops left out at loading steps, by the control that
    stepped (lists of onsets [s] and controls)."""
    if not len(onsets):
        return []
    parts = []
    for control in ("load-point velocity", "normal stress"):
        ts = [t for t, c in zip(onsets, controls) if c == control]
        if ts:
            each = ", ".join(f"{t:.1f}" for t in ts[:shown]) + (", ..." if len(ts) > shown else "")
            parts.append(f"{control.replace('normal stress', 'normal-stress')} steps (t = {each} s)")
    return [
        f"{len(onsets)} drop(s) at {' and '.join(parts)} are not slip events: left out of the catalogue "
        f"(onset or end within {velocity_changes.TRANSIENT_SLIP:g} µm of load-point travel after a step, "
        f"a friction drop below {EVENT_FRACTION:g} x the median of the other events or, at a velocity step, "
        f"within {RSF_BOUND:g} ln(v2/v1))"
    ]
