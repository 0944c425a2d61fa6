"""Calibration targets (stated claims) and their evaluation for one STZ parameter set.

A target file (TOML, e.g. ``data/paper_claims.toml``) lists the runs (normal stresses,
velocity, duration) and targets: a ``quantity`` measured on some runs, with
``min``/``max`` bounds or a ``value`` ± ``tolerance``. A target may name its own load-point
``velocity`` (its runs are then extra runs at that velocity) and a ``group`` (claims of one
source are counted together; default ``paper``). :func:`evaluate` simulates every run for
one parameter set and scores each target: misfit 0 when it holds, else the distance outside
its bounds divided by the target's scale. Runs the linear-stability prediction calls stable
can be screened out before integrating (they cannot stick-slip). The search over parameter
sets is :mod:`stzlab.explore.stages`.
"""

import math
import pathlib
import tomllib
from dataclasses import dataclass

import numpy as np

from .. import units
from ..errors import ParameterError
from ..events import late_statistics, loading_slopes, native_catalogue, recurrence_slope, stick_mask
from ..events.definitions import chi_drop
from ..integrate import simulate
from ..loading import constant_rate
from ..model.ranges import PARAMETER_RANGES
from .records import RUN_QUANTITIES, Evaluation, RunQuantities, Score

#: quantities a target can constrain, with their unit (docs/reproduction.md)
QUANTITIES = {
    "n_events": "",  # slip events after the first (stzlab.events.stats.late)
    "recurrence": "s",  # mean interval between late event onsets
    "stress_drop": "MPa",  # mean p (mu_peak - mu_trough) of late events
    "mu_drop": "",  # mean mu_peak - mu_trough of late events
    "mu_peak": "",  # mean friction at the onset (peak) of late events
    "mu_trough": "",  # mean friction at the end (trough) of late events
    "loading_rate": "MPa/s",  # stick-phase shear-stress slope (stzlab.events.stats.loading_slopes)
    "thickness_drop": "µm",  # mean h1 (chi at onset - chi at end) of late events (eq (18))
    "chi_rise_fraction": "",  # fraction of late stick phases over which chi rises (the layer dilates)
    "chi_drop": "",  # mean chi drop during late events
    "stick_rate_ratio": "",  # median gdot_pl / gdot over late stick phases
    "recurrence_slope": "s/MPa",  # least-squares slope of recurrence vs normal stress (across runs)
    "chi_drop_spread": "",  # (max - min) / mean of chi_drop across runs: 0 = p-independent
}
#: a target's role: calibrated on ("target", scored) or held out ("prediction", reported only)
ROLES = ("target", "prediction")
#: quantities computed across the runs of a target, not per run: {quantity: the per-run quantity it is computed from}
CROSS_RUN = {"recurrence_slope": "recurrence", "chi_drop_spread": "chi_drop"}
assert set(QUANTITIES) == set(RUN_QUANTITIES) | set(CROSS_RUN)
#: what a target file's [runs] table and [[target]] entries default to
RUNS_DEFAULTS = {"velocity": 5.0, "duration": 200.0}
TARGET_DEFAULTS = {
    "quantity": None,
    "velocity": None,
    "tolerance": 0.0,
    "group": "paper",
    "role": "target",
    "source": "",
}

#: the solver settings of a calibration: radau5 at rtol 1e-6 gives the same claim quantities
#: to 4 digits as the default 1e-8 at half the cost (docs/reproduction.md); output every 0.05 s;
#: a run needing more than 100000 steps (15x a stick-slip run at 8 MPa) counts as failed
SOLVER = {"method": None, "rtol": 1e-6, "dt": 0.05, "max_steps": 100_000}
#: search box: name -> (low, high, log axis?), the plausible ranges of
#: :data:`stzlab.model.ranges.PARAMETER_RANGES` (one table): the values the paper leaves open or
#: may have misprinted (r, r0, p1), Table 1's other "B" parameters, and its "P" ones.
OPEN = {n: PARAMETER_RANGES[n] for n in ("r", "r0", "p1")}
B_PARAMS = {n: PARAMETER_RANGES[n] for n in ("mu1", "mu2", "B", "chi2", "G0", "G1", "chi4")}
P_PARAMS = {n: PARAMETER_RANGES[n] for n in ("R0", "eps0", "epsZ", "eps1", "chihat0")}
BOX = {**OPEN, **B_PARAMS, **P_PARAMS}
#: longest output a run may ask for (rows), checked before any work
MAX_ROWS = 2_000_000


@dataclass(frozen=True)
class Target:
    name: str
    quantity: str
    runs: tuple
    lo: float
    hi: float
    source: str = ""
    velocity: float = None  # µm/s; None = the [runs] velocity
    group: str = "paper"
    role: str = "target"  # "target": calibrated on (scored); "prediction": held out (reported only)

    @property
    def scale(self):
        if math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo:
            return self.hi - self.lo
        bound = self.lo if math.isfinite(self.lo) else self.hi
        return max(abs(bound), 1.0) if self.quantity != "recurrence_slope" else 1.0

    @property
    def run_keys(self):
        """Keys of this target's runs in ``evaluate(...)['per_run']``."""
        return [run_key(p, self.velocity) for p in self.runs]

    def signed_distance(self, value):
        """Signed distance of ``value`` to [lo, hi] in units of the scale (band widths, or
        relative to a one-sided bound): 0 inside, > 0 above, < 0 below, NaN when undefined."""
        if value is None or not math.isfinite(value):
            return math.nan
        if value < self.lo:
            return (value - self.lo) / self.scale
        if value > self.hi:
            return (value - self.hi) / self.scale
        return 0.0

    def misfit(self, value):
        """0 inside [lo, hi]; distance outside over the scale; 1 + 1 when undefined (NaN)."""
        if value is None or not math.isfinite(value):
            return 2.0
        if value < self.lo:
            return (self.lo - value) / self.scale
        if value > self.hi:
            return (value - self.hi) / self.scale
        return 0.0


def run_key(normal_stress, velocity=None):
    """'8.0' for a run at the [runs] velocity, '8.0@5.81' for one at another velocity [µm/s]."""
    return str(float(normal_stress)) if velocity is None else f"{float(normal_stress)}@{float(velocity):g}"


@dataclass(frozen=True)
class Claims:
    normal_stresses: tuple
    velocity: float
    duration: float
    targets: tuple
    path: str = ""

    @property
    def runs(self):
        """{run key: (normal stress [MPa], velocity [µm/s])} of every run the targets need."""
        out = {run_key(p): (p, self.velocity) for p in self.normal_stresses}
        for tg in self.targets:
            for p, key in zip(tg.runs, tg.run_keys):
                out.setdefault(key, (p, tg.velocity or self.velocity))
        return out

    @property
    def groups(self):
        return sorted({t.group for t in self.targets})


def _number(value, what):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _read(path):
    path = pathlib.Path(path)
    if not path.is_file():
        raise ParameterError(f"{path}: target file not found" + (" (it is a directory)" if path.is_dir() else ""))
    try:
        return tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc})") from None


def _runs(path, doc):
    runs = doc["runs"] if "runs" in doc else {}
    if not isinstance(runs, dict) or not isinstance(runs["normal_stress"] if "normal_stress" in runs else None, list):
        raise ParameterError(f"{path}: [runs] needs normal_stress = [MPa, ...] and numeric velocity, duration")
    if "transient" in runs:
        raise ParameterError(
            f"{path}: [runs] transient: late events are the events after the first "
            f"(docs/events.md §Statistics); remove the key"
        )
    runs = {**RUNS_DEFAULTS, **runs}
    pressures = tuple(_number(p, f"{path}: [runs] normal_stress") for p in runs["normal_stress"])
    velocity = _number(runs["velocity"], f"{path}: [runs] velocity [µm/s]")
    duration = _number(runs["duration"], f"{path}: [runs] duration [s]")
    if not pressures or min(pressures) <= 0 or velocity <= 0 or duration <= 0:
        raise ParameterError(f"{path}: [runs] must have positive normal stresses, velocity and duration")
    for name, value in [("normal_stress", p) for p in pressures] + [("velocity", velocity)]:
        if units.implausible(name, value):  # the lab limits of every edge (units.LAB_LIMITS)
            raise ParameterError(f"{path}: [runs] {name} {units.implausible(name, value)}; give MPa and µm/s")
    if duration / SOLVER["dt"] > MAX_ROWS:
        raise ParameterError(
            f"{path}: [runs] duration {duration:g} s is too long: more than {MAX_ROWS} output rows "
            f"at {SOLVER['dt']:g} s (at most {MAX_ROWS * SOLVER['dt']:g} s)"
        )
    return pressures, velocity, duration


def _target(where, t, pressures):
    if not isinstance(t, dict):
        raise ParameterError(f"{where}: each [[target]] must be a table, got {t!r}")
    t = {**TARGET_DEFAULTS, "runs": list(pressures), **t}
    q = t["quantity"]
    if q not in QUANTITIES:
        raise ParameterError(f"{where}: unknown quantity {q!r}; known: {', '.join(QUANTITIES)}")
    v = t["velocity"]
    v = None if v is None else _number(v, f"{where}: velocity [µm/s]")
    if v is not None and v <= 0:
        raise ParameterError(f"{where}: velocity {v:g} µm/s must be > 0")
    if v is not None and units.implausible("velocity", v):
        raise ParameterError(f"{where}: velocity {units.implausible('velocity', v)}; give µm/s")
    runs = t["runs"]
    if not isinstance(runs, list) or not runs:
        raise ParameterError(f"{where}: runs must be a non-empty list of normal stresses [MPa]")
    tr = tuple(_number(p, f"{where}: runs") for p in runs)
    if v is None:
        missing = [p for p in tr if p not in pressures]
        if missing:
            raise ParameterError(f"{where}: runs {missing} are not in [runs] normal_stress {list(pressures)}")
    elif min(tr) <= 0:
        raise ParameterError(f"{where}: runs must be positive normal stresses [MPa]")
    if "value" in t:
        value, tol = _number(t["value"], f"{where}: value"), _number(t["tolerance"], f"{where}: tolerance")
        lo, hi = value - abs(tol), value + abs(tol)
    else:
        lo = _number(t["min"], f"{where}: min") if "min" in t else -math.inf
        hi = _number(t["max"], f"{where}: max") if "max" in t else math.inf
    if not lo <= hi or (lo == -math.inf and hi == math.inf):
        raise ParameterError(f"{where}: give min and/or max, or value and tolerance, with min <= max")
    group = t["group"]
    if not isinstance(group, str) or not group:
        raise ParameterError(f"{where}: group must be a name")
    role = t["role"]
    if role not in ROLES:
        raise ParameterError(f"{where}: role {role!r} must be one of {', '.join(ROLES)}")
    return Target(str(t["name"] if "name" in t else q), q, tr, lo, hi, str(t["source"]), v, group, role)


def load_targets(path):
    """Claims from a TOML target file; every problem is reported with the file and target."""
    doc = _read(path)
    pressures, velocity, duration = _runs(path, doc)
    entries = doc["target"] if "target" in doc else []
    if not isinstance(entries, list):
        raise ParameterError(f"{path}: target must be an array of tables ([[target]] entries), got {entries!r}")
    targets = [_target(f"{path}: target {i + 1} ({_entry_name(t)})", t, pressures) for i, t in enumerate(entries)]
    if not targets:
        raise ParameterError(f"{path}: no [[target]] entries")
    names = [t.name for t in targets]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ParameterError(f"{path}: target names must be unique; repeated: {', '.join(dup)}")
    return Claims(pressures, velocity, duration, tuple(targets), str(path))


def _entry_name(t):
    """How a [[target]] entry is named in a message: its name, 'unnamed', or the value itself."""
    return (t["name"] if "name" in t else "unnamed") if isinstance(t, dict) else repr(t)


def _screened(params, normal_stress, velocity):
    """True when the linear-stability prediction says steady sliding is clearly stable (no stick-slip)."""
    from ..model.mapping import SCREEN_MARGIN, linear_stability

    ratio, _ = linear_stability(params, units.mpa_to_pa(normal_stress), units.um_per_s_to_m_per_s(velocity))
    return bool(ratio > SCREEN_MARGIN)  # NaN (no prediction) is never screened


def run_quantities(params, normal_stress, claims, velocity=None, screen=False, solver=None):
    """Every per-run quantity (a RunQuantities) for one run at normal_stress [MPa], velocity [µm/s].

    screen: skip the integration when the linear-stability prediction says stable (the run
    then has 0 events and the event quantities are undefined; ``screened`` is True).
    """
    velocity = velocity or claims.velocity
    solver = {**SOLVER, **(solver or {})}
    if screen and _screened(params, normal_stress, velocity):
        return RunQuantities(n_events=0.0, screened=True)
    load = constant_rate(velocity=velocity, normal_stress=normal_stress, duration=claims.duration)
    res = simulate(
        params, load, method=solver["method"], rtol=solver["rtol"], dt=solver["dt"], max_steps=solver["max_steps"]
    )
    if not res.ok:
        return RunQuantities(failed=res.message)
    return RunQuantities(**_event_quantities(res, params, normal_stress, velocity))


def _event_quantities(res, params, normal_stress, velocity):
    """Quantities from the model-native catalogue with :mod:`stzlab.events.stats` (late =
    after the first event) and the simulated plastic rate: {quantity: value} of those defined."""
    cat = native_catalogue(res)
    st = late_statistics(cat)
    q = {"n_events": float(st["n_late"])}
    if st["n_late"]:
        q.update({k: st[k] for k in ("recurrence", "stress_drop", "mu_drop", "mu_peak", "mu_trough", "thickness_drop")})
        q["chi_drop"] = chi_drop(st["thickness_drop"], params.h1)
        q["chi_rise_fraction"] = st["dilation_fraction"]
        q["loading_rate"] = loading_slopes(res.t, res.y[:, 0] * normal_stress, cat)[1]
    stick = stick_mask(res.t, cat)
    if np.any(stick):
        gdot = units.um_per_s_to_m_per_s(velocity) / params.h
        q["stick_rate_ratio"] = float(np.median(res.gdot_pl[stick]) / gdot)
    return q


def cross_run(quantity, points):
    """A cross-run quantity from [(normal stress [MPa], per-run value)] (NaNs dropped)."""
    if quantity == "recurrence_slope":
        return recurrence_slope([p for p, _ in points], [v for _, v in points])
    pts = [(p, v) for p, v in points if math.isfinite(v)]
    if len(pts) < len(points) or len(pts) < 2:
        return math.nan
    vals = np.array([v for _, v in pts])
    return float((vals.max() - vals.min()) / vals.mean()) if vals.mean() > 0 else math.nan


def evaluate(params, claims, screen=False, solver=None):
    """An Evaluation: quantities per run, misfit per target, claims met per group and the total
    score (sum of squared misfits)."""
    per_run = {key: run_quantities(params, p, claims, v, screen, solver) for key, (p, v) in claims.runs.items()}
    ev = Evaluation(per_run=per_run, screened=sum(q.screened for q in per_run.values()))
    return ev.rescored(score(per_run, claims))


def worst_distance(distances):
    """The signed distance of largest magnitude (the worst run); NaN when one is undefined."""
    if any(not math.isfinite(d) for d in distances):
        return math.nan
    return max(distances, key=abs) if distances else math.nan


def score(per_run, claims):
    """Misfits, signed distances (worst run), claims met and score of per-run quantities
    ({run key: RunQuantities}) against ``claims``, a Score; a logged evaluation can be re-scored against
    edited targets this way. The score is the graded total Σ misfit² over the targets of role
    "target" (misfit: mean over runs of the distance outside the bounds in band widths; 2 when
    undefined); ``n_met`` counts those met and ``passed`` says all are, ``predictions_met``
    counts the held-out claims met, ``met`` every claim met per group."""
    cross, misfits, distances = {}, {}, {}
    for tg in claims.targets:
        if tg.quantity in CROSS_RUN:
            base = CROSS_RUN[tg.quantity]
            value = cross_run(tg.quantity, [(p, per_run[k].value(base)) for p, k in zip(tg.runs, tg.run_keys)])
            cross[tg.name] = value
            misfits[tg.name] = tg.misfit(value)
            distances[tg.name] = tg.signed_distance(value)
        else:
            values = [per_run[k].value(tg.quantity) for k in tg.run_keys]
            misfits[tg.name] = float(np.mean([tg.misfit(v) for v in values]))
            distances[tg.name] = worst_distance([tg.signed_distance(v) for v in values])
    slope = next((cross[t.name] for t in claims.targets if t.quantity == "recurrence_slope"), math.nan)
    met = {g: sum(misfits[t.name] == 0 for t in claims.targets if t.group == g) for g in claims.groups}
    fitted = [t.name for t in claims.targets if t.role == "target"]
    held = [t.name for t in claims.targets if t.role == "prediction"]
    return Score(
        recurrence_slope=slope,
        cross=cross,
        misfits=misfits,
        distances=distances,
        met=met,
        n_met=sum(misfits[n] == 0 for n in fitted),
        predictions_met=sum(misfits[n] == 0 for n in held),
        score=float(sum(misfits[n] ** 2 for n in fitted)),
        passed=all(misfits[n] == 0 for n in fitted),
    )
