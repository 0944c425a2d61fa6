"""Base rates of predictions: how often the calibration's logged target-meeting sets pass them.

A prediction of a figure drawn with a calibrated preset can fail only if meeting the
preset's calibration targets does not already imply it. Every parameter set a calibration
evaluated is logged with its per-run quantities (``reports/calibration/*log*.jsonl(.gz)``
and the searches that made ``paper-calibrated``, ``paper_calibrated_search/``). The
*target-meeting* sets are the logged sets that meet every calibration target the preset
itself meets (``paper-calibrated`` misses its thickness target at 4 MPa, so its
target-meeting sets are those with its regime: stick-slip at 4-8 MPa, steady sliding at
2 MPa, recurrence 10-20 s at 8 MPa). :func:`base_rates` re-scores the logged sets against
the current targets (:func:`stzlab.explore.calibrate.score`) and gives per target the share
of the target-meeting sets that meet it; quantities the logs lack (plastic rates, slopes,
slip duration) come from ``prediction_log.jsonl.gz`` (``benchmarks/prediction_base_rates.py``
reruns the target-meeting sets). A prediction whose base rate is at least :data:`IMPLIED` is
"implied by the targets": shown, not counted (docs/reproduce.md §Verdicts).
"""

import dataclasses
import functools
import gzip
import json
import math
import pathlib

from ..explore import calibrate
from ..explore.records import RunQuantities
from ..model.presets import PRESET_DIR, load_params
from .protocols import repository_path

#: a prediction met by at least this share of the target-meeting logged sets is implied by
#: the targets and does not count toward a verdict
IMPLIED = 0.9
#: fewest target-meeting logged sets for a base rate (fewer: no base rate)
MIN_SETS = 10
#: the log of quantities the calibration logs lack (benchmarks/prediction_base_rates.py)
PREDICTION_LOG = "prediction_log.jsonl.gz"


def calibrated_on(preset):
    """Names of the calibration targets the preset was calibrated on: the ``_calibrated_on``
    list of its file (a bundled preset name or a JSON path; ``[]`` for a reference calibrated
    on nothing). A file that does not say (a hand-tuned set, a ``fit stz --out`` result) is
    taken as calibrated on every claim (None): nothing it shows can then be called a
    prediction."""
    path = PRESET_DIR / f"{preset}.json"
    path = path if path.is_file() else pathlib.Path(str(preset))
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict):
        return None
    names = doc.get("_calibrated_on")
    return frozenset(names) if isinstance(names, list) else None


def _root(root=None):
    return pathlib.Path(root) if root else repository_path("reports", "calibration")


def log_files(root=None):
    """The calibration logs (sorted): ``*log*.jsonl(.gz)`` in ``reports/calibration`` and the
    searches that made ``paper-calibrated`` (``paper_calibrated_search/*.jsonl.gz``)."""
    root = _root(root)
    found = list(root.glob("*log*.jsonl*")) + list(root.glob("paper_calibrated_search/*.jsonl*"))
    return sorted(p for p in found if p.name.endswith((".jsonl", ".jsonl.gz")) and p.name != PREDICTION_LOG)


def _lines(path):
    opener = gzip.open if path.name.endswith(".gz") else open
    with opener(path, "rt", encoding="utf-8") as fh:
        for line in fh:
            try:
                yield json.loads(line)
            except ValueError:
                continue


@dataclasses.dataclass(frozen=True)
class LoggedSet:
    """One logged parameter set: its base parameters (the log header's, {} = Table 1), the
    varied values ``x``, and the misfit per target it was evaluated on."""

    base: dict
    x: dict
    misfits: dict
    velocity_exponent: float = math.nan  # of the recurrence at 8 MPa, 5 -> 5.81 µm/s (when logged)


def _velocity_exponent(runs):
    """d log(recurrence) / d log(v) from a logged set's 8 MPa runs at 5 and 5.81 µm/s."""
    try:
        a, b = float(runs["8.0"]["recurrence"]), float(runs["8.0@5.81"]["recurrence"])
    except (KeyError, TypeError, ValueError):
        return math.nan
    if not (math.isfinite(a) and math.isfinite(b) and a > 0 and b > 0):
        return math.nan
    return math.log(b / a) / math.log(5.81 / 5.0)


def _present(claims, doc_runs):
    """The targets whose runs and quantity a logged per_run (raw JSON) has."""
    out = []
    for t in claims.targets:
        q = calibrate.CROSS_RUN.get(t.quantity, t.quantity)
        if all(k in doc_runs and (q in doc_runs[k] or doc_runs[k].get("screened")) for k in t.run_keys):
            out.append(t)
    return tuple(out)


@functools.cache
def logged_sets(files, targets_path):
    """Every logged set in ``files`` re-scored against the targets at ``targets_path``, over the
    targets its log has (older logs lack the record's run at 5.81 µm/s or some quantities)."""
    claims = calibrate.load_targets(targets_path)
    subsets, out = {}, []
    for path in files:
        base = {}
        for doc in _lines(pathlib.Path(path)):
            if doc.get("kind") == "header":
                base = dict(doc.get("params") or {})
                continue
            if doc.get("kind", "eval") != "eval" or not isinstance(doc.get("per_run"), dict):
                continue
            runs = doc["per_run"]
            sig = tuple(sorted((k, tuple(sorted(v))) for k, v in runs.items()))
            if sig not in subsets:
                subsets[sig] = dataclasses.replace(claims, targets=_present(claims, runs))
            per_run = {k: RunQuantities.from_json(q) for k, q in runs.items()}
            misfits = calibrate.score(per_run, subsets[sig]).misfits
            out.append(LoggedSet(base, dict(doc.get("x") or {}), misfits, _velocity_exponent(runs)))
    return tuple(out)


def _targets_path(targets=None):
    return str(targets or repository_path("data", "paper_claims.toml"))


@functools.cache
def preset_met(preset, targets=None):
    """The calibration targets ``preset`` was calibrated on that it meets (a frozenset; empty
    for a reference calibrated on nothing): one evaluation of the preset (a few seconds)."""
    names = calibrated_on(preset)
    if not names:
        return frozenset()
    claims = calibrate.load_targets(_targets_path(targets))
    res = calibrate.evaluate(load_params(preset), claims)
    return frozenset(n for n in names if res.misfits.get(n) == 0)


def meeting_sets(met, files=None, targets=None):
    """[(base, x)] of the distinct logged sets that meet every target in ``met``."""
    files = tuple(str(f) for f in (files or log_files()))
    seen, out = set(), []
    for s in logged_sets(files, _targets_path(targets)):
        key = json.dumps([s.base, s.x], sort_keys=True)
        if key not in seen and all(s.misfits.get(n, math.inf) == 0 for n in met):
            seen.add(key)
            out.append((s.base, s.x))
    return out


#: a target whose presence says the log has the record's run at 5.81 µm/s
RECORD_RECURRENCE = "record: recurrence 9.66 s"
#: the exponent band of the "recurrence ∝ 1/v" prediction (claims.STATED["velocity_exponent"])
VELOCITY_EXPONENT = (-1.25, -0.75)
#: predictions on quantities of prediction_log.jsonl.gz: {name: (quantity, test)}
EXTRA = {
    "peak plastic rate >= 10x imposed": ("peak_rate_ratio", lambda v: v >= 10.0),
    "stick plastic rate never 0": ("min_rate_ratio", lambda v: v > 0.0),
    "stick slope below initial slope": ("slope_ratio", lambda v: v < 1.0),
}


def _extra_rates(met, root=None):
    """{EXTRA name: share} from the prediction log, over its sets logged for ``met``."""
    path = _root(root) / PREDICTION_LOG
    if not path.is_file():
        return {}
    rows = [
        d["quantities"]
        for d in _lines(path)
        if frozenset(d.get("targets_met", ())) == met and "failed" not in d.get("quantities", {"failed": 1})
    ]
    out = {}
    for name, (q, test) in EXTRA.items():
        vals = [r[q] for r in rows if isinstance(r.get(q), (int, float))]
        if len(vals) >= MIN_SETS:
            out[name] = sum(bool(math.isfinite(v) and test(v)) for v in vals) / len(vals)
    return out


def rates_for(met, files=None, targets=None, root=None):
    """({target or derived name: share of the logged sets meeting every target in ``met`` that
    also meet it}, number of such sets); ``root``: the directory of the prediction log
    (default reports/calibration). A name evaluated on fewer than MIN_SETS of them has no base
    rate (left out)."""
    files = tuple(str(f) for f in (files or log_files()))
    sets = [s for s in logged_sets(files, _targets_path(targets)) if all(s.misfits.get(n, math.inf) == 0 for n in met)]
    meeting = [s.misfits for s in sets]
    out = {}
    lo, hi = VELOCITY_EXPONENT
    exps = [s.velocity_exponent for s in sets if RECORD_RECURRENCE in s.misfits]
    if len(exps) >= MIN_SETS:  # a set whose 5.81 µm/s run has no recurrence fails the prediction
        out["recurrence ~ 1/v"] = sum(math.isfinite(e) and lo <= e <= hi for e in exps) / len(exps)
    for name in sorted({n for m in meeting for n in m}):
        have = [m[name] == 0 for m in meeting if name in m]
        if len(have) >= MIN_SETS:
            out[name] = sum(have) / len(have)
    out.update(_extra_rates(met, root))
    return out, len(meeting)


@functools.cache
def base_rates(preset, files=None, targets=None):
    """:func:`rates_for` the calibration targets ``preset`` meets (:func:`preset_met`);
    ({}, 0) for a preset calibrated on nothing."""
    met = preset_met(preset, targets)
    if not met:
        return {}, 0
    return rates_for(met, files, targets)
