"""Metadata and checks shared by every reader: file digest, sampling rates, time checks.

The metadata convention (``DataFrame.attrs``), relied on by the rest of stzlab::

    units               {column: unit}
    source              str(path)
    sha256              hex digest of the file as read
    format, variant     reader name and the file variant it found
    sampling_rates_hz   distinct sampling rates [Hz], in order of first appearance
    sampling_segments   [[first_row, last_row, rate_hz], ...] runs of constant rate
    warnings            human-readable notes about what the reader changed or assumed
"""

import hashlib

import numpy as np

from ..errors import DataError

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
            f"{float(time[i - 1])!r} s); time must increase strictly")


def sampling(time, tolerance=1e-3, step=None, step_scale=1.0):
    """(rates_hz, segments) of a strictly increasing ``time`` [s].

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
    ends = np.concatenate((starts[1:] - 1, [step.size - 1]))
    # a run's duration from the times themselves (sum of its steps; row 0 adds its own)
    before = time[np.maximum(starts - 1, 0)]
    before[0] = time[0] - float(step[0]) * (step_scale if given else 1.0)
    rate = _round_sig((ends - starts + 1) / (time[ends] - before), 3)
    keep = np.concatenate(([True], rate[1:] != rate[:-1]))
    starts, rate = starts[keep], rate[keep]
    ends = np.concatenate((starts[1:] - 1, [step.size - 1]))
    rates = list(dict.fromkeys(float(r) for r in rate))
    if starts.size > _MAX_SEGMENTS:
        return rates[:_MAX_SEGMENTS], []
    segments = [[int(s), int(e), float(r)] for s, e, r in zip(starts, ends, rate)]
    return rates, segments


def _round_sig(x, digits):
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = 10.0 ** (digits - 1 - np.floor(np.log10(np.abs(x))))
    return np.round(x * scale) / scale


def finish(table, *, path, digest, fmt, variant, units, warnings, extra=None, step=None,
           step_scale=1.0):
    """Attach the metadata convention to ``table`` and return it (``step``: see sampling)."""
    rates, segments = (sampling(table["time"].to_numpy(), step=step, step_scale=step_scale)
                       if "time" in table else ([], []))
    table.attrs.update({
        "units": {c: units.get(c, "") for c in table.columns},
        "source": str(path),
        "sha256": digest if isinstance(digest, str) else digest.hex(),
        "format": fmt,
        "variant": variant,
        "sampling_rates_hz": rates,
        "sampling_segments": segments,
        "warnings": list(warnings),
    })
    if extra:
        table.attrs.update(extra)
    return table


def require(table, required, path):
    """Raise DataError naming the required columns missing from ``table``."""
    missing = [c for c in required if c not in table.columns]
    if missing:
        raise DataError(
            f"{path}: missing required column(s) {missing}; the file has {list(table.columns)}"
            f" (map them: --columns time=NAME,shear_stress=NAME on the command line, columns={{'time': NAME}} in Python)")


def require_rows(table, path, dropped=0):
    """Raise DataError when a whole read found no data rows (``dropped``: all-zero rows
    removed first); returns ``table``."""
    if len(table) == 0:
        extra = f" ({dropped} all-zero row(s) dropped)" if dropped else ""
        raise DataError(f"{path}: no data rows{extra}; expected at least one record")
    return table
