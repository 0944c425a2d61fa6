"""Velocity-step windows of reduced tables: change-point detection of load-point velocity
changes, row/time selection and :class:`StepWindow` (time [s], lp_disp [µm], mu, nominal
velocities [µm/s] and the times they change). docs/rsf.md §3-4.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import FitError
from ..events.signal import noise_level
from ..loading import from_table
from ..units import implausible
from .step_velocities import (  # noqa: F401  (steps.locate_velocity_steps, steps.running_velocity)
    USER,
    _line,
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


def _split_costs(t, y, lo, hi):
    """SSE of two independent least-squares lines, left [0, i) and right [i, n), for every
    split i in [lo, hi], from prefix sums (O(n) for all splits)."""
    t = t - t.mean()
    y = y - y.mean()
    z = np.zeros(1)
    c = {
        k: np.concatenate([z, np.cumsum(v)])
        for k, v in (("n", np.ones_like(t)), ("t", t), ("y", y), ("tt", t * t), ("ty", t * y), ("yy", y * y))
    }
    idx = np.arange(lo, hi + 1)

    def sse(sel):
        n, st, sy = sel("n"), sel("t"), sel("y")
        vtt = sel("tt") - st * st / n
        vty = sel("ty") - st * sy / n
        vyy = sel("yy") - sy * sy / n
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.maximum(vyy - np.where(vtt > 0, vty * vty / vtt, 0.0), 0.0)

    left = sse(lambda k: c[k][idx])
    right = sse(lambda k: c[k][-1] - c[k][idx])
    return idx, left + right


def _best_split(t, y, min_points):
    """Best single change point of a two-line fit: dict(i, vl, vr, se (of vr - vl), sse2, sse1)."""
    n = len(t)
    if n < 2 * min_points:
        return None
    idx, costs = _split_costs(t, y, min_points, n - min_points)
    i = int(idx[np.argmin(costs)])
    vl, _, sl, el = _line(t[:i], y[:i])
    vr, _, sr, er = _line(t[i:], y[i:])
    return {"i": i, "vl": vl, "vr": vr, "se": math.hypot(el, er), "sse2": sl + sr, "sse1": _line(t, y)[2]}


def _is_split(sp, noise_var):
    """A split explains the data: it lowers the squared misfit by more than 50 noise variances."""
    return sp["sse1"] - sp["sse2"] > 50.0 * noise_var


def _is_change(sp, min_ratio):
    """A split between two straight pieces is a velocity change: the velocities differ by
    ``min_ratio`` or more and by more than 10 standard errors."""
    lo, hi = sorted((abs(sp["vl"]), abs(sp["vr"])))
    return hi > 0 and (lo == 0 or hi / lo >= min_ratio) and abs(sp["vr"] - sp["vl"]) > 10 * sp["se"]


def detect_velocity_changes(t, lp_disp, n_changes=None, min_ratio=1.5, min_points=5, max_changes=50):
    """Load-point velocities [µm/s] and the times [s] they change, from lp_disp [µm].

    Piecewise-linear change-point fit in time units: binary segmentation (each piece is
    split where two independent lines fit best, while a split lowers the squared misfit by
    more than 50 noise variances, the noise from :func:`stzlab.events.signal.noise_level`), each
    change point re-placed between its neighbours, then cuts whose two sides differ by less
    than ``min_ratio`` or by less than 10 standard errors in velocity are dropped. With ``n_changes`` exactly that many splits are
    made. Velocities are the slopes of the pieces (hold: ~0, clipped at 0); a change time is
    where neighbouring lines meet.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(lp_disp, dtype=float)
    cuts = []  # indices where a new piece starts
    limit = max_changes if n_changes is None else n_changes
    noise_var = noise_level(t, y) ** 2 if len(y) > 2 else 0.0
    while len(cuts) < limit:
        edges = [0] + cuts + [len(t)]
        best = None
        for s, e in zip(edges[:-1], edges[1:]):
            sp = _best_split(t[s:e], y[s:e], min_points)
            if sp is None or (n_changes is None and not _is_split(sp, noise_var)):
                continue
            if best is None or sp["sse1"] - sp["sse2"] > best[0]:
                best = (sp["sse1"] - sp["sse2"], s + sp["i"])
        if best is None:
            break
        cuts = _refine(t, y, sorted(cuts + [best[1]]), min_points, None)
    if n_changes is None:
        cuts = _refine(t, y, cuts, min_points, min_ratio)
    edges = [0] + cuts + [len(t)]
    lines = [_line(t[s:e], y[s:e]) for s, e in zip(edges[:-1], edges[1:])]
    velocities = tuple(max(0.0, float(ln[0])) for ln in lines)
    changes = []
    for k, c in enumerate(cuts):
        (vl, cl, *_), (vr, cr, *_) = lines[k], lines[k + 1]
        tc = (cr - cl) / (vl - vr) if vl != vr else t[c]
        changes.append(float(np.clip(tc, t[c - 1], t[c])))
    return velocities, tuple(changes)


def _refine(t, y, cuts, min_points, min_ratio, sweeps=3):
    """Re-place each cut at the best split between its neighbours; with min_ratio, drop cuts
    whose two sides are not a velocity change (repeated until nothing changes)."""
    for _ in range(sweeps):
        before = list(cuts)
        k = 0
        while k < len(cuts):
            s = cuts[k - 1] if k else 0
            e = cuts[k + 1] if k + 1 < len(cuts) else len(t)
            sp = _best_split(t[s:e], y[s:e], min_points)
            if sp is None or (min_ratio is not None and not _is_change(sp, min_ratio)):
                del cuts[k]
                continue
            cuts[k] = s + sp["i"]
            k += 1
        if cuts == before:
            break
    return cuts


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
STEP_SEARCH_ROWS, STEP_POST_SLIP, STEP_MIN_ROWS, HOLD_VELOCITY = 4000, 1000.0, 20, 1e-3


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
