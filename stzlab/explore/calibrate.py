"""Calibration of STZ parameters to stated claims (targets) across several runs.

A target file (TOML, e.g. ``data/paper_claims.toml``) lists the runs (normal stresses,
velocity, duration) and targets: a ``quantity`` measured on some runs, with
``min``/``max`` bounds or a ``value`` ± ``tolerance``. :func:`evaluate` simulates every run
for one parameter set and scores each target: misfit 0 when it holds, else the distance
outside its bounds divided by the target's scale. The search (:func:`search`) is global
(a scrambled Sobol sample of the parameter box, in parallel) then local (lmfit Nelder-Mead
from the best sets); every evaluated set is appended to a JSON-lines log and a rerun with
the same log resumes where it stopped.
"""

import json
import math
import os
import pathlib
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from .. import units
from ..errors import ParameterError, StzlabError
from ..events import late_statistics, native_catalogue, recurrence_slope, stick_mask
from ..loading import constant_rate
from ..model.params import PARAMETER_RANGES, load_params, names
from ..integrate import simulate

#: quantities a target can constrain, with their unit (see docs/calibration.md)
QUANTITIES = {
    "n_events": "",              # slip events after the first
    "recurrence": "s",           # mean interval between late event onsets
    "stress_drop": "MPa",        # mean p (mu_peak - mu_trough) of late events
    "thickness_drop": "µm",      # mean h1 (chi at onset - chi at end) of late events (eq (18))
    "chi_rise_fraction": "",     # fraction of late stick phases over which chi rises (the layer dilates)
    "chi_drop": "",              # mean chi drop during late events
    "stick_rate_ratio": "",      # median gdot_pl / gdot over late stick phases
    "recurrence_slope": "s/MPa", # least-squares slope of recurrence vs normal stress (across runs)
}

#: default search box: Table 1's "B" parameters, r, r0, p1 (model.params.PARAMETER_RANGES)
DEFAULT_BOX = PARAMETER_RANGES


@dataclass(frozen=True)
class Target:
    name: str
    quantity: str
    runs: tuple
    lo: float
    hi: float
    source: str = ""

    @property
    def scale(self):
        if math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo:
            return self.hi - self.lo
        bound = self.lo if math.isfinite(self.lo) else self.hi
        return max(abs(bound), 1.0) if self.quantity != "recurrence_slope" else 1.0

    def misfit(self, value):
        """0 inside [lo, hi]; distance outside over the scale; 1 + 1 when undefined (NaN)."""
        if value is None or not math.isfinite(value):
            return 2.0
        if value < self.lo:
            return (self.lo - value) / self.scale
        if value > self.hi:
            return (value - self.hi) / self.scale
        return 0.0


@dataclass(frozen=True)
class Claims:
    normal_stresses: tuple
    velocity: float
    duration: float
    targets: tuple
    path: str = ""


def load_targets(path):
    """Claims from a TOML target file; every problem is reported with the file and target."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ParameterError(f"{path}: target file not found")
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc})") from None
    runs = doc.get("runs", {})
    try:
        pressures = tuple(float(p) for p in runs["normal_stress"])
        velocity, duration = float(runs.get("velocity", 5.0)), float(runs.get("duration", 200.0))
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"{path}: [runs] needs normal_stress = [MPa, ...] and numeric velocity, duration") from None
    if "transient" in runs:
        raise ParameterError(f"{path}: [runs] transient: late events are the events after the first "
                             f"(docs/events.md §Statistics); remove the key")
    if not pressures or min(pressures) <= 0 or velocity <= 0 or duration <= 0:
        raise ParameterError(f"{path}: [runs] must have positive normal stresses, velocity and duration")
    targets = []
    for i, t in enumerate(doc.get("target", [])):
        where = f"{path}: target {i + 1} ({t.get('name', 'unnamed')})"
        q = t.get("quantity")
        if q not in QUANTITIES:
            raise ParameterError(f"{where}: unknown quantity {q!r}; known: {', '.join(QUANTITIES)}")
        tr = tuple(float(p) for p in t.get("runs", pressures))
        missing = [p for p in tr if p not in pressures]
        if missing:
            raise ParameterError(f"{where}: runs {missing} are not in [runs] normal_stress {list(pressures)}")
        if "value" in t:
            lo, hi = float(t["value"]) - float(t.get("tolerance", 0.0)), float(t["value"]) + float(t.get("tolerance", 0.0))
        else:
            lo, hi = float(t.get("min", -math.inf)), float(t.get("max", math.inf))
        if not lo <= hi or (lo == -math.inf and hi == math.inf):
            raise ParameterError(f"{where}: give min and/or max, or value and tolerance, with min <= max")
        targets.append(Target(t.get("name", q), q, tr, lo, hi, t.get("source", "")))
    if not targets:
        raise ParameterError(f"{path}: no [[target]] entries")
    return Claims(pressures, velocity, duration, tuple(targets), str(path))


def run_quantities(params, normal_stress, claims):
    """Every quantity of QUANTITIES (except the cross-run slope) for one run, from its
    model-native catalogue and :func:`stzlab.events.late_statistics` (late = after the
    first event)."""
    load = constant_rate(velocity=claims.velocity, normal_stress=normal_stress, duration=claims.duration)
    res = simulate(params, load, dt=0.05)
    q = {k: math.nan for k in QUANTITIES}
    if not res.ok:
        q["failed"] = res.message
        return q
    cat = native_catalogue(res)
    st = late_statistics(cat)
    q["n_events"] = float(st["n_late"])
    if st["n_late"]:
        q["stress_drop"], q["thickness_drop"], q["recurrence"] = st["stress_drop"], st["thickness_drop"], st["recurrence"]
        q["chi_drop"] = st["thickness_drop"] / units.m_to_um(params.h1)
        q["chi_rise_fraction"] = st["dilation_fraction"]
    stick = stick_mask(res.t, cat)
    if np.any(stick):
        gdot = units.um_per_s_to_m_per_s(claims.velocity) / params.h
        q["stick_rate_ratio"] = float(np.median(res.gdot_pl[stick]) / gdot)
    return q


def evaluate(params, claims):
    """Quantities per run, misfit per target and the total score (sum of squared misfits)."""
    per_run = {p: run_quantities(params, p, claims) for p in claims.normal_stresses}
    slope = math.nan
    misfits = {}
    for tg in claims.targets:
        if tg.quantity == "recurrence_slope":
            slope = recurrence_slope(tg.runs, [per_run[p]["recurrence"] for p in tg.runs])
            misfits[tg.name] = tg.misfit(slope)
        else:
            misfits[tg.name] = float(np.mean([tg.misfit(per_run[p][tg.quantity]) for p in tg.runs]))
    score = float(sum(m * m for m in misfits.values()))
    return dict(per_run={str(k): v for k, v in per_run.items()}, recurrence_slope=slope, misfits=misfits,
                score=score, passed=all(m == 0 for m in misfits.values()))


def _to_params(x, box, base_spec, base_over):
    over = dict(base_over)
    over.update({k: float(v) for k, v in x.items() if k in box})
    return load_params(base_spec, over)


def _evaluate_point(args):
    """Worker: (index, stage, x, box, base spec, base overrides, claims) -> log record."""
    index, stage, x, box, base_spec, base_over, claims = args
    t0 = time.perf_counter()
    try:
        params = _to_params(x, box, base_spec, base_over)
    except StzlabError as exc:
        return dict(index=index, stage=stage, x=x, score=math.inf, passed=False, error=str(exc), wall=0.0)
    out = evaluate(params, claims)
    return dict(index=index, stage=stage, x=x, wall=time.perf_counter() - t0, **out)


def sobol_points(box, n, seed=0):
    """n points of a scrambled Sobol sequence mapped into the box (log axes in log space)."""
    from scipy.stats import qmc

    u = qmc.Sobol(d=len(box), scramble=True, seed=seed).random(n)
    pts = []
    for row in u:
        x = {}
        for (name, (lo, hi, log)), v in zip(box.items(), row):
            x[name] = float(math.exp(math.log(lo) + v * (math.log(hi) - math.log(lo))) if log else lo + v * (hi - lo))
        pts.append(x)
    return pts


def read_log(path):
    """Records of a calibration log (JSON lines); a truncated last line is ignored."""
    path = pathlib.Path(path)
    if not path.exists():
        return []
    recs = []
    for line in path.read_text().splitlines():
        try:
            recs.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return recs


def _append(path, rec):
    with open(path, "a") as fh:
        fh.write(json.dumps(rec, default=float, allow_nan=True) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def search(claims, log_path, box=None, base_spec="table1", base_over=None, n_global=256, n_local=120, n_starts=2,
           jobs=None, seed=0, progress=None):
    """Global (Sobol sample, parallel) then local (Nelder-Mead) search; returns the best record.

    Every evaluation is appended to ``log_path``; already-logged global indices are skipped,
    so a rerun resumes. ``progress(done, total)`` is called after each global evaluation.
    """
    box = dict(box or DEFAULT_BOX)
    bad = sorted(set(box) - set(names()))
    if bad:
        raise ParameterError(f"cannot vary unknown parameter(s) {', '.join(bad)}")
    base_over = dict(base_over or {})
    done = read_log(log_path)
    have = {r["index"] for r in done if r.get("stage") == "global"}
    pts = sobol_points(box, n_global, seed)
    todo = [(i, "global", x, box, base_spec, base_over, claims) for i, x in enumerate(pts) if i not in have]
    n_done = len(have)
    if todo:
        with ProcessPoolExecutor(max_workers=jobs or os.cpu_count()) as pool:
            for rec in pool.map(_evaluate_point, todo, chunksize=1):
                _append(log_path, rec)
                done.append(rec)
                n_done += 1
                if progress:
                    progress(n_done, n_global)
    best = sorted((r for r in done if math.isfinite(r["score"])), key=lambda r: r["score"])
    for start in best[:n_starts]:
        if start["score"] == 0:
            break
        local_refine(start, claims, log_path, box, base_spec, base_over, n_local, done)
    best = min((r for r in done if math.isfinite(r["score"])), key=lambda r: (r["score"], -r.get("index", 0)))
    return best


def local_refine(start, claims, log_path, box, base_spec, base_over, max_nfev, done):
    """lmfit Nelder-Mead on the score from a start record, in the box (log axes in log space)."""
    import lmfit

    pars = lmfit.Parameters()
    for name, (lo, hi, log) in box.items():
        v = start["x"][name]
        if log:
            pars.add(f"log_{name}", value=math.log(v), min=math.log(lo), max=math.log(hi))
        else:
            pars.add(name, value=v, min=lo, max=hi)
    counter = [max((r.get("index", 0) for r in done), default=0) + 1]

    def objective(p):
        x = {name: (math.exp(p[f"log_{name}"].value) if log else p[name].value) for name, (_, _, log) in box.items()}
        rec = _evaluate_point((counter[0], "local", x, box, base_spec, base_over, claims))
        counter[0] += 1
        _append(log_path, rec)
        done.append(rec)
        return rec["score"] if math.isfinite(rec["score"]) else 1e6

    lmfit.minimize(objective, pars, method="nelder", max_nfev=max_nfev)
