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


def _line(t, y):
    """Least-squares line y = c + v t: (v, c, sse, standard error of v)."""
    A = np.vstack([np.ones_like(t), t]).T
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = y - A @ coef
    sse = float(r @ r)
    spread = float(np.sum((t - t.mean()) ** 2))
    se = math.sqrt(sse / max(len(t) - 2, 1) / spread) if spread > 0 else math.inf
    return coef[1], coef[0], sse, se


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


def window_from_table(table, rows=None, time=None, velocities=None, source="table", min_ratio=1.5):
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
        check_velocities(label, velocities, measured, (t[0], *changes, t[-1]))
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


#: how far a given velocity may be from the one measured on lp_disp over its piece: a
#: fraction of the given value, plus a fraction of the window's fastest velocity (for holds)
VELOCITY_TOLERANCE = (0.25, 0.02)


def check_velocities(label, given, measured, edges):
    """FitError unless every given velocity [µm/s] matches the slope of lp_disp over its piece
    (``measured``, pieces between ``edges`` [s]) within VELOCITY_TOLERANCE: velocities that
    the record does not show would be fitted as steps that never happened."""
    rel, floor = VELOCITY_TOLERANCE
    top = max(max(given), max(measured))
    for k, (g, m) in enumerate(zip(given, measured)):
        if abs(m - g) > rel * abs(g) + floor * top:
            shown = ", ".join(f"{v:.3g}" for v in measured)
            steps = (
                "the record has no velocity step here (its load point moves at one rate)"
                if max(measured) <= (1 + rel) * min(measured)
                else "the record's steps differ"
            )
            raise FitError(
                f"{label}: --velocities {', '.join(f'{v:g}' for v in given)} µm/s do not match the "
                f"record: piece {k + 1} ({edges[k]:.6g}-{edges[k + 1]:.6g} s) moves at {m:.3g} µm/s, not "
                f"{g:g} (lp_disp slopes per piece: {shown} µm/s); {steps}: give the record's "
                f"velocities, or leave --velocities out to detect them"
            )


def running_velocity(t, lp_disp, width):
    """Load-point velocity [µm/s] in consecutive time bins of ``width`` [s]: (bin start
    row, bin end row, slope); bins with fewer than 3 points get NaN."""
    t = np.asarray(t, dtype=float)
    edges = np.searchsorted(t, np.arange(t[0], t[-1] + width, width))
    out = []
    for s, e in zip(edges[:-1], edges[1:]):
        v = _line(t[s:e], np.asarray(lp_disp[s:e], dtype=float))[0] if e - s >= 3 else math.nan
        out.append((int(s), int(e), v))
    return out


def locate_velocity_steps(table, v_before, v_after, rel_tol=0.3, width=2.0, pre=20.0, post=None, min_bins=2):
    """Windows around every step of the load-point velocity from ~v_before to ~v_after [µm/s].

    The velocity is estimated in time bins of ``width`` [s]; a step is a run of at least
    ``min_bins`` bins within ``rel_tol`` of v_before followed (after at most two transition
    bins) by such a run at v_after. Each window starts at most ``pre`` [s] before the step
    and ends with the v_after run (or ``post`` [s] after the step). Returns a list of
    dicts(rows=(start, end), t_step [s]) for :func:`window_from_table` (rows end exclusive).
    """
    t = table["time"].to_numpy(dtype=float)
    bins = running_velocity(t, table["lp_disp"].to_numpy(dtype=float), width)

    def label(v):
        if not math.isfinite(v):
            return 0
        return 1 if abs(v / v_before - 1) < rel_tol else (2 if abs(v / v_after - 1) < rel_tol else 0)

    labels = [label(v) for _, _, v in bins]
    runs, k = [], 0  # (label, first bin, last bin)
    while k < len(labels):
        j = k
        while j + 1 < len(labels) and labels[j + 1] == labels[k]:
            j += 1
        runs.append((labels[k], k, j))
        k = j + 1
    steps = []
    for i, (lab, b0, b1) in enumerate(runs):
        if lab != 1 or b1 - b0 + 1 < min_bins:
            continue
        for nxt in runs[i + 1 : i + 3]:
            if nxt[0] == 2 and nxt[1] - b1 <= 3 and nxt[2] - nxt[1] + 1 >= min_bins:
                t_step = t[bins[b1][1] - 1] if nxt[1] == b1 + 1 else t[bins[nxt[1]][0]]
                start_row = max(bins[b0][0], int(np.searchsorted(t, t_step - pre)))
                end_row = bins[nxt[2]][1]
                if post is not None:
                    end_row = min(end_row, int(np.searchsorted(t, t_step + post)))
                steps.append({"rows": (start_row, end_row), "t_step": float(t_step)})
                break
            if nxt[0] != 0:
                break
    return steps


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
