"""The typed records of a calibration: per-run quantities, scores, and the log's lines.

Every record is a frozen dataclass with typed fields and defaults; JSON is converted at the
boundary (``to_json`` / :func:`from_json`), so the rest of ``explore`` reads attributes, never
``dict.get``. The log's on-disk format is unchanged: a record's JSON has the same keys as
before (optional fields left out when unset), and lines written by older versions (fewer
keys) read with the defaults below.
"""

import math
from dataclasses import dataclass, field, fields

#: per-run quantities (explore.calibrate.QUANTITIES without the cross-run ones), NaN = undefined
RUN_QUANTITIES = (
    "n_events",
    "recurrence",
    "stress_drop",
    "mu_drop",
    "mu_peak",
    "mu_trough",
    "loading_rate",
    "thickness_drop",
    "chi_rise_fraction",
    "chi_drop",
    "stick_rate_ratio",
)


def _known(cls, doc):
    """The keys of JSON object ``doc`` that are fields of ``cls`` (older or newer lines may
    carry fewer or more keys)."""
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in doc.items() if k in names}


def _json(rec):
    """A record's JSON object: its fields, those that are None (unset) left out."""
    out = {}
    for f in fields(rec):
        v = getattr(rec, f.name)
        if v is not None:
            out[f.name] = v
    return out


@dataclass(frozen=True)
class RunQuantities:
    """Every per-run quantity of one run (units in explore.calibrate.QUANTITIES); ``screened``
    when the linear-stability prediction skipped the integration, ``failed`` the solver's
    message when it failed."""

    n_events: float = math.nan
    recurrence: float = math.nan
    stress_drop: float = math.nan
    mu_drop: float = math.nan
    mu_peak: float = math.nan
    mu_trough: float = math.nan
    loading_rate: float = math.nan
    thickness_drop: float = math.nan
    chi_rise_fraction: float = math.nan
    chi_drop: float = math.nan
    stick_rate_ratio: float = math.nan
    screened: bool = False
    failed: str = None

    def value(self, quantity):
        """The value of per-run quantity ``quantity`` (a name of RUN_QUANTITIES)."""
        if quantity not in RUN_QUANTITIES:
            raise KeyError(quantity)
        return getattr(self, quantity)

    def to_json(self):
        out = {q: getattr(self, q) for q in RUN_QUANTITIES}
        if self.screened:
            out["screened"] = True
        if self.failed is not None:
            out["failed"] = self.failed
        return out

    @classmethod
    def from_json(cls, doc):
        return cls(**_known(cls, doc))


@dataclass(frozen=True)
class Score:
    """Per-run quantities scored against the claims (explore.calibrate.score): cross-run values,
    misfits, signed distances (worst run), claims met per group, the graded total."""

    recurrence_slope: float = math.nan
    cross: dict = field(default_factory=dict)
    misfits: dict = field(default_factory=dict)
    distances: dict = field(default_factory=dict)
    met: dict = field(default_factory=dict)
    n_met: int = -1
    predictions_met: int = 0
    score: float = math.inf
    passed: bool = False


@dataclass(frozen=True)
class Evaluation(Score):
    """One evaluated parameter set: its score, the quantities of every run, and, in a log, where
    the search evaluated it (stage, phase, index, x), its distance from Table 1 and its cost.
    An invalid set has ``error`` and score inf."""

    per_run: dict = field(default_factory=dict)  # {run key: RunQuantities}
    screened: int = 0
    kind: str = "eval"
    stage: str = None
    phase: str = None
    index: int = None
    x: dict = field(default_factory=dict)
    n_changed: int = 99
    distance: float = math.inf
    criterion: float = None
    error: str = None
    wall: float = None
    cpu: float = None
    log: str = None

    def to_json(self):
        out = _json(self)
        out["per_run"] = {k: q.to_json() for k, q in self.per_run.items()}
        return out

    @classmethod
    def from_json(cls, doc):
        known = _known(cls, doc)
        if "per_run" in known:
            known["per_run"] = {k: RunQuantities.from_json(q) for k, q in known["per_run"].items()}
        return cls(**known)

    def rescored(self, score):
        """This evaluation with the fields of ``score`` (a Score) replaced."""
        return type(self)(**{**_fields(self, type(self)), **_fields(score, Score)})


def _fields(rec, cls):
    """{name: value} (shallow) of the fields of ``cls`` on ``rec``."""
    return {f.name: getattr(rec, f.name) for f in fields(cls)}


class _LogLine:
    """A log line read and written field for field (unknown keys dropped, missing ones at
    their defaults)."""

    def to_json(self):
        return _json(self)

    @classmethod
    def from_json(cls, doc):
        return cls(**_known(cls, doc))


@dataclass(frozen=True)
class Rate(_LogLine):
    """Evaluations per second of one batch."""

    stage: str
    phase: str
    n: int
    wall: float
    per_s: float
    runs: int = 0
    screened_runs: int = 0
    workers: object = 1  # a count, or "dask"
    kind: str = "rate"
    log: str = None


@dataclass(frozen=True)
class Stop(_LogLine):
    """The search stopped after ``level``, for ``reason``."""

    level: int
    reason: str
    kind: str = "stop"
    log: str = None


@dataclass(frozen=True)
class Header:
    """The log's first line: what it belongs to (explore.calibration_log.header). Fields a
    legacy header lacks are None."""

    version: int = None
    targets: str = None
    targets_sha256: str = None
    plan: list = None
    params: dict = None
    overrides: dict = None
    solver: dict = None
    seed: int = None
    screen: bool = None
    starts: list = None
    id: str = None
    kind: str = "header"

    def to_json(self):
        out = {"kind": self.kind}
        out.update({k: v for k, v in _json(self).items() if k != "kind"})
        return out

    @classmethod
    def from_json(cls, doc):
        return cls(**_known(cls, doc))


KINDS = {"eval": Evaluation, "rate": Rate, "stop": Stop, "header": Header}


def from_json(doc):
    """The typed record of one JSON log line, or None when it is not a calibration record (not
    an object, or no known ``kind``)."""
    if not isinstance(doc, dict) or "kind" not in doc or doc["kind"] not in KINDS:
        return None
    return KINDS[doc["kind"]].from_json(doc)
