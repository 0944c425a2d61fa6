"""Metadata and checks shared by every reader: file digest, sampling rates, time checks.

Every reader attaches a ``stzlab.recordmeta.RecordMeta`` (units, source, sha256, format,
variant, sampling rates and segments, warnings ...) through :func:`finish`; :func:`attributes`
is the same record in its flat JSON layout (what a Parquet file stores).
"""

import dataclasses
import hashlib

import numpy as np

from .. import units
from ..errors import DataError
from ..recordmeta import RecordMeta, with_record_meta

_MAX_SEGMENTS = 200  # longer run lists are summarised, not stored


def sha256(path):
    """Hex sha256 of the file at ``path`` (read in 1 MiB blocks, never modified)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class Digest:
    """sha256 of a file computed in a background thread (hashlib releases the GIL), so
    hashing overlaps with parsing; ``str(digest)`` / ``digest.hex()`` waits for it."""

    def __init__(self, path):
        import threading

        self._value, self._error = None, None
        self._thread = threading.Thread(target=self._run, args=(path,), daemon=True)
        self._thread.start()

    def _run(self, path):
        try:
            self._value = sha256(path)
        except OSError as exc:  # reported when the digest is asked for
            self._error = exc

    def hex(self):
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value

    __str__ = hex


def check_time(time, path, first_row=0, before=None):
    """Raise DataError at the first row where ``time`` [s] does not strictly increase.

    ``first_row`` is the file row (0-based data row) of ``time[0]``, so the message points
    at the place in the file; ``before`` is the time of the row before it (chunked reads).
    """
    time = np.asarray(time, dtype=np.float64)
    if before is not None:
        time, first_row = np.concatenate(([before], time)), first_row - 1
    if time.size < 2:
        return
    bad = np.flatnonzero(~(np.diff(time) > 0))
    if bad.size:
        i = int(bad[0]) + 1
        kind = "repeated" if time[i] == time[i - 1] else "decreases"
        raise DataError(
            f"{path}: time {kind} at data row {i + first_row} (column 'time': {float(time[i])!r} s after "
            f"{float(time[i - 1])!r} s); time must increase strictly"
        )


def sampling(time, tolerance=1e-3, step=None, step_scale=1.0):
    """(rates_hz, segments) of a strictly increasing ``time`` [s].

    Gaps (``units.gap_steps``, logger dropouts; ``time_gaps``) count as one regular step.

    Row i's step is t[i] - t[i-1] (row 0 takes row 1's). A new segment starts where the
    step changes by more than ``tolerance`` (relative), so float rounding and timing jitter
    do not split runs; each segment's rate is 1/(its mean step) rounded to 3 significant
    digits, and neighbours with equal rounded rates are merged. Segments are
    [first_row, last_row, rate_hz] (inclusive rows); rates are in order of appearance.
    ``step`` (times ``step_scale`` [s]), when known exactly (look sample periods in
    ticks), replaces the differences.
    """
    time = np.asarray(time, dtype=np.float64)
    if time.size < 2:
        return [], []
    given = step is not None
    if not given:
        time = _gaps_closed(time)
    if not given:
        step = np.diff(time)
        step = np.concatenate((step[:1], step))
        change = np.abs(step[1:] - step[:-1]) > tolerance * np.abs(step[:-1])
    else:  # exact periods: any change starts a segment
        change = step[1:] != step[:-1]
    starts = np.concatenate(([0], np.flatnonzero(change) + 1))
    if starts.size > 10 * _MAX_SEGMENTS:  # irregular sampling: summarise by rounded rates
        rounded = _round_sig(1.0 / (step * (step_scale if given else 1.0)), 3)
        values, first = np.unique(rounded, return_index=True)  # distinct, in order of appearance
        return [float(v) for v in values[np.argsort(first, kind="stable")][:_MAX_SEGMENTS]], []
    # a run's duration from the times themselves (sum of its steps; row 0 adds its own)
    before = time[np.maximum(starts - 1, 0)]
    before[0] = time[0] - float(step[0]) * (step_scale if given else 1.0)
    ends = np.concatenate((starts[1:] - 1, [step.size - 1]))
    return _runs_to_rates(starts, before, time[ends], step.size)


#: a run of fewer rows than this is timestamp jitter, not a sampling segment: it joins the run
#: before it (the first run, the one after it)
MIN_SEGMENT_ROWS = 3
#: neighbouring segments whose rates differ by less than this (relative) are one segment
RATE_TOLERANCE = 0.01


def _runs_to_rates(starts, before, t_end, n):
    """(rates_hz, segments) of runs starting at rows ``starts`` (time ``before`` [s] just
    before each, ``t_end`` [s] at each run's last row) in a record of ``n`` rows. Runs of
    fewer than MIN_SEGMENT_ROWS rows (a jittery clock's odd step) join their neighbour, and
    neighbours whose rates agree within RATE_TOLERANCE merge, so a genuine rate change
    (10 Hz to 100 Hz) is a segment and jitter is not (``step_jitter`` measures it)."""
    starts, before = np.asarray(starts), np.asarray(before, dtype=np.float64)
    t_end = np.asarray(t_end, dtype=np.float64)
    ends = np.concatenate((starts[1:] - 1, [n - 1]))
    keep = (ends - starts + 1) >= MIN_SEGMENT_ROWS
    keep[0] = True
    if not keep.all():
        last = np.concatenate((np.flatnonzero(keep)[1:] - 1, [starts.size - 1]))
        starts, before, t_end = starts[keep], before[keep], t_end[last]
    ends = np.concatenate((starts[1:] - 1, [n - 1]))
    exact = (ends - starts + 1) / (t_end - before)
    merged = [0]
    for i in range(1, starts.size):  # one pass: a run joins the segment before when rates agree
        j = merged[-1]
        rows = ends[i - 1] - starts[j] + 1
        if abs(exact[i] - rows / (t_end[i - 1] - before[j])) > RATE_TOLERANCE * exact[i]:
            merged.append(i)
    last = np.concatenate((np.asarray(merged[1:], dtype=np.int64) - 1, [starts.size - 1]))
    starts, before, t_end = starts[merged], before[merged], t_end[last]
    ends = np.concatenate((starts[1:] - 1, [n - 1]))
    rate = _round_sig((ends - starts + 1) / (t_end - before), 3)
    rates = list(dict.fromkeys(float(r) for r in rate))
    if starts.size > _MAX_SEGMENTS:
        return rates[:_MAX_SEGMENTS], []
    segments = [[int(s), int(e), float(r)] for s, e, r in zip(starts, ends, rate)]
    return rates, segments


@dataclasses.dataclass(frozen=True)
class Gap:
    """A gap in the time column (``units.gap_steps``): ``row`` after it, ``start`` [s] (time of
    the row before it), ``length`` [s] (the time step across it)."""

    row: int
    start: float
    length: float


def time_gaps(time):
    """The :class:`Gap` s of a strictly increasing ``time`` [s], in order (a list)."""
    time = np.asarray(time, dtype=np.float64)
    step = np.diff(time)
    return [Gap(int(i) + 1, float(time[i]), float(step[i])) for i in np.flatnonzero(units.gap_steps(step))]


def _gaps_closed(time):
    """``time`` [s] with each gap shortened to the step before it (after it, at the start)."""
    step = np.diff(time)
    gap = np.flatnonzero(units.gap_steps(step))
    if gap.size == 0:
        return time
    step[gap] = np.where(gap > 0, step[np.maximum(gap - 1, 0)], step[np.minimum(gap + 1, step.size - 1)])
    return time[0] + np.concatenate(([0.0], np.cumsum(step)))


def step_jitter(time, segments):
    """Timestamp jitter of a record [relative]: the rms deviation of the time step from its
    segment's mean step, over the mean step, the worst segment's (0 for an exact clock; None
    without segments); gaps (``time_gaps``) are left out. What ``stzlab info`` reports
    instead of one segment per odd step."""
    time = np.asarray(time, dtype=np.float64)
    steps = np.diff(time)
    regular = ~units.gap_steps(steps)
    worst = None
    for first, last, _ in segments:
        step = steps[first:last][regular[first:last]]
        if step.size >= 2:
            mean = float(step.mean())
            value = float(np.sqrt(np.mean((step - mean) ** 2)) / mean) if mean > 0 else 0.0
            worst = value if worst is None else max(worst, value)
    return worst


class Sampling:
    """``sampling`` of a record fed chunk by chunk (``add`` in row order), so that a streamed
    conversion records the rates and segments of a whole read, in memory bounded by the
    number of runs. ``result(again)`` equals ``sampling`` of the concatenated chunks;
    ``again()`` re-yields the time chunks [s] and is called only for an irregular record
    without exact steps (more than ``10 * _MAX_SEGMENTS`` runs: its summary needs every
    step, which is not kept). Gaps are not closed here (``sampling`` closes them in times)."""

    def __init__(self, tolerance=1e-3, step_scale=1.0):
        self.tolerance, self.scale = tolerance, step_scale
        self.n, self.given = 0, False
        self.t_prev = self.s_prev = None  # time [s] and step of the last row fed
        self.t0 = self.t1 = self.s0 = None
        self.starts, self.before, self.steps = [np.zeros(1, np.int64)], [], []
        self.count, self.summary = 1, None  # summary: {rounded rate: None} once irregular

    def add(self, time, step=None):
        """Feed the next rows: ``time`` [s] and, when exact, their ``step`` (see sampling)."""
        time = np.asarray(time, dtype=np.float64)
        if time.size == 0:
            return
        self.given = step is not None
        if self.given:
            s = np.asarray(step)
        elif self.t_prev is not None:
            s = np.empty(time.size)
            s[0] = time[0] - self.t_prev
            np.subtract(time[1:], time[:-1], out=s[1:])
        else:  # row 0's step is row 1's: a NaN here never starts a run, as in sampling
            s = np.concatenate(([np.nan], np.diff(time)))
        if self.n == 0:
            self.t0 = float(time[0])
            self.s0 = float(s[0]) if self.given else None
            self.steps = [s[:1]] if self.given else []
        if self.t1 is None and self.n + time.size >= 2:
            self.t1 = float(time[1 - self.n])
        new = np.flatnonzero(self._changes(s[:-1], s[1:])) + 1  # chunk rows starting a run
        if self.s_prev is not None and self._changes(np.asarray([self.s_prev]), s[:1])[0]:
            new = np.concatenate(([0], new))
        before = time[np.maximum(new - 1, 0)]
        if new.size and new[0] == 0:
            before[0] = self.t_prev
        self._record(new + self.n, before, s[new])
        self.n += time.size
        self.t_prev, self.s_prev = float(time[-1]), s[-1]

    def _changes(self, a, b):
        """True where step ``b`` starts a new run after step ``a`` (see sampling)."""
        if self.given:
            return a != b
        with np.errstate(invalid="ignore"):
            return np.abs(b - a) > self.tolerance * np.abs(a)

    def _record(self, new, before, run_steps):
        self.count += new.size
        if self.summary is None and self.count > 10 * _MAX_SEGMENTS:
            self.summary = {}
            if self.given:  # exact steps are constant within a run: the runs' steps suffice
                self._summarise(np.concatenate(self.steps))
            self.starts, self.before, self.steps = [], [], []
        if self.summary is not None:
            if self.given:
                self._summarise(run_steps)
            return
        self.starts.append(new)
        self.before.append(before)
        if self.given:
            self.steps.append(run_steps)

    def _summarise(self, steps):
        """Add the rounded rates of ``steps`` (in their order) to the summary."""
        if len(self.summary) >= _MAX_SEGMENTS or not len(steps):
            return
        scale = self.scale if self.given else 1.0
        rounded = _round_sig(1.0 / (np.asarray(steps, dtype=np.float64) * scale), 3)
        values, first = np.unique(rounded, return_index=True)
        for v in values[np.argsort(first, kind="stable")]:
            self.summary.setdefault(float(v), None)

    def result(self, again=None):
        """(rates_hz, segments) as ``sampling`` gives for all rows fed."""
        if self.n < 2:
            return [], []
        if self.summary is not None:
            if not self.given:
                if again is None:
                    raise ValueError("irregular sampling without exact steps: result() needs again")
                self.summary, prev = {}, None
                for time in again():
                    time = np.asarray(time, dtype=np.float64)
                    if time.size:
                        s = np.diff(time if prev is None else np.concatenate(([prev], time)))
                        self._summarise(np.concatenate((s[:1], s)) if prev is None else s)
                        prev = float(time[-1])
            return list(self.summary)[:_MAX_SEGMENTS], []
        first = self.t0 - (self.s0 * self.scale if self.given else self.t1 - self.t0)
        before = np.concatenate([[first]] + self.before)
        t_end = np.concatenate((before[1:], [self.t_prev]))
        return _runs_to_rates(np.concatenate(self.starts), before, t_end, self.n)


def _round_sig(x, digits):
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = 10.0 ** (digits - 1 - np.floor(np.log10(np.abs(x))))
    return np.round(x * scale) / scale


def finish(table, *, path, digest, fmt, variant, units, warnings, extra=None, step=None, step_scale=1.0):
    """Attach the reader's RecordMeta to ``table`` and return it (``step``: see sampling)."""
    rates, segments = (
        sampling(table["time"].to_numpy(), step=step, step_scale=step_scale) if "time" in table else ([], [])
    )
    meta = RecordMeta.from_dict(
        attributes(
            table.columns,
            path=path,
            digest=digest,
            fmt=fmt,
            variant=variant,
            units=units,
            warnings=warnings,
            extra=extra,
            rates=rates,
            segments=segments,
        )
    )
    return with_record_meta(table, meta)


def attributes(columns, *, path, digest, fmt, variant, units, warnings, extra=None, rates=(), segments=()):
    """The RecordMeta of a table with ``columns`` in its flat JSON layout (a dict);
    ``digest`` (a hex string or a ``Digest``) is waited for here."""
    attrs = {
        "units": {c: units.get(c, "") for c in columns},
        "source": str(path),
        "sha256": digest if isinstance(digest, str) else digest.hex(),
        "format": fmt,
        "variant": variant,
        "sampling_rates_hz": list(rates),
        "sampling_segments": list(segments),
        "warnings": list(warnings),
    }
    attrs.update(extra or {})
    return attrs


#: the columns a missing shear stress or friction is derived from
DERIVED_FROM = ("mu", "normal_stress", "shear_stress")


def derive_shear_stress(table, units, required, warnings):
    """Add a required column that the record lacks but whose two companions it holds
    (``table``: a DataFrame in lab units): ``shear_stress`` [MPa] = mu × normal_stress
    (friction rigs such as INGV's BRAVA export friction and normal stress only), or ``mu`` =
    shear_stress / normal_stress. ``units`` and ``warnings`` are updated; returns the attrs
    to add ({"derived": {column: formula}} or {})."""
    have = set(table.columns)
    if "shear_stress" in required and "shear_stress" not in have and have >= {"mu", "normal_stress"}:
        table["shear_stress"] = table["mu"].to_numpy(dtype=np.float64) * table["normal_stress"].to_numpy(
            dtype=np.float64
        )
        units["shear_stress"] = "MPa"
        warnings.append("no shear-stress column: shear_stress = mu × normal_stress [MPa]")
        return {"derived": {"shear_stress": "mu * normal_stress"}}
    if "mu" in required and "mu" not in have and have >= {"shear_stress", "normal_stress"}:
        with np.errstate(divide="ignore", invalid="ignore"):
            table["mu"] = table["shear_stress"].to_numpy(dtype=np.float64) / table["normal_stress"].to_numpy(
                dtype=np.float64
            )
        units["mu"] = ""
        warnings.append("no friction column: mu = shear_stress / normal_stress")
        return {"derived": {"mu": "shear_stress / normal_stress"}}
    return {}


def require(table, required, path, have=None):
    """Raise DataError naming the required columns missing from ``table`` (a DataFrame, or
    a mapping of column name to values) and what the file holds: ``have``, the reader's
    description of every column of the file (a raw name with its unit, a name whose unit
    was not understood said so), else the table's own names (the columns read may be a
    selection, so the reader's list is the one to trust)."""
    missing = [c for c in required if c not in table]
    if missing:
        hint = (
            ", or give --normal-stress MPA: shear stress = friction × normal stress"
            if "shear_stress" in missing and "mu" in table
            else ""
        )
        have = list(table) if have is None else list(have)
        raise DataError(
            f"{path}: missing required column(s) {missing}; the file has {have}"
            f" (map them: --columns time=NAME,shear_stress=NAME on the command line, columns={{'time': NAME}} in Python"
            f"{hint})"
        )


def require_rows(table, path, dropped=0):
    """Raise DataError when a whole read found no data rows (``dropped``: all-zero rows
    removed first); returns ``table``."""
    if len(table) == 0:
        extra = f" ({dropped} all-zero row(s) dropped)" if dropped else ""
        raise DataError(f"{path}: no data rows{extra}; expected at least one record")
    return table
