"""Targeted Nelder-Mead searches behind the `paper-calibrated` preset (docs/reproduction.md).

Each run varies r0 and at most three of Table 1's B parameters (or r) inside a sub-box of
``stzlab.model.ranges.PARAMETER_RANGES``, from a set that already stick-slips, and minimises a
graded objective on the four runs of data/paper_claims.toml (2, 4, 6, 8 MPa, 5 µm/s, 200 s):

  10 Σ_{4,6,8 MPa} (max(0, 3 - n)/3)²       stick-slip: at least 3 events after the first
  + n(2 MPa)²                               steady sliding at 2 MPa
  + 50 (max(0, rec_low - T8, T8 - 19.5)/10)²   recurrence at 8 MPa in band (4 if undefined)
  + ((mean Δh over 4-8 MPa - 12)/3)²        thickness drop about 12 µm
  + w Σ_p (max(0, |Δh_p - 12| - 3)/3)²      optional: each pressure in 9-15 µm

The recurrence at 4 and 6 MPa is not in the objective: it is held out (a prediction). Every
evaluation is appended to a JSON-lines log ({x, per_run, objective}); the verdict script
(benchmarks/calibration_verdict.py --search-log ...) re-evaluates the best sets of each log
in full and picks the preset by the calibration's stated rule.

Usage: python benchmarks/paper_calibrated_search.py NAMES START LOG [--max-evals N]
       [--rec-low 10.2] [--per-run-weight 0] [--p1-low 20]
e.g.   python benchmarks/paper_calibrated_search.py r0,p1,B,mu1 0.01034,35.94,22.93,0.3217 log.jsonl
"""

import argparse
import dataclasses
import json
import math

import numpy as np
from scipy.optimize import minimize

from stzlab.errors import StzlabError
from stzlab.explore import calibrate as C
from stzlab.model.presets import load_params
from stzlab.model.ranges import PARAMETER_RANGES, check_independent

ROOT_CLAIMS = "data/paper_claims.toml"
#: the sub-box searched: PARAMETER_RANGES, with r0 and p1 narrowed to where sets stick-slip
BOX = {**PARAMETER_RANGES, "r0": (5e-4, 2e-2, True), "p1": (20.0, 1e5, True)}
QUANTITIES = ("n_events", "recurrence", "thickness_drop", "stick_rate_ratio", "chi_drop")


def paper_claims():
    claims = C.load_targets(ROOT_CLAIMS)
    return dataclasses.replace(claims, targets=tuple(t for t in claims.targets if t.group == "paper"))


def evaluate(x, claims):
    """{x, per_run: {run: {quantity: value}}} of Table 1 with ``x``, or {x, error}."""
    try:
        params = load_params("table1", x)
    except StzlabError as exc:
        return {"x": x, "error": str(exc)}
    res = C.evaluate(params, claims, screen=True)
    return {"x": x, "per_run": {k: {q: v.value(q) for q in QUANTITIES} for k, v in res.per_run.items()}}


def objective(rec, rec_low=10.2, per_run_weight=0.0):
    """The graded objective of the module docstring (lower is better)."""
    if "per_run" not in rec:
        return 1e3
    pr = rec["per_run"]
    d = sum(10 * (max(0.0, 3 - pr[k]["n_events"]) / 3) ** 2 for k in ("4.0", "6.0", "8.0"))
    d += pr["2.0"]["n_events"] ** 2
    t8 = pr["8.0"]["recurrence"]
    d += 4.0 if not math.isfinite(t8) else 50 * (max(0.0, rec_low - t8, t8 - 19.5) / 10) ** 2
    th = [pr[k]["thickness_drop"] for k in ("4.0", "6.0", "8.0")]
    if not all(map(math.isfinite, th)):
        return d + ((60 - 12) / 3) ** 2
    d += ((np.mean(th) - 12) / 3) ** 2
    return d + per_run_weight * sum(max(0.0, abs(t - 12) - 3) ** 2 for t in th) / 9


def _to_unit(name, v, box):
    lo, hi, log = box[name]
    return math.log(v / lo) / math.log(hi / lo) if log else (v - lo) / (hi - lo)


def _from_unit(name, u, box):
    lo, hi, log = box[name]
    u = min(max(u, 0.0), 1.0)
    return math.exp(math.log(lo) + u * math.log(hi / lo)) if log else lo + u * (hi - lo)


def search(names, start, log, max_evals=150, rec_low=10.2, per_run_weight=0.0, p1_low=20.0):
    """Bounded Nelder-Mead (scipy) in the unit cube of ``names``; returns the best record."""
    check_independent(names)
    box = {**BOX, "p1": (p1_low, BOX["p1"][1], True)}
    claims, best = paper_claims(), {"objective": math.inf}
    with open(log, "a") as fh:

        def f(u):
            rec = evaluate({n: _from_unit(n, ui, box) for n, ui in zip(names, u)}, claims)
            rec["objective"] = objective(rec, rec_low, per_run_weight)
            fh.write(json.dumps(rec, default=float) + "\n")
            fh.flush()
            if rec["objective"] < best["objective"]:
                best.clear()
                best.update(rec)
            return rec["objective"]

        u0 = np.array([_to_unit(n, v, box) for n, v in zip(names, start)])
        simplex = [u0] + [u0 + np.eye(len(u0))[i] * (0.06 if u0[i] < 0.9 else -0.06) for i in range(len(u0))]
        minimize(
            f,
            u0,
            method="Nelder-Mead",
            bounds=[(0, 1)] * len(u0),
            options=dict(maxfev=max_evals, initial_simplex=np.array(simplex), xatol=1e-3, fatol=1e-3),
        )
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names")
    ap.add_argument("start")
    ap.add_argument("log")
    ap.add_argument("--max-evals", type=int, default=150)
    ap.add_argument("--rec-low", type=float, default=10.2)
    ap.add_argument("--per-run-weight", type=float, default=0.0)
    ap.add_argument("--p1-low", type=float, default=20.0)
    a = ap.parse_args()
    best = search(
        a.names.split(","),
        [float(v) for v in a.start.split(",")],
        a.log,
        a.max_evals,
        a.rec_low,
        a.per_run_weight,
        a.p1_low,
    )
    print(json.dumps(best, default=float))


if __name__ == "__main__":
    main()
