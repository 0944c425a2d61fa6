"""Fitting friction models to velocity-step data with lmfit.

A :class:`StepWindow` is one stretch of a reduced table (time [s], lp_disp [µm], mu) with
its load-point history (piecewise-constant velocities and the times they change). The
residual of a window is ``model - data`` where the model is the rate-and-state
spring-slider integrated by :func:`stzlab.solve.simulate` exactly at the data times, plus
an optional linear trend in load-point displacement. :func:`fit_rsf` fits one or several
windows at once with shared a, b, Dc (and k) and a per-window mu0 and trend.

Fit parameters live in lab units (Dc [µm], k [1/µm], trend [1/µm]) so that they are all
of order 1e-3..1e2 for the optimiser; they are converted to SI only when the model is
built. docs/rsf.md §5 describes the objective and §6 the JSON schema.
"""

import math
from dataclasses import dataclass, field

import lmfit
import numpy as np
import pandas as pd

from . import units
from .errors import FitError, LoadingError, ParameterError
from .loading import Loading, Segment
from .model.rsf import LAWS, RSFParams
from .solve import simulate

#: bounds of the shared parameters, lab units (docs/rsf.md §5)
BOUNDS = {"a": (1e-5, 0.2), "b": (-0.2, 0.2), "Dc": (1e-3, 1e4), "k": (1e-6, 10.0),
          "b2": (-0.2, 0.2), "Dc2": (1e-3, 1e5)}
#: units of the fit parameters (lab units; the rest are dimensionless)
UNITS = {"Dc": "µm", "Dc2": "µm", "k": "1/µm", "trend": "1/µm"}
#: residual given to data points the model could not reach (the integration failed there)
FAILED_RESIDUAL = 1.0
#: nominal normal stress of the fitted spring-slider [Pa]: RSF friction does not depend on it
NOMINAL_NORMAL_STRESS = 1e6
#: lmfit method and options: scipy's trust-region least_squares (bounds handled natively,
#: converges onto a bound, where leastsq's bound transform crawls); finite-difference step
#: 1e-4 relative, far above the solver noise at FIT_RTOL (docs/rsf.md §5). For "leastsq"
#: the equivalent option is epsfcn=1e-8.
FIT_METHOD = "least_squares"
FIT_KWS = {"leastsq": {"epsfcn": 1e-8}, "least_squares": {"diff_step": 1e-4, "x_scale": "jac"}}
#: solver tolerance of the model inside the fit
FIT_RTOL = 1e-10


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
            raise FitError(f"window {self.label}: {len(self.velocities)} velocities need "
                           f"{len(self.velocities) - 1} change times, got {len(self.change_times)}")
        if len(self.velocities) < 2:
            raise FitError(f"window {self.label}: no velocity change; a velocity-step fit needs a window "
                           "that contains at least one step (or give the velocities)")
        if any(not (v >= 0 and math.isfinite(v)) for v in self.velocities) or self.velocities[0] <= 0:
            raise FitError(f"window {self.label}: velocities {self.velocities} µm/s must be >= 0 and the first > 0")
        ct = np.asarray(self.change_times, dtype=float)
        if np.any(ct <= t[0]) or np.any(ct >= t[-1]) or np.any(np.diff(ct) <= 0):
            raise FitError(f"window {self.label}: change times {tuple(ct)} s must increase inside "
                           f"({t[0]:g}, {t[-1]:g}) s")

    def loading(self, normal_stress=NOMINAL_NORMAL_STRESS):
        """The load-point history from t[0] (model time 0) to t[-1], SI."""
        edges = np.concatenate([[self.t[0]], self.change_times, [self.t[-1]]])
        return Loading(tuple(Segment(float(d), units.um_per_s_to_m_per_s(float(v)), normal_stress)
                             for d, v in zip(np.diff(edges), self.velocities)))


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
    c = {k: np.concatenate([z, np.cumsum(v)]) for k, v in
         (("n", np.ones_like(t)), ("t", t), ("y", y), ("tt", t * t), ("ty", t * y), ("yy", y * y))}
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


def _noise_variance(y):
    """Variance of white noise on a piecewise-linear record: mean square of second
    differences / 6 (lines have none), the largest 2 % (the breaks) left out, floored at
    (1e-9 of the range)^2 for noise-free records."""
    d2 = np.sort(np.diff(y, 2) ** 2)
    keep = d2[: max(1, int(0.98 * len(d2)))]
    return max(float(np.mean(keep)) / 6.0, (1e-9 * float(np.ptp(y))) ** 2)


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
    more than 50 noise variances, the noise estimated from second differences), each
    change point re-placed between its neighbours, then cuts whose two sides differ by less
    than ``min_ratio`` or by less than 10 standard errors in velocity are dropped. With ``n_changes`` exactly that many splits are
    made. Velocities are the slopes of the pieces (hold: ~0, clipped at 0); a change time is
    where neighbouring lines meet.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(lp_disp, dtype=float)
    cuts = []  # indices where a new piece starts
    limit = max_changes if n_changes is None else n_changes
    noise_var = _noise_variance(y) if len(y) > 2 else 0.0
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
        raise FitError(f"{source}: missing column(s) {', '.join(missing)}; found {', '.join(map(str, table.columns))}; "
                       "a fit needs time [s], lp_disp [µm], mu")
    win, label = select_rows(table, rows, time, source)
    t = win["time"].to_numpy(dtype=float)
    lp = win["lp_disp"].to_numpy(dtype=float)
    mu = win["mu"].to_numpy(dtype=float)
    good = np.isfinite(t) & np.isfinite(lp) & np.isfinite(mu)
    t, lp, mu = t[good], lp[good], mu[good]
    if len(t) < 10:
        raise FitError(f"{label}: {len(t)} usable rows; a fit needs at least 10")
    if velocities is not None:
        velocities = tuple(float(v) for v in velocities)
        if len(velocities) < 2:
            raise FitError(f"{label}: --velocities needs at least two values (before and after a step)")
        _, changes = detect_velocity_changes(t, lp, n_changes=len(velocities) - 1)
        if len(changes) != len(velocities) - 1:
            raise FitError(f"{label}: could not place {len(velocities) - 1} velocity change(s) in {len(t)} rows")
    else:
        velocities, changes = detect_velocity_changes(t, lp, min_ratio=min_ratio)
        if len(velocities) < 2:
            raise FitError(f"{label}: no velocity change in the window (load-point velocity constant at "
                           f"{velocities[0]:.4g} µm/s); choose a window containing a step or give --velocities")
    return StepWindow(t, mu, lp, velocities, changes, label)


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
        for nxt in runs[i + 1:i + 3]:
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


# --- parameters ------------------------------------------------------------------------
def _suffix(i, n):
    return "" if n == 1 else f"_{i}"


def initial_guess(window):
    """Rough a, b, Dc [µm], k [1/µm], mu0 from the first step of a window (docs/rsf.md §5)."""
    t, mu, lp = window.t, window.mu, window.lp_disp
    ts = window.change_times[0]
    v1, v2 = window.velocities[0], window.velocities[1]
    pre = t < ts
    mu0 = float(np.mean(mu[pre][-max(1, pre.sum() // 3):])) if pre.any() else float(mu[0])
    end = window.change_times[1] if len(window.change_times) > 1 else t[-1] + 1
    post = (t >= ts) & (t < end)
    m, x = mu[post], lp[post]
    guess = {"mu0": mu0, "a": 0.005, "b": 0.005, "Dc": 10.0, "k": 1e-3}
    if len(m) < 5 or v2 <= 0:
        return guess
    ln = math.log(v2 / v1)
    sign = 1.0 if v2 > v1 else -1.0
    half = max(2, len(m) // 2)
    ipk = int(np.argmax(sign * m[:half]))
    d_peak = abs(m[ipk] - mu0)
    a = float(np.clip(1.2 * d_peak / abs(ln), 1e-4, 0.05))
    tail = m[-max(2, len(m) // 5):]
    a_b = (float(np.mean(tail)) - mu0) / ln
    b = float(np.clip(a - a_b, -0.05, 0.1))
    rise = slice(0, max(2, ipk // 3 + 1))
    if ipk >= 2 and np.ptp(x[rise]) > 0:
        k = abs(np.polyfit(x[rise], m[rise], 1)[0])
    else:
        k = 1e-3
    target = m[ipk] + (np.mean(tail) - m[ipk]) * (1 - math.exp(-1))
    after = np.nonzero(sign * (m[ipk:] - target) <= 0)[0]
    Dc = float(x[ipk + after[0]] - x[ipk]) if after.size else 10.0
    guess.update(a=a, b=b, Dc=float(np.clip(Dc, 0.1, 1e3)), k=float(np.clip(k, 1e-5, 1.0)))
    return guess


def make_parameters(windows, stiffness=None, guess=None, trend=False, two_states=False):
    """lmfit.Parameters for a fit of ``windows``.

    Shared: a, b, Dc [µm], k [1/µm] (fixed at ``stiffness`` [1/µm] unless None), optional
    b2, Dc2 [µm]; per window i: mu0 (mu0_i with several windows), trend (fixed at 0 unless
    ``trend``). a_minus_b is the expression 'a - b', so its stderr is propagated.
    ``guess`` {name: value} overrides the automatic initial values.
    """
    g = initial_guess(windows[0])
    g.update(guess or {})
    pars = lmfit.Parameters()
    for name in ("a", "b", "Dc"):
        lo, hi = BOUNDS[name]
        pars.add(name, value=float(np.clip(g[name], lo * 1.01, hi * 0.99)), min=lo, max=hi)
    lo, hi = BOUNDS["k"]
    if stiffness is None:
        pars.add("k", value=float(np.clip(g["k"], lo * 1.01, hi * 0.99)), min=lo, max=hi)
    else:
        if not (isinstance(stiffness, (int, float)) and stiffness > 0 and math.isfinite(stiffness)):
            raise FitError(f"stiffness {stiffness!r} /µm must be a positive number (or 'fit')")
        pars.add("k", value=float(stiffness), vary=False)
    if two_states:
        pars.add("b2", value=g.get("b2", 0.5 * g["b"]), min=BOUNDS["b2"][0], max=BOUNDS["b2"][1])
        pars.add("Dc2", value=g.get("Dc2", 10 * g["Dc"]), min=BOUNDS["Dc2"][0], max=BOUNDS["Dc2"][1])
    n = len(windows)
    for i, w in enumerate(windows):
        s = _suffix(i, n)
        mu0 = g["mu0"] if i == 0 else initial_guess(w)["mu0"]
        pars.add(f"mu0{s}", value=g.get(f"mu0{s}", mu0))
        pars.add(f"trend{s}", value=g.get(f"trend{s}", 0.0), vary=bool(trend))
    pars.add("a_minus_b", expr="a - b")
    return pars


def rsf_params_from(values, window, law, index=0, n_windows=1):
    """RSFParams (SI) of one window from fit values in lab units; v0 = first velocity."""
    s = _suffix(index, n_windows)
    return RSFParams(
        a=values["a"], b=values["b"], Dc=units.um_to_m(values["Dc"]), k=values["k"] / units.um_to_m(1.0),
        mu0=values[f"mu0{s}"], v0=units.um_per_s_to_m_per_s(window.velocities[0]), law=law,
        b2=values.get("b2", 0.0), Dc2=units.um_to_m(values.get("Dc2", 0.0)),
    )


def model_friction(values, window, law, index=0, n_windows=1, method=None, rtol=FIT_RTOL):
    """Model friction at the window's data times and whether the integration succeeded."""
    try:
        p = rsf_params_from(values, window, law, index, n_windows)
    except ParameterError:
        return np.full(len(window.t), np.nan), False
    t_eval = window.t - window.t[0]
    try:
        sim = simulate(p, window.loading(), method=method, rtol=rtol, t_eval=t_eval)
    except ValueError:  # scipy's event root finder on a degenerate step (docs/rsf.md §5): retry
        sim = simulate(p, window.loading(), method="Radau", rtol=rtol, t_eval=t_eval)
    out = np.full(len(window.t), np.nan)
    out[:len(sim.t)] = sim.y[:, 0]
    s = _suffix(index, n_windows)
    out += values.get(f"trend{s}", 0.0) * (window.lp_disp - window.lp_disp[0])
    return out, sim.ok


def residuals(pars, windows, law, method=None, rtol=FIT_RTOL, sigma=None):
    """Stacked (model - data)/sigma of every window; points the model could not reach get
    FAILED_RESIDUAL so that the optimiser backs away from runaway parameters."""
    values = pars.valuesdict() if hasattr(pars, "valuesdict") else dict(pars)
    parts = []
    for i, w in enumerate(windows):
        m, _ = model_friction(values, w, law, i, len(windows), method, rtol)
        r = m - w.mu
        r[~np.isfinite(r)] = FAILED_RESIDUAL
        parts.append(r)
    r = np.concatenate(parts)
    return r if sigma is None else r / sigma


# --- the fit and its result --------------------------------------------------------------
@dataclass(frozen=True)
class FitResult:
    """Outcome of a fit. values/stderr in lab units (Dc, Dc2 [µm], k, trend [1/µm]);
    stderr None when not available (then ``why_no_uncertainties`` says why); correl
    {name: {other: r}}; chisqr, redchi from lmfit (residuals in friction units unless
    sigma was given); vary: {name: fitted?}; ``lmfit`` the raw MinimizerResult."""

    law: str
    values: dict
    stderr: dict
    correl: dict
    vary: dict
    chisqr: float
    redchi: float
    ndata: int
    nvarys: int
    nfev: int
    success: bool
    message: str
    why_no_uncertainties: str
    windows: tuple
    method: str = None
    lmfit: object = field(default=None, repr=False, compare=False)

    def params_json(self, names=("mu0", "a", "b", "Dc", "k")):
        """{name: {"value", "stderr"}} for the CLI JSON (mu0 of the first window)."""
        out = {}
        for name in names:
            key = name if name in self.values else f"{name}_0"
            out[name] = {"value": self.values[key], "stderr": self.stderr.get(key)}
        return out

    def to_json(self, extra=()):
        """The CLI JSON object (docs/rsf.md §6); ``extra`` names of further parameters."""
        params = self.params_json(("mu0", "a", "b", "Dc", "k") + tuple(extra))
        return {"law": self.law, "params": params, "chisqr": self.chisqr, "redchi": self.redchi,
                "success": self.success}

    def report(self):
        """lmfit's fit_report plus the windows and, if any, why uncertainties are missing."""
        units_text = ", ".join(f"{n} {u}" for n, u in UNITS.items() if any(v.startswith(n) for v in self.values))
        lines = [f"[[Rate-and-state fit]] law = {self.law}, {len(self.windows)} window(s), units: {units_text}"]
        for w in self.windows:
            vel = ", ".join(f"{v:.4g}" for v in w.velocities)
            ct = ", ".join(f"{c:.6g}" for c in w.change_times)
            lines.append(f"    {w.label}: {len(w.t)} points, velocities {vel} µm/s, changes at {ct} s")
        lines.append(lmfit.fit_report(self.lmfit))
        if self.why_no_uncertainties:
            lines.append(f"[[Uncertainties]]\n    not available: {self.why_no_uncertainties}")
        return "\n".join(lines)

    def curves(self):
        """Data, model and residuals of each window: list of DataFrames with columns time [s],
        lp_disp [µm], mu, mu_model, residual."""
        out = []
        for i, w in enumerate(self.windows):
            m, _ = model_friction(self.values, w, self.law, i, len(self.windows), self.method)
            out.append(pd.DataFrame({"time": w.t, "lp_disp": w.lp_disp, "mu": w.mu, "mu_model": m,
                                     "residual": w.mu - m}))
        return out


def _at_bounds(pars):
    hits = []
    for name, p in pars.items():
        if not p.vary:
            continue
        for side, bound in (("min", p.min), ("max", p.max)):
            if math.isfinite(bound) and abs(p.value - bound) <= 1e-6 * max(abs(bound), 1e-12) + 1e-12:
                hits.append(f"{name} at its bound {side}={bound:g}")
    return hits


def _degenerate_pairs(pars, limit=1 - 1e-6):
    """(name, other, correlation) of varied parameters correlated to within 1e-6 of +-1."""
    return [(n, m, r) for n, p in pars.items() if p.vary for m, r in (p.correl or {}).items()
            if n < m and abs(r) > limit]


def _null_direction(out, windows, law, method, sigma):
    """Names dominating the least-constrained direction of the Jacobian at the best fit."""
    names = [n for n, p in out.params.items() if p.vary]
    x0 = np.array([out.params[n].value for n in names])
    cols = []
    for j, n in enumerate(names):
        h = 1e-4 * max(abs(x0[j]), 1e-6)
        rs = []
        for sgn in (1, -1):
            pars = out.params.copy()
            pars[n].set(value=x0[j] + sgn * h, min=-np.inf, max=np.inf)
            rs.append(residuals(pars, windows, law, method, sigma=sigma))
        cols.append((rs[0] - rs[1]) / (2 * h) * max(abs(x0[j]), 1e-6))
    J = np.array(cols).T
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    v = vt[-1]
    big = [names[i] for i in np.argsort(-np.abs(v)) if abs(v[i]) > 0.3]
    cond = s[0] / s[-1] if s[-1] > 0 else math.inf
    return big, cond


def _why_no_uncertainties(out, windows, law, method, sigma):
    hits = _at_bounds(out.params)
    if hits:
        return "; ".join(hits) + ": the covariance is undefined at a bound (widen the bound or fix the parameter)"
    if not out.success:
        return f"the fit did not converge ({out.message})"
    if out.errorbars:
        pairs = _degenerate_pairs(out.params)
        if not pairs:
            return ""
        a, b, r = pairs[0]
        return (f"singular covariance: {a} and {b} are perfectly correlated (C = {r:+.6f}), the data constrain "
                "only a combination of them; fix one of them or add data")
    if out.covar is None:
        names, cond = _null_direction(out, windows, law, method, sigma)
        return (f"singular covariance: the data do not constrain {', '.join(names)} independently "
                f"(Jacobian condition number {cond:.3g}); fix one of them or add data")
    return "the covariance matrix is not positive definite"


def fit_rsf(windows, law="aging", stiffness=None, guess=None, trend=False, two_states=False,
            params=None, method=None, sigma=None, max_nfev=None):
    """Fit the rate-and-state spring-slider to one or several StepWindows.

    law: 'aging', 'slip' or 'prz'; stiffness: k [1/µm] fixed, or None to fit it; guess:
    initial values (lab units); trend: fit a linear trend in lp_disp per window;
    two_states: add b2, Dc2; params: an lmfit.Parameters to use instead of
    :func:`make_parameters` (set bounds, expressions, fixed values there); method: solver
    method for simulate; sigma: data uncertainty (scales residuals); max_nfev: evaluation
    budget. Returns a :class:`FitResult` (success False when the optimiser failed).
    """
    if law not in LAWS:
        raise FitError(f"unknown law {law!r}; use one of {', '.join(LAWS)}")
    windows = tuple(windows)
    if not windows:
        raise FitError("no data windows to fit")
    pars = params if params is not None else make_parameters(windows, stiffness, guess, trend, two_states)
    if max_nfev is None:
        max_nfev = 200 * (sum(p.vary for p in pars.values()) + 1)
    try:
        out = lmfit.minimize(residuals, pars, args=(windows, law, method), kws={"sigma": sigma},
                             method=FIT_METHOD, max_nfev=max_nfev, **FIT_KWS[FIT_METHOD])
    except (LoadingError, ParameterError) as exc:
        raise FitError(f"fit could not be set up: {exc}") from None
    values = {n: float(p.value) for n, p in out.params.items()}
    why = _why_no_uncertainties(out, windows, law, method, sigma)
    usable = not why
    stderr = {n: (float(p.stderr) if (p.stderr is not None and usable and math.isfinite(p.stderr)) else None)
              for n, p in out.params.items() if p.vary or p.expr}
    for n, p in out.params.items():
        if not p.vary and not p.expr:
            stderr[n] = None
    correl = {n: dict(p.correl or {}) for n, p in out.params.items() if p.vary}
    final = residuals(out.params, windows, law, method, sigma=sigma)
    reached = bool(np.all(final != FAILED_RESIDUAL))
    success = bool(out.success) and reached
    message = out.message if reached else out.message + "; the model fails (runs away) at the best parameters"
    return FitResult(law=law, values=values, stderr=stderr, correl=correl,
                     vary={n: bool(p.vary) for n, p in out.params.items()},
                     chisqr=float(out.chisqr), redchi=float(out.redchi), ndata=int(out.ndata),
                     nvarys=int(out.nvarys), nfev=int(out.nfev), success=success, message=message,
                     why_no_uncertainties=why, windows=windows, method=method, lmfit=out)


def fit_rsf_free_k(windows, law="aging", trend=False, seed=None, **kw):
    """Fit with k free from several starts and keep the lowest chi-square: the automatic
    guess, and the solutions of fits with k fixed (``seed``, a FitResult, or by default k
    fixed at 1, 4 and 16 times the automatic estimate, which tends to be low), each then
    freed. The a-k-Dc valley of a velocity step has several minima (one p655 fit started
    from the guess alone ends at Dc = 460 µm, k = 0.034 /µm with 1.6x the chi-square of
    the best solution, Dc = 9.4 µm, k = 0.0043 /µm)."""
    best = fit_rsf(windows, law=law, stiffness=None, trend=trend, **kw)
    if seed is not None:
        seeds = [seed]
    else:
        k0 = initial_guess(windows[0])["k"]
        seeds = [fit_rsf(windows, law=law, stiffness=f * k0, trend=trend, **kw) for f in (1.0, 4.0, 16.0)]
    for s in seeds:
        guess = {n: v for n, v in s.values.items() if n != "a_minus_b"}
        res = fit_rsf(windows, law=law, stiffness=None, trend=trend, guess=guess, **kw)
        if res.success and (res.chisqr < best.chisqr or not best.success):
            best = res
    return best


def fit_velocity_steps(table, windows, law="aging", stiffness=None, source="table", **kw):
    """Fit several windows of one reduced table; ``windows`` a list of dicts with keys
    rows=(start, end) or time=(start, end) and optional velocities [µm/s]. Returns FitResult."""
    wins = [window_from_table(table, source=source, **w) for w in windows]
    return fit_rsf(wins, law=law, stiffness=stiffness, **kw)


def noise_level(t, mu, width=1.0):
    """Noise of a friction record [-]: rms of mu about its means in consecutive time bins of
    ``width`` [s] (bins of fewer than 3 points skipped), i.e. the scatter on time scales
    below ``width`` whatever the sampling rate. NaN when no bin qualifies."""
    t, mu = np.asarray(t, dtype=float), np.asarray(mu, dtype=float)
    if len(t) < 3:
        return math.nan
    edges = np.searchsorted(t, np.arange(t[0], t[-1] + width, width))
    dev = [mu[s:e] - mu[s:e].mean() for s, e in zip(edges[:-1], edges[1:]) if e - s >= 3]
    if not dev:
        return math.nan
    dev = np.concatenate(dev)
    return float(np.sqrt(np.mean(dev ** 2)))


def fit_step_catalogue(table, pairs, laws=("aging", "slip"), stiffnesses=(None,), post_slip=1000.0, pre=20.0,
                       trend=True, two_states=False, source="table"):
    """Fit every velocity step of ``table`` from ~v_before to ~v_after for each (v_before,
    v_after) in ``pairs`` [µm/s], with each law and each stiffness (1/µm, None = fitted).

    Windows come from :func:`locate_velocity_steps` (``pre`` [s] before the step, at most
    ``post_slip`` [µm] of load-point displacement after it). Fits with a fitted k use
    :func:`fit_rsf_free_k` seeded with the best fixed-k solution. ``two_states``: for each fixed k also
    fit two state variables (b2, Dc2), started from the one-state solution. Returns a list of
    (info, FitResult) with info = dict(v_before, v_after, rows, t_step, normal_stress [MPa]
    if the table has it, noise: :func:`noise_level` of the pre-step part, law, k).
    """
    out = []
    for vb, va in pairs:
        for step in locate_velocity_steps(table, vb, va, pre=pre, post=post_slip / va):
            w = window_from_table(table, rows=step["rows"], velocities=None, source=source)
            before = w.t < w.change_times[0]
            info = dict(v_before=vb, v_after=va, rows=step["rows"], t_step=w.change_times[0],
                        velocities=w.velocities, noise=noise_level(w.t[before], w.mu[before]))
            if "normal_stress" in table.columns:
                info["normal_stress"] = float(np.median(table["normal_stress"].to_numpy()[slice(*step["rows"])]))
            for law in laws:
                fixed = {}
                for k in sorted(stiffnesses, key=lambda s: s is None):  # fixed k first
                    if k is None:
                        seed = min(fixed.values(), key=lambda r: r.chisqr) if fixed else None
                        res = fit_rsf_free_k([w], law=law, trend=trend, seed=seed)
                    else:
                        res = fixed[k] = fit_rsf([w], law=law, stiffness=k, trend=trend)
                    out.append((dict(info, law=law, k="fitted" if k is None else k, states=1), res))
                    if two_states and k is not None:  # seeded from the one-state solution
                        guess = {n: res.values[n] for n in ("a", "b", "Dc", "mu0", "trend")}
                        guess.update(b2=0.25 * abs(res.values["b"]), Dc2=10 * res.values["Dc"])
                        res2 = fit_rsf([w], law=law, stiffness=k, trend=trend, two_states=True, guess=guess)
                        out.append((dict(info, law=law, k=k, states=2), res2))
    return out


