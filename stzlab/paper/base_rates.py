"""Base rates of predictions: how often independently sampled target-meeting sets pass them.

A prediction of a figure drawn with a calibrated preset can fail only if meeting the
preset's calibration targets does not already imply it. Every parameter set a calibration
evaluated is logged with its per-run quantities (``reports/calibration/*log*.jsonl(.gz)``
and the searches that made ``paper-calibrated``, ``paper_calibrated_search/``).

*The pool.* One pool serves every prediction of a preset: the distinct logged sets that are
independent samples of a search box (:func:`independent`: the global/Sobol lines) and meet
every calibration target the preset itself meets (``paper-calibrated`` misses its thickness
target at 4 MPa, so its target-meeting sets are those with its regime: stick-slip at 4-8 MPa,
steady sliding at 2 MPa, recurrence 10-20 s at 8 MPa). Local refinements (Nelder-Mead runs,
the staged search's ``local0``/``local1`` phases, hand-chosen starts, pruning) are left out:
their sets cluster round the point they refine, so a share over them measures that point's
neighbourhood, not what the targets imply. The base rate of a prediction is the share of the
pool that passes it, over the whole pool: a quantity some pool set lacks (an older log
without the record's run at 5.81 µm/s) has no base rate, rather than a rate over a smaller,
different pool. :func:`base_rates` re-scores the logged sets against the current targets
(:func:`stzlab.explore.calibrate.score`); quantities the logs lack (plastic rates, slopes,
slip duration) come from ``prediction_log.jsonl.gz`` (``benchmarks/prediction_base_rates.py``
reruns the target-meeting sets), joined to the pool by parameter set. A prediction whose base
rate is at least :data:`IMPLIED` is "implied by the targets": shown, not counted
(docs/reproduce.md §Verdicts). A rate of 0 (no target-meeting set passes) still counts: the
prediction could have passed (docs/reproduction.md, "Base rates").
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
    searches that made ``paper-calibrated`` (``paper_calibrated_search/*.jsonl.gz``); not the
    prediction log or the box logs (:data:`BOX_LOGS`), which hold no calibration runs."""
    root = _root(root)
    found = list(root.glob("*log*.jsonl*")) + list(root.glob("paper_calibrated_search/*.jsonl*"))
    own = {PREDICTION_LOG, *BOX_LOGS.values()}
    return sorted(p for p in found if p.name.endswith((".jsonl", ".jsonl.gz")) and p.name not in own)


def _lines(path):
    opener = gzip.open if path.name.endswith(".gz") else open
    with opener(path, "rt", encoding="utf-8") as fh:
        for line in fh:
            try:
                yield json.loads(line)
            except ValueError:
                continue


#: the log lines that sample a search box independently: ``phase`` (staged and start logs) or
#: ``stage`` (the first calibration log) "global", the Sobol points of a box
INDEPENDENT = "global"


def independent(doc):
    """Whether a log line is an independent sample of a search box (its ``phase`` or ``stage``
    is :data:`INDEPENDENT`), not a local refinement: the Nelder-Mead logs have neither field,
    the staged search's refinements are ``local0``/``local1``, its starts ``start``."""
    return doc.get("phase") == INDEPENDENT or doc.get("stage") == INDEPENDENT


@dataclasses.dataclass(frozen=True)
class LoggedSet:
    """One logged parameter set: its base parameters (the log header's, {} = Table 1), the
    varied values ``x``, the misfit per target it was evaluated on, and whether its line is an
    independent sample (:func:`independent`)."""

    base: dict
    x: dict
    misfits: dict
    independent: bool = False

    @property
    def key(self):
        """The set's identity (base and varied values), to drop repeats and join logs."""
        return json.dumps([self.base, self.x], sort_keys=True)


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
            out.append(LoggedSet(base, dict(doc.get("x") or {}), misfits, independent(doc)))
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


def pool(met, files=None, targets=None):
    """The pool of every base rate for targets ``met``: the distinct independently sampled
    logged sets (:func:`independent`) that meet every target in ``met`` (a tuple of LoggedSet)."""
    files = tuple(str(f) for f in (files or log_files()))
    seen, out = set(), []
    for s in logged_sets(files, _targets_path(targets)):
        if s.independent and s.key not in seen and all(s.misfits.get(n, math.inf) == 0 for n in met):
            seen.add(s.key)
            out.append(s)
    return tuple(out)


#: band of the recurrence's velocity exponent for "recurrence ~ 1/v": -1 within ±25 % (ours;
#: docs/reproduce.md §Verdicts); claims.STATED["velocity_exponent"] is this band
ONE_OVER_V = (-1.25, -0.75)


#: Fig 4's shape predictions (docs/reproduction.md, Fig 4; ours, fixed before their base rates
#: were computed). Pre-failure softening: the stick's early over late stress rate
#: (measures.stick_curvature) at least this at every p, i.e. the late rate at least 1/6 below
#: the early one, beyond the record's stick-phase loading-rate band (0.082 MPa/s ± 20 %).
SOFTENING_MIN = 1.2
#: dynamic friction the same at 4-8 MPa: max - min of the trough s/p at most this, the
#: record's trough-friction band (0.360 ± 0.03, data/paper_claims.toml)
TROUGH_SPREAD = 0.03
#: s/p drop the same at 4-8 MPa: (max - min)/mean at most this, the record's stress-drop band
#: (0.68 MPa ± 20 %) and Fig 6's "roughly independent of p" (claims.STATED["chi_rise_spread"])
DROP_SPREAD = 0.2

#: predictions on quantities of prediction_log.jsonl.gz: {name: (quantity, test)}
EXTRA = {
    "pre-failure softening at 4-8 MPa": ("softening", lambda v: v >= SOFTENING_MIN),
    "trough s/p the same at 4-8 MPa": ("trough_spread", lambda v: v <= TROUGH_SPREAD),
    "s/p drop the same at 4-8 MPa": ("drop_spread", lambda v: v <= DROP_SPREAD),
    "recurrence ~ 1/v": ("velocity_exponent", lambda k: ONE_OVER_V[0] <= k <= ONE_OVER_V[1]),
    "peak plastic rate >= 10x imposed": ("peak_rate_ratio", lambda v: v >= 10.0),
    "stick plastic rate never 0": ("min_rate_ratio", lambda v: v > 0.0),
    "stick slope below initial slope": ("slope_ratio", lambda v: v < 1.0),
}


def _extra_values(root=None):
    """{set key: quantities} of the prediction log (its failed reruns left out)."""
    path = _root(root) / PREDICTION_LOG
    if not path.is_file():
        return {}
    rows = (d for d in _lines(path) if "failed" not in d.get("quantities", {"failed": 1}))
    return {LoggedSet(dict(d.get("base") or {}), dict(d.get("x") or {}), {}).key: d["quantities"] for d in rows}


def _share(passes):
    """The share of True in ``passes`` (None entries: a set without the quantity), or None when
    some pool set lacks it or the pool is smaller than MIN_SETS."""
    if len(passes) < MIN_SETS or any(p is None for p in passes):
        return None
    return sum(passes) / len(passes)


def rates_for(met, files=None, targets=None, root=None):
    """({target or EXTRA name: share of the pool (:func:`pool`) that passes it}, pool size);
    ``root``: the directory of the prediction log (default reports/calibration). A name some
    pool set lacks, or any name when the pool has fewer than MIN_SETS sets, has no base rate
    (left out). "recurrence ~ 1/v" fits the exponent over its own velocities (4-6.5 µm/s),
    which the calibration logs do not hold: it comes from the prediction log's
    ``velocity_exponent`` (``benchmarks/prediction_base_rates.py --pool``)."""
    sets = pool(met, files, targets)
    out = {}
    for name in sorted({n for s in sets for n in s.misfits}):
        rate = _share([s.misfits[name] == 0 if name in s.misfits else None for s in sets])
        if rate is not None:
            out[name] = rate
    extra = _extra_values(root)
    for name, (q, test) in EXTRA.items():
        vals = [extra.get(s.key, {}).get(q) for s in sets]
        ok = [None if not isinstance(v, (int, float)) else bool(math.isfinite(v) and test(v)) for v in vals]
        rate = _share(ok)
        if rate is not None:
            out[name] = rate
    return out, len(sets)


@functools.cache
def base_rates(preset, files=None, targets=None):
    """:func:`rates_for` the calibration targets ``preset`` meets (:func:`preset_met`);
    ({}, 0) for a preset calibrated on nothing."""
    met = preset_met(preset, targets)
    if not met:
        return {}, 0
    return rates_for(met, files, targets)


# --- presets with a box log of their own -------------------------------------------------------
#: the band of eq (11)'s A/p at 8 MPa and 5 µm/s that table1-rho's rho was set on: the lab
#: range of rate-and-state a that the p655 report screens its fits against (reports/p655_rsf_fits.md;
#: p655's own fitted a: 0.0056-0.0078)
DIRECT_EFFECT_BAND = (0.003, 0.01)
#: {preset: its box log in reports/calibration} (benchmarks/table1_rho_box.py): claim verdicts
#: of independently sampled sets, for presets whose calibration the event logs do not cover
BOX_LOGS = {"table1-rho": "table1_rho_box_log.jsonl.gz"}


def meets_direct_effect(a_over_p):
    """Whether eq (11)'s A/p [-] lies in :data:`DIRECT_EFFECT_BAND` (table1-rho's target)."""
    return bool(DIRECT_EFFECT_BAND[0] <= a_over_p <= DIRECT_EFFECT_BAND[1])


@functools.cache
def _box_lines(preset, root=None):
    """The valid lines of a preset's box log (independent samples whose runs gave claims), ()
    for a preset without one or a missing log; read once for :func:`box_rates` and
    :func:`box_off_rates`."""
    name = BOX_LOGS.get(str(preset))
    path = _root(root) / name if name else None
    if path is None or not path.is_file():
        return ()
    return tuple(d for d in _lines(path) if d.get("kind") == "eval" and independent(d) and "claims" in d)


def _shares(lines):
    """{claim: share of ``lines`` whose verdict is pass} (:func:`_share`'s rules)."""
    out = {}
    for claim in sorted({c for d in lines for c in d["claims"]}):
        rate = _share([None if claim not in d["claims"] else d["claims"][claim] == "pass" for d in lines])
        if rate is not None:
            out[claim] = rate
    return out


@functools.cache
def box_off_rates(preset, root=None):
    """{claim name: share of the box log's sets that *miss* the target and pass it}: beside a
    base rate, how much the target has to do with a pass ({} without a box log)."""
    return _shares([d for d in _box_lines(preset, root) if not meets_direct_effect(d.get("a_over_p", math.nan))])


@functools.cache
def box_rates(preset, root=None):
    """({claim name: share of the box log's target-meeting sets whose verdict is pass}, pool
    size) for a preset of :data:`BOX_LOGS`; ({}, 0) for any other or a missing log. Names are
    "fig<figure>: <claim>" (the claim tables' text). A set whose run failed is left out; a claim some
    pool set lacks, or any claim of a pool below MIN_SETS, has no rate."""
    pool = [d for d in _box_lines(preset, root) if meets_direct_effect(d.get("a_over_p", math.nan))]
    return _shares(pool), len(pool)
