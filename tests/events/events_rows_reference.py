"""The chunk driver's row checks as they were in numpy, before one compiled pass did them
(stzlab/events/store.py check_rows and stream.py _valid_span, _gaps at commit 5f3e125,
verbatim but for the absurd test, which used scan.absurd_rows): the reference
tests/events/test_kernels.py compares ``store.check_rows`` with. Not collected by pytest.
"""

import numpy as np

from stzlab.errors import DataError


def check_rows(store, t, tau, first, t_before=None, absurd=None):
    for name, values in (("time", t), ("shear_stress", tau)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            row = first + int(bad[0])
            shown = store.original(name, row) if hasattr(store, "original") else float(values[bad[0]])
            raise DataError(
                f"row {row}, column {name!r}: value {shown!r} is not a finite number ({bad.size} such row(s) in "
                f"rows {first}-{first + len(t) - 1})"
            )
    if absurd is not None:
        lo, hi, limit = absurd
        out = np.flatnonzero((tau < lo - limit) | (tau > hi + limit))
        i, count = (int(out[0]), int(out.size)) if out.size else (-1, 0)
        if count:
            raise DataError(
                f"row {first + i}, column 'shear_stress': {float(tau[i]):.6g} MPa is absurdly far "
                f"outside the record ({absurd[0]:.6g} to {absurd[1]:.6g} MPa for 99.8 % of it; "
                f"{count} such row(s) in rows {first}-{first + len(t) - 1}); remove or repair the row (a logging spike?)"
            )
    step = np.diff(t) if t_before is None else np.diff(np.concatenate(([t_before], t)))
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0]) + (1 if t_before is None else 0)
        prev = t[i - 1] if i > 0 else t_before
        raise DataError(
            f"row {first + i}, column 'time': {float(t[i]):g} s does not increase on row "
            f"{first + i - 1} ({float(prev):g} s); time must increase strictly"
        )


def valid_span(t, tau, a, b):
    good = np.isfinite(t) & np.isfinite(tau)
    rising = np.concatenate(([True], np.diff(t) > 0))  # row i rises from row i-1
    ok_after = good & rising
    bad_after = np.flatnonzero(~ok_after[b:])
    hi = b + int(bad_after[0]) if bad_after.size else t.size
    bad_before = np.flatnonzero(~good[:a] | ~rising[1 : a + 1])
    lo = int(bad_before[-1]) + 1 if bad_before.size else 0
    return lo, hi


def gaps(t, a, b, w0, limit):
    step = np.diff(t[a:b])
    long = np.flatnonzero(step > limit)
    if long.size == 0:
        return 0, -1, np.nan, np.nan
    i = int(long[0])
    return int(long.size), w0 + a + i + 1, float(t[a + i]), float(step[i])


def chunk_rows(store, t, tau, c0, c1, w0, absurd, limit, sn=None):
    """What scan_chunk found with these: (lo, hi) of the window, gaps, (bad_sn, first_bad);
    or the DataError message."""
    try:
        check_rows(
            store,
            t[c0 - w0 : c1 - w0],
            tau[c0 - w0 : c1 - w0],
            c0,
            t_before=t[c0 - w0 - 1] if c0 > w0 else None,
            absurd=absurd,
        )
    except DataError as exc:
        return str(exc)
    lo, hi = valid_span(t, tau, c0 - w0, c1 - w0)
    bad_sn = None
    if sn is not None:
        bad = np.flatnonzero(~(sn[c0 - w0 : c1 - w0] > 0))
        bad_sn = int(bad.size), (c0 + int(bad[0]) if bad.size else -1)
    t, w0 = t[lo:hi], w0 + lo
    return (lo, hi), gaps(t, max(c0 - w0 - 1, 0), c1 - w0, w0, limit), bad_sn
