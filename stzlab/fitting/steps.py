"""Velocity-step windows of reduced tables: change-point detection of load-point velocity
changes, row/time selection and :class:`StepWindow` (time [s], lp_disp [µm], mu, nominal
velocities [µm/s] and the times they change). docs/rsf.md §3-4.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import FitError
from ..events.velocity_changes import HOLD_VELOCITY as HOLD
from ..events.velocity_changes import (
    SEARCH_ROWS,
    detect_velocity_changes,  # noqa: F401  (steps.detect_velocity_changes)
)
from ..loading import from_table
from ..units import implausible
from .step_velocities import (  # noqa: F401  (steps.locate_velocity_steps, steps.running_velocity)
    USER,
    check_velocities,
    locate_velocity_steps,
    running_velocity,
)

#: nominal normal stress of the fitted spring-slider [MPa]: RSF friction does not depend on it
NOMINAL_NORMAL_STRESS = 1.0

#: largest |mu| a fit window may hold: beyond it a sample is a glitch or a wrong column
#: (data.plausible warns above 5 when reading)
MAX_FRICTION = 5.0


# --- windows and velocity detection ----------------------------------------------------
@dataclass(frozen=True)
class StepWindow:
    """Data of one fit window and its load-point history.

    t: time [s]; mu: friction [-]; lp_disp: load-point displacement [µm]; velocities:
    load-point velocity of each piece [µm/s]; change_times: times [s] where the velocity
    changes (len(velocities) - 1 of them, inside (t[0], t[-1])); label: where it came from.
    """

    t: np.ndarray
    mu: np.ndarray
    lp_disp: np.ndarray
    velocities: tuple
    change_times: tuple
    label: str = ""

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        for name in ("t", "mu", "lp_disp"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        if not (len(t) == len(self.mu) == len(self.lp_disp)):
            raise FitError(f"window {self.label}: t, mu and lp_disp have different lengths")
        if len(t) < 5:
            raise FitError(f"window {self.label}: {len(t)} data points; need at least 5")
        if not np.all(np.isfinite(self.mu)) or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise FitError(f"window {self.label}: time must increase strictly and mu must be finite")
        if len(self.velocities) != len(self.change_times) + 1:
            raise FitError(
                f"window {self.label}: {len(self.velocities)} velocities need "
                f"{len(self.velocities) - 1} change times, got {len(self.change_times)}"
            )
        if len(self.velocities) < 2:
            raise FitError(
                f"window {self.label}: no velocity change; a velocity-step fit needs a window "
                "that contains at least one step (or give the velocities)"
            )
        if any(not (v >= 0 and math.isfinite(v)) for v in self.velocities) or self.velocities[0] <= 0:
            raise FitError(f"window {self.label}: velocities {self.velocities} µm/s must be >= 0 and the first > 0")
        ct = np.asarray(self.change_times, dtype=float)
        if np.any(ct <= t[0]) or np.any(ct >= t[-1]) or np.any(np.diff(ct) <= 0):
            raise FitError(
                f"window {self.label}: change times {tuple(ct)} s must increase inside ({t[0]:g}, {t[-1]:g}) s"
            )

    def loading(self, normal_stress=NOMINAL_NORMAL_STRESS):
        """The load-point history from t[0] (model time 0) to t[-1] at ``normal_stress`` [MPa]."""
        edges = np.concatenate([[self.t[0]], self.change_times, [self.t[-1]]])
        return from_table(
            durations=np.diff(edges), velocities=self.velocities, normal_stresses=[normal_stress] * len(self.velocities)
        )


def select_rows(table, rows=None, time=None, source=""):
    """The rows of ``table`` in a window: rows=(start, end) counts from 0, end exclusive;
    time=(start, end) [s] inclusive. Exactly one of them."""
    if (rows is None) == (time is None):
        raise FitError("give exactly one window: rows START:END or time START:END")
    n = len(table)
    if rows is not None:
        start, end = rows
        start = 0 if start is None else start
        end = n if end is None else end
        if not 0 <= start < end <= n:
            raise FitError(f"{source}: rows {start}:{end} outside the table (rows 0:{n})")
        return table.iloc[start:end], f"{source} rows {start}:{end}"
    start, end = time
    tt = table["time"].to_numpy(dtype=float)
    start = tt[0] if start is None else start
    end = tt[-1] if end is None else end
    sel = (tt >= start) & (tt <= end)
    if sel.sum() == 0:
        raise FitError(f"{source}: no rows with time in {start:g}:{end:g} s (the table spans {tt[0]:g}-{tt[-1]:g} s)")
    return table.loc[sel], f"{source} time {start:g}:{end:g} s"


def window_from_table(table, rows=None, time=None, velocities=None, source="table", min_ratio=1.5, given_by=USER):
    """A StepWindow from a reduced table (columns time [s], lp_disp [µm], mu).

    The velocity changes are detected from lp_disp; ``velocities`` [µm/s] (one per piece)
    overrides the detected values and fixes the number of changes.
    """
    missing = [c for c in ("time", "lp_disp", "mu") if c not in table.columns]
    if missing:
        raise FitError(
            f"{source}: missing column(s) {', '.join(missing)}; found {', '.join(map(str, table.columns))}; "
            "a fit needs time [s], lp_disp [µm], mu"
        )
    win, label = select_rows(table, rows, time, source)
    t = win["time"].to_numpy(dtype=float)
    lp = win["lp_disp"].to_numpy(dtype=float)
    mu = win["mu"].to_numpy(dtype=float)
    for name, values in (("time", t), ("lp_disp", lp), ("mu", mu)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise FitError(
                f"{label}: row {win.index[bad[0]]}, column {name!r}: {values[bad[0]]} is not a finite "
                f"number ({bad.size} such rows in the window)"
            )
    wild = np.flatnonzero(np.abs(mu) > MAX_FRICTION)
    if wild.size:
        raise FitError(
            f"{label}: row {win.index[wild[0]]}, column 'mu': {mu[wild[0]]:.4g} is not a friction "
            f"coefficient (|mu| > {MAX_FRICTION:g}; {wild.size} such rows in the window)"
        )
    if len(t) < 10:
        raise FitError(f"{label}: {len(t)} usable rows; a fit needs at least 10")
    if velocities is not None:
        velocities = tuple(float(v) for v in velocities)
        if len(velocities) < 2:
            raise FitError(f"{label}: --velocities needs at least two values (before and after a step)")
        measured, changes = detect_velocity_changes(t, lp, n_changes=len(velocities) - 1)
        if len(changes) != len(velocities) - 1:
            raise FitError(f"{label}: could not place {len(velocities) - 1} velocity change(s) in {len(t)} rows")
        check_velocities(label, velocities, measured, (t[0], *changes, t[-1]), given_by)
    else:
        velocities, changes = detect_velocity_changes(t, lp, min_ratio=min_ratio)
        if len(velocities) < 2:
            raise FitError(
                f"{label}: no velocity change in the window (load-point velocity constant at "
                f"{velocities[0]:.4g} µm/s); choose a window containing a step or give --velocities"
            )
    for v in velocities:  # lp_disp in the wrong unit (m or mm in an unlabelled column) would fit nonsense
        why = implausible("velocity", v) if v > 0 else None
        if why:
            raise FitError(
                f"{label}: load-point velocity {why}; is lp_disp in µm? Label its unit in the header "
                "(e.g. Displ(mm), LP_Disp [m]) or convert it"
            )
    return StepWindow(t, mu, lp, velocities, changes, label)


#: finding every step of a record (:func:`find_steps`): rows kept for the change-point search
#: (it is O(rows x changes)), load-point displacement [µm] after a step in its window, fewest
#: rows on either side, lowest loading velocity [µm/s] (below: a hold, not a step)
STEP_SEARCH_ROWS, STEP_POST_SLIP, STEP_MIN_ROWS, HOLD_VELOCITY = SEARCH_ROWS, 1000.0, 20, HOLD


@dataclass(frozen=True)
class VelocityStep:
    """One velocity step found in a record: its number (from 1), time [s], the load-point
    velocities before and after [µm/s], and rows of the table: ``first`` the previous change
    (or the record start; the pre-step record available), ``step`` the first row after the
    change, ``end`` (exclusive) STEP_POST_SLIP µm after it or the next change."""

    number: int
    t_step: float
    v_before: float
    v_after: float
    first: int
    step: int
    end: int


def find_steps(table, post_slip=STEP_POST_SLIP):
    """Every velocity step of ``table`` (time [s], lp_disp [µm]) between two loading velocities
    (no holds): the change points of :func:`detect_velocity_changes` on at most
    STEP_SEARCH_ROWS rows, as :class:`VelocityStep` records, each with at least STEP_MIN_ROWS
    rows on either side (the finder ``stzlab report`` uses, with the whole pre-step record)."""
    t, lp = table["time"].to_numpy(float), table["lp_disp"].to_numpy(float)
    if len(t) < 2 * STEP_MIN_ROWS:
        return []
    stride = max(1, len(t) // STEP_SEARCH_ROWS)
    velocities, changes = detect_velocity_changes(t[::stride], lp[::stride])
    edges = [t[0], *changes, t[-1]]
    out = []
    for i, tc in enumerate(changes):
        vb, va = velocities[i], velocities[i + 1]
        if min(vb, va) < HOLD_VELOCITY:
            continue
        first, step, end = np.searchsorted(t, [edges[i], tc, min(edges[i + 2], tc + post_slip / va)])
        if min(step - first, end - step) >= STEP_MIN_ROWS:
            out.append(VelocityStep(len(out) + 1, float(tc), float(vb), float(va), int(first), int(step), int(end)))
    return out


def window_step(table, rows=None, time=None, velocities=None, source="table"):
    """(rows of ``table`` in the window as a table, the :class:`VelocityStep` of its one
    velocity change) of a window the user chose (``steps.select_rows``), or (None, the
    StepWindow) when the window holds several changes (fitted as one window, without routes)."""
    w = window_from_table(table, rows=rows, time=time, velocities=velocities, source=source)
    if len(w.change_times) != 1:
        return None, w
    sub, _ = select_rows(table, rows, time, source)
    sub = sub.reset_index(drop=True)
    tc = w.change_times[0]
    i = int(np.searchsorted(sub["time"].to_numpy(float), tc))
    return sub, VelocityStep(1, float(tc), w.velocities[0], w.velocities[1], 0, i, len(sub))
