"""Load-point velocity changes of a record: where the slope of lp_disp [µm] changes, by a
piecewise-linear change-point fit in time units (:func:`detect_velocity_changes`). The one
step finder behind the RSF fits' windows (``fitting.steps``) and the detector's velocity-step
transients (:func:`step_transients`; which drops there are artefacts: ``events.step_artefacts``).
Units: s, µm, µm/s.
"""

import math
from dataclasses import dataclass

import numpy as np

from .signal import noise_level


def line_fit(t, y):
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
    vl, _, sl, el = line_fit(t[:i], y[:i])
    vr, _, sr, er = line_fit(t[i:], y[i:])
    return {"i": i, "vl": vl, "vr": vr, "se": math.hypot(el, er), "sse2": sl + sr, "sse1": line_fit(t, y)[2]}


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
    lines = [line_fit(t[s:e], y[s:e]) for s, e in zip(edges[:-1], edges[1:])]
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


# --- velocity steps as the detector sees them: a drop in a step's transient is not an event


#: rows of the record the change-point search sees (it is O(rows x changes)): every k-th row
SEARCH_ROWS = 4000
#: a velocity step's friction transient lasts this much load-point travel after the change
#: [µm]: a few critical slip distances Dc of rate-and-state friction (lab gouges: 1-20 µm),
#: over which the direct effect and the evolution to the new steady state play out
TRANSIENT_SLIP = 50.0
#: load-point velocity [µm/s] below which the load point holds (the transient lasts the hold)
HOLD_VELOCITY = 1e-3


@dataclass(frozen=True)
class StepTransient:
    """The transient of one load-point velocity change: ``t_step`` [s], the velocities before
    and after [µm/s] and ``t_end`` [s], TRANSIENT_SLIP of load-point travel after the change
    (or the next change, or the end of a hold)."""

    t_step: float
    v_before: float
    v_after: float
    t_end: float


def step_transients(t, lp_disp):
    """The :class:`StepTransient` of every load-point velocity step of times ``t`` [s] and
    ``lp_disp`` [µm]: the changes of :func:`detect_velocity_changes` whose both sides are held
    (:func:`_held`); a record of constant velocity has none."""
    t, lp = np.asarray(t, dtype=float), np.asarray(lp_disp, dtype=float)
    good = np.isfinite(t) & np.isfinite(lp)
    t, lp = t[good], lp[good]
    if t.size < 20:
        return []
    velocities, changes = detect_velocity_changes(t, lp)
    edges = [float(t[0]), *changes, float(t[-1])]
    held = [_held(v, b - a) for v, a, b in zip(velocities, edges[:-1], edges[1:])]
    out = []
    for k, tc in enumerate(changes):
        if not (held[k] and held[k + 1]):
            continue  # a brief change of rate (the load point jolted by a slip event) is no step
        va = velocities[k + 1]
        reach = TRANSIENT_SLIP / va if va > HOLD_VELOCITY else math.inf
        out.append(StepTransient(float(tc), float(velocities[k]), float(va), float(min(tc + reach, edges[k + 2]))))
    return out


#: a hold is a step's side when it lasts this long [s] (a sliding side: TRANSIENT_SLIP of travel)
HOLD_SECONDS = 1.0


def _held(velocity, duration):
    """Whether a piece of the load point's history at ``velocity`` [µm/s] for ``duration`` [s]
    is a loading of its own (a side of a velocity step): TRANSIENT_SLIP of travel, or a hold
    of HOLD_SECONDS."""
    if velocity <= HOLD_VELOCITY:
        return duration >= HOLD_SECONDS
    return velocity * duration >= TRANSIENT_SLIP


def every_kth(store, names, most, rows=1 << 20):
    """(columns ``names`` of a column store on every k-th row, k): k the smallest stride that
    keeps them to about ``most`` rows, read ``rows`` (a multiple of k) at a time."""
    n = store.n_rows
    k = max(1, n // most)
    step = rows - rows % k
    parts = [store.read(names, a, min(a + step, n)) for a in range(0, n, step)]
    return tuple(np.concatenate([p[name][::k] for p in parts]) for name in names), k


def store_transients(store, rows=1 << 20):
    """:func:`step_transients` of a column store's ``time`` and ``lp_disp`` (every k-th row,
    at most about SEARCH_ROWS, read ``rows`` at a time, each change then placed again on all
    rows near it); (transients, the change times' resolution [s]: 0 once placed on all rows,
    else the interval between the rows searched)."""
    (t, lp), stride = every_kth(store, ("time", "lp_disp"), SEARCH_ROWS, rows)
    found = step_transients(t, lp)
    if stride == 1 or not found:
        return found, float(np.median(np.diff(t))) if t.size > 1 else 0.0
    return [_sharpened(store, s, int(np.searchsorted(t, s.t_step)) * stride, stride) for s in found], 0.0


#: a change found on every k-th row is placed again on all rows within this many k-row
#: intervals of it (:func:`store_transients`)
SHARPEN_INTERVALS = 20


def _sharpened(store, step, row, stride):
    """``step`` (found on every ``stride``-th row, near ``row``) with its time placed again
    where two lines fit all rows within SHARPEN_INTERVALS strides best; unchanged when that
    split is not a velocity change."""
    reach = SHARPEN_INTERVALS * stride
    part = store.read(("time", "lp_disp"), max(row - reach, 0), min(row + reach, store.n_rows))
    t, y = part["time"], part["lp_disp"]
    good = np.isfinite(t) & np.isfinite(y)
    sp = _best_split(t[good], y[good], 5)
    if sp is None or not _is_change(sp, 1.5):
        return step
    (vl, cl, *_), (vr, cr, *_) = (
        line_fit(t[good][: sp["i"]], y[good][: sp["i"]]),
        line_fit(t[good][sp["i"] :], y[good][sp["i"] :]),
    )
    tc = float(np.clip((cr - cl) / (vl - vr), t[good][sp["i"] - 1], t[good][sp["i"]])) if vl != vr else step.t_step
    return StepTransient(tc, step.v_before, step.v_after, step.t_end + tc - step.t_step)


def boundary_artefacts(t_onset, t_end, boundaries, before, after):
    """True for each event (onsets, ends [s]) whose onset or end lies within ``before`` [s]
    before or ``after`` [s] (scalars or one per boundary) after a loading boundary [s]:
    where the imposed velocity changes, a drop is the loading's transient (in a model run,
    the solver's paired crossings at the change), not a slip event."""
    t_onset, t_end = np.atleast_1d(np.asarray(t_onset, float)), np.atleast_1d(np.asarray(t_end, float))
    b = np.asarray(boundaries, dtype=float).reshape(-1, 1)
    if b.size == 0:
        return np.zeros(t_onset.size, dtype=bool)
    lo = b - np.broadcast_to(np.asarray(before, float), b.shape[:1]).reshape(-1, 1)
    hi = b + np.broadcast_to(np.asarray(after, float), b.shape[:1]).reshape(-1, 1)

    def near(x):
        return ((x >= lo) & (x <= hi)).any(axis=0)

    return near(t_onset) | near(t_end)
