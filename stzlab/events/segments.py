"""Records with steps in a control variable (normal stress): plateaus and per-plateau event
statistics, the paper's Fig. 8 from one stepped experiment.

A step is not an event: events overlapping a step are left out of every plateau and
listed with it; the first events after a step, until one median recurrence of the new
plateau has passed, are its transient and are reported separately. Units: the column's
(normal stress MPa), s, MPa, µm.
"""

import numpy as np

from ..errors import DataError
from .catalogue import CatalogueMeta, with_catalogue_meta
from .signal import noise_level
from .stats import cv, finite_mean, finite_std

STEP_WINDOW = 1.0  # s; a step is a change of the column's 1 s median over 2 s ...
STEP_FRACTION = 0.02  # ... larger than 2 % of its level and 10 noise sigmas
STEP_SIGMAS = 10.0
MIN_PLATEAU = 5.0  # s; shorter stretches between steps are not plateaus

PLATEAU_COLUMNS = (
    "t_start",
    "t_end",
    "n_events",
    "n_transient",
    "recurrence_mean",
    "recurrence_cv",
    "stress_drop_mean",
    "stress_drop_std",
    "thickness_drop_mean",
)


def _window_median(t, y, width):
    """Median of y over [t - width, t] at every sample (evenly strided for long records)."""
    lo = np.searchsorted(t, t - width, side="left")
    step = max(1, t.size // 20000)
    idx = np.arange(0, t.size, step)
    med = np.array([np.median(y[lo[i] : i + 1]) for i in idx])
    return np.interp(np.arange(t.size), idx, med)


def plateaus(time, values):
    """(plateaus, steps) of a stepped column: lists of (t_start, t_end, level) and
    (t_start, t_end) [s]. A sample is in a step where the 1 s trailing median ahead of it
    and behind it differ by more than max(2 % of the level, 10 sigma)."""
    t = np.asarray(time, dtype=float)
    y = np.asarray(values, dtype=float)
    if t.size < 3 or not np.all(np.isfinite(y)):
        raise DataError("segment column must be finite at every row to find its plateaus")
    thr = max(STEP_FRACTION * float(np.median(np.abs(y))), STEP_SIGMAS * noise_level(t, y))
    moving = np.zeros(t.size, dtype=bool)
    if np.ptp(y) > thr:  # else no two medians differ by thr: one plateau
        med = _window_median(t, y, STEP_WINDOW)
        moving = np.abs(np.interp(t + STEP_WINDOW, t, med) - np.interp(t - STEP_WINDOW, t, med)) > thr
    edges = np.diff(moving.astype(np.int8), prepend=0, append=0)
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    steps = [(float(t[a]), float(t[b])) for a, b in zip(starts, ends)]
    bounds = [float(t[0])] + [x for s in steps for x in s] + [float(t[-1])]
    out = []
    for a, b in zip(bounds[0::2], bounds[1::2]):
        if b - a >= MIN_PLATEAU:
            sel = (t >= a) & (t <= b)
            out.append((a, b, float(np.median(y[sel]))))
    return out, steps


def by_plateau(catalogue, time, values, column="normal_stress"):
    """Per-plateau statistics of a record's catalogue: (table, transients, at_steps).

    table: one row per plateau with ``column`` (its median level) and PLATEAU_COLUMNS
    (recurrences between consecutive events of the plateau, transients excluded);
    transients / at_steps: catalogue rows of the events just after a step / overlapping
    one, with ``plateau`` (row index) / ``step`` added."""
    plats, steps = plateaus(time, values)
    on, end = catalogue["t_onset"].to_numpy(float), catalogue["t_end"].to_numpy(float)
    at_step = np.zeros(on.size, dtype=bool)
    for a, b in steps:
        at_step |= (on <= b) & (end >= a)
    rows, trans = [], []
    for k, (a, b, level) in enumerate(plats):
        inside = np.flatnonzero((on >= a) & (end <= b) & ~at_step)
        rec = np.diff(on[inside])
        after_step = k > 0 or (steps and steps[0][1] <= a)
        cut = a + (float(np.median(rec)) if after_step and rec.size else 0.0)
        keep = inside[on[inside] >= cut] if after_step else inside
        trans.extend((k, i) for i in inside if i not in set(keep))
        sub = catalogue.iloc[keep]
        r = np.diff(on[keep])
        m = finite_mean(r)
        rows.append(
            {
                column: level,
                "t_start": a,
                "t_end": b,
                "n_events": int(keep.size),
                "n_transient": int(inside.size - keep.size),
                "recurrence_mean": m,
                "recurrence_cv": cv(r),
                "stress_drop_mean": finite_mean(sub["stress_drop"]),
                "stress_drop_std": finite_std(sub["stress_drop"]),
                "thickness_drop_mean": finite_mean(sub["thickness_drop"]),
            }
        )
    import pandas as pd

    table = pd.DataFrame(rows, columns=[column, *PLATEAU_COLUMNS])
    units = {
        column: "MPa",
        "t_start": "s",
        "t_end": "s",
        "recurrence_mean": "s",
        "stress_drop_mean": "MPa",
        "stress_drop_std": "MPa",
        "thickness_drop_mean": "µm",
    }
    transients = catalogue.iloc[[i for _, i in trans]].assign(plateau=[k for k, _ in trans])
    idx = np.flatnonzero(at_step)
    steps_of = [next(j for j, (a, b) in enumerate(steps) if on[i] <= b and end[i] >= a) for i in idx]
    at_steps = catalogue.iloc[idx].assign(step=steps_of)
    table = with_catalogue_meta(table, CatalogueMeta(units=units, steps=tuple(map(tuple, steps))))
    return table, transients, at_steps


__all__ = ["plateaus", "by_plateau", "PLATEAU_COLUMNS"]
