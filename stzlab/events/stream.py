"""The detector's driver: a record of any length, chunk by chunk, in bounded memory.

A record is cut into *cores* of ``chunk_rows`` rows. Each core is read with an overlap of
:func:`overlaps` seconds on either side (the farthest any decision about an event looks,
plus the longest candidate after it), the candidates of that window are found
(:func:`scan.find`), and the core keeps those whose onset it holds: each event is found
by exactly one chunk, with the onset, drop and duration one pass over the whole record
gives (docs/events.md §Streaming). The same pass computes the per-event values of the
other columns and the loading slopes (:mod:`values`); a second pass, over only the cores
they touch, redoes the few a window cannot decide (:func:`finish_events`). Record-level
settings come from the sampled blocks before any chunk (``events.plan``).

Chunks are independent given the plan, so they run in parallel: on local threads (the
compiled passes release the GIL) or as tasks on a dask.distributed cluster. Units: s, MPa.
"""

import concurrent.futures
import contextlib
import dataclasses
import functools
import math
import os
import typing

import numpy as np

from .. import reuse
from . import definitions, scan, values
from .rules import accept, fast_rise_rule, less_normal_steps, merge
from .store import check_rows

#: default chunk: 2 M rows (200 s at 10 kHz); a window adds about 0.7 M rows at 10 kHz
DEFAULT_CHUNK_ROWS = 2_000_000


@dataclasses.dataclass(frozen=True)
class Plan:
    """Record-level decisions, made from the sampled blocks before any chunk is read.

    base (scan.Defaults), cfg (settings.Settings), friction ("mu": from the column,
    "ratio": shear/normal stress, None: none), friction_median [-], normal_stress [MPa]
    (median), absurd ((lo, hi, limit) [MPa] of scan.absurd_limits), slip_kind, slip_source,
    has_rate (see values.slip_signal), notes (warnings), n_rows.
    """

    base: object
    cfg: object
    friction: object
    friction_median: float
    normal_stress: float
    absurd: tuple
    slip_kind: object
    slip_source: str
    has_rate: bool
    notes: tuple
    n_rows: int


class ChunkEvents(typing.NamedTuple):
    """What pass 1 finds in one core: its events' rows (on, end), times [s] (t_on, t_end)
    and levels [MPa] (peak, trough); their local values (values.LOCAL); the start of the
    stick before each [s] (NaN where the window cannot know it) and its loading slope
    [MPa/s]; the core's normal-stress rows <= 0 (bad_sn, first_bad: -1 for none) and
    time gaps (count, first row, its time [s], its length [s])."""

    on: np.ndarray
    end: np.ndarray
    t_on: np.ndarray
    t_end: np.ndarray
    peak: np.ndarray
    trough: np.ndarray
    local: dict
    stick_start: np.ndarray
    slope: np.ndarray
    bad_sn: int
    first_bad: int
    gaps: tuple


GAP_INTERVALS = 100  # a time step over 100 finest intervals ...
GAP_SECONDS = 1.0  # ... and over 1 s is a gap in the record (a logging pause)
OVERLAP_REACHES = 1.0  # a window reaches the reach past its core (the streaming contract)


def overlaps(cfg):
    """(before, after) [s]: a chunk's window extends this far past its core. Before the
    onset: the reach; after it: that plus the longest candidate (peak to trough at
    most two hysteresis extents), since the end lies that far past the onset."""
    extent = scan.EXTENT_SCALES * max(cfg.scales)
    return OVERLAP_REACHES * cfg.reach, OVERLAP_REACHES * cfg.reach + 2 * extent


def cores(n_rows, chunk_rows):
    """(start, stop) row ranges of the chunk cores (one core when chunk_rows is None)."""
    if chunk_rows is None or chunk_rows >= n_rows:
        return [(0, n_rows)]
    edges = list(range(0, n_rows, int(chunk_rows))) + [n_rows]
    return list(zip(edges[:-1], edges[1:]))


def read_window(store, names, lo_row, hi_row, before, after, fine):
    """(w0, window {name: array}): rows lo_row..hi_row-1 widened to cover ``before`` s
    before t[lo_row] and ``after`` s after t[hi_row-1] (or the record's ends). The rows
    are guessed from the finest interval ``fine`` [s] and the guess doubled on the side
    that falls short (irregular sampling), so a window is usually read once."""
    n = store.n_rows
    need = [int(math.ceil(span / fine)) + 2 if fine > 0 else n for span in (before, after)]
    while True:
        w0, w1 = max(lo_row - need[0], 0), min(hi_row + need[1], n)
        win = store.read(names, w0, w1)
        t = win["time"]
        short_before = w0 > 0 and not t[lo_row - w0] - t[0] >= before
        short_after = w1 < n and not t[-1] - t[hi_row - 1 - w0] >= after
        if not (short_before or short_after) or not np.isfinite(t[[0, lo_row - w0, hi_row - 1 - w0, -1]]).all():
            return w0, win
        need = [need[0] * (2 if short_before else 1), need[1] * (2 if short_after else 1)]


def scan_chunk(store, plan, core, names):
    """Pass 1 on one core: validate its rows, find the candidates of its window and keep the
    accepted ones with the onset in the core (global rows); a :class:`ChunkEvents`."""
    c0, c1 = core
    before, after = overlaps(plan.base)
    w0, win = read_window(store, names, c0, c1, before, after, plan.base.fine_interval)
    t, tau = win["time"], win["shear_stress"]
    rows = check_rows(
        store,
        t,
        tau,
        c0,
        core=(c0 - w0, c1 - w0),
        absurd=plan.absurd,
        gap=gap_limit(plan),
        sn=win["normal_stress"] if plan.friction == "ratio" else None,
    )
    gaps = (
        (0, -1, np.nan, np.nan)
        if rows.gap_count == 0
        else (
            rows.gap_count,
            w0 + rows.gap_first + 1,
            float(t[rows.gap_first]),
            float(t[rows.gap_first + 1] - t[rows.gap_first]),
        )
    )
    bad_sn, first_bad = rows.sn_count, (w0 + rows.sn_first if rows.sn_count else -1)
    if (rows.lo, rows.hi) != (0, t.size):  # bad rows in the overlap: their own core reports them
        win = {k: v[rows.lo : rows.hi] for k, v in win.items()}
        t, tau, w0 = win["time"], win["shear_stress"], w0 + rows.lo
    sn = win.get("normal_stress") if plan.friction is not None else None
    # the candidates whose onset cannot lie in the core or before it are not measured
    on, end, peak, trough, rise = scan.find(
        t, tau, plan.base, fast_rise_rule(plan.base), plan.cfg.glitch_window, stop=c1 - w0
    )
    rise = less_normal_steps(t, rise, on, end, sn, plan.cfg.glitch_window, plan.friction_median)
    mu = values.friction(win, plan.friction) if plan.cfg.min_mu_drop is not None else None
    accepted = np.flatnonzero(accept(t, on, end, peak - trough, rise, mu, plan.cfg, levels=(peak, trough), tau=tau))
    mine = accepted[(on[accepted] + w0 >= c0) & (on[accepted] + w0 < c1)]
    local = values.local_values(win, on[mine], end[mine], plan.friction, plan.cfg, plan.slip_kind)
    prev_end, slope = _stick_slopes(win, plan, accepted, mine, on, end, at_start=w0 == 0)
    return ChunkEvents(
        on[mine] + w0,
        end[mine] + w0,
        t[on[mine]],
        t[end[mine]],
        peak[mine],
        trough[mine],
        local,
        prev_end,
        slope,
        bad_sn,
        first_bad,
        gaps,
    )


def gap_limit(plan):
    """The longest time step [s] that is not a gap in the record (a logging pause): over
    GAP_INTERVALS finest intervals and GAP_SECONDS."""
    return max(GAP_INTERVALS * plan.base.fine_interval, GAP_SECONDS)


def _stick_slopes(win, plan, accepted, mine, on, end, at_start):
    """(start of the stick before each event [s] or NaN, its loading slope [MPa/s]) for the
    window's own events ``mine`` (indices into the window's candidates), where the
    previous event is one the window decides as the whole record does (onset at least
    a reach past the window's start; the record's start when the window holds it)."""
    t, tau = win["time"], win["shear_stress"]
    trusted = -np.inf if at_start else t[0] + plan.base.reach
    where = np.searchsorted(accepted, mine)
    prev_end = np.full(mine.size, np.nan)
    for k, j in enumerate(where):
        if j > 0 and t[on[accepted[j - 1]]] >= trusted:
            prev_end[k] = t[end[accepted[j - 1]]]
        elif j == 0 and at_start:
            prev_end[k] = t[0]
    ok = np.isfinite(prev_end)
    slope = np.full(mine.size, np.nan)
    if ok.any():
        lo, hi = definitions.stick_window(prev_end[ok], t[on[mine[ok]]], plan.cfg.slope_window)
        slope[ok] = values.slopes_from_sums(values.slope_sums(t, tau, lo, hi))
    return prev_end, slope


def value_chunk(store, plan, core, names, on, end, slope_lo, slope_hi, rows_lo, rows_hi):
    """Pass 2 on one core: local values of the events with onset in the core (global rows
    ``on``, ``end``) and the core's part of every loading-slope fit (windows
    ``slope_lo``..``slope_hi`` [s], within the sticks' rows ``rows_lo``..``rows_hi``-1).
    Reads the events' windows and, of time and stress, the sticks' rows in the core only.
    Returns (indices of those events, their local values, slope sums)."""
    c0, c1 = core
    mine = np.flatnonzero((on >= c0) & (on < c1))
    local = {name: np.full(0, np.nan) for name in values.LOCAL}
    if mine.size:
        pad = 2 * plan.cfg.smooth
        lo_row, hi_row = int(on[mine].min()), int(end[mine].max()) + 1
        w0, win = read_window(
            store, names, max(lo_row - 1, 0), min(hi_row + 1, store.n_rows), pad, pad, plan.base.fine_interval
        )
        local = values.local_values(win, on[mine] - w0, end[mine] - w0, plan.friction, plan.cfg, plan.slip_kind)
    sums = np.zeros((slope_lo.size, 6))
    for r0, r1, touch in _row_runs(np.maximum(rows_lo - 1, c0), np.minimum(rows_hi + 1, c1)):
        w0, w1 = max(r0 - 1, 0), min(r1 + 1, store.n_rows)  # a row either side, for the weights
        win = store.read(("time", "shear_stress"), w0, w1)
        sums[touch] = values.slope_sums(
            win["time"], win["shear_stress"], slope_lo[touch], slope_hi[touch], rows=(r0 - w0, r1 - w0)
        )
    return mine, local, sums


def _row_runs(lo, hi, join=1 << 16):
    """[(start, stop, indices)]: the non-empty row ranges lo[k]..hi[k]-1 gathered into runs,
    ranges less than ``join`` rows apart in one (so a core is read in a few pieces)."""
    order = [k for k in np.argsort(lo, kind="stable").tolist() if hi[k] > lo[k]]
    runs = []
    for k in order:
        if runs and lo[k] < runs[-1][1] + join:
            runs[-1][1] = max(runs[-1][1], int(hi[k]))
            runs[-1][2].append(k)
        else:
            runs.append([int(lo[k]), int(hi[k]), [k]])
    return [(a, b, np.array(ks)) for a, b, ks in runs]


class FoundEvents(typing.NamedTuple):
    """The record's events after both passes (:func:`finish_events`), one entry per event."""

    t_first: float  # the record's first time [s]
    t_on: np.ndarray  # onset times [s]
    t_end: np.ndarray  # end times [s]
    peak: np.ndarray  # level at the onset [MPa] (values.assemble)
    trough: np.ndarray  # level at the end [MPa]
    local: dict  # {name: per-event values of the other columns} (values.LOCAL)
    slope: np.ndarray  # loading slope of the stick before each event [MPa/s]


def finish_events(store, plan, parts, found, names, workers=None, client=None, progress=None):
    """Events of the whole record from the chunks' pass-1 results: merged (min_separation),
    with local values and loading slopes; the few a window could not decide (a merged
    event, a stick reaching past its window) are redone in a second pass over just the
    cores they touch. Returns a :class:`FoundEvents`."""
    on, end, t_on, t_end, peak, trough, prev_used, slope = (
        np.concatenate([getattr(r, field) for r in found])
        for field in ("on", "end", "t_on", "t_end", "peak", "trough", "stick_start", "slope")
    )
    local = {name: np.concatenate([r.local[name] for r in found]) for name in values.LOCAL}
    first, last = merge(t_on, t_end, plan.cfg.min_separation)
    on, t_on, peak, prev_used, slope = on[first], t_on[first], peak[first], prev_used[first], slope[first]
    end, t_end, trough = end[last], t_end[last], trough[last]
    local = {k: v[last] if k.endswith("_after") else v[first] for k, v in local.items()}
    t_first = float(store.read(("time",), 0, 1)["time"][0])
    stick_start = np.concatenate(([t_first], t_end[:-1]))
    redo_local = np.flatnonzero(first != last)
    redo_slope = np.flatnonzero(~(prev_used == stick_start) | (first != last))
    if redo_local.size or redo_slope.size:
        lo, hi = definitions.stick_window(stick_start, t_on, plan.cfg.slope_window)
        rows_lo = np.concatenate(([0], end[:-1]))[redo_slope]
        rows_hi = on[redo_slope] + 1
        touched = [
            c
            for c in parts
            if np.any((on[redo_local] >= c[0]) & (on[redo_local] < c[1])) or np.any((rows_lo < c[1]) & (rows_hi > c[0]))
        ]
        pieces = fan_out(
            functools.partial(
                value_chunk,
                store,
                plan,
                names=names,
                on=on[redo_local],
                end=end[redo_local],
                slope_lo=lo[redo_slope],
                slope_hi=hi[redo_slope],
                rows_lo=rows_lo,
                rows_hi=rows_hi,
            ),
            touched,
            workers,
            client,
            progress,
        )
        sums = np.zeros((redo_slope.size, 6))
        for mine, part, part_sums in pieces:
            for name in values.LOCAL:
                local[name][redo_local[mine]] = part[name]
            sums += part_sums
        slope[redo_slope] = values.slopes_from_sums(sums)
    return FoundEvents(t_first, t_on, t_end, peak, trough, local, slope)


def fan_out(function, items, workers=None, client=None, progress=None):
    """[function(item) for item in items], in order: on a dask.distributed ``client`` when
    given, else on ``workers`` local threads (default: every core); ``progress()`` after
    each finished item."""
    items = list(items)
    workers = min(workers or os.cpu_count() or 1, len(items))
    with contextlib.ExitStack() as stack:
        if client is not None:
            results = (future.result() for future in client.map(function, items, pure=False))
        elif workers > 1:
            results = stack.enter_context(concurrent.futures.ThreadPoolExecutor(workers)).map(function, items)
        else:
            results = map(function, items)
            stack.callback(reuse.release)  # the calling thread's window arrays
        out = []
        for result in results:
            out.append(result)
            if progress:
                progress()
        return out


def gap_warnings(plan, found):
    """Warnings (list) for the time gaps the chunks found (a logging pause: a recurrence
    measured across it includes the pause)."""
    gaps = [r.gaps for r in found if r.gaps[0]]
    if not gaps:
        return []
    _, row, at, length = gaps[0]
    count = sum(r[0] for r in gaps)
    limit = gap_limit(plan)
    return [
        f"time jumps by {length:.6g} s from row {row - 1} (t = {at:.6g} s) to row {row}; {count} "
        f"gap(s) longer than {limit:.3g} s in the record: a recurrence across a gap includes it"
    ]


def friction_warnings(plan, found):
    """Warnings (list) for the normal-stress rows <= 0 counted by the chunks."""
    count = sum(r.bad_sn for r in found)
    firsts = [r.first_bad for r in found if r.first_bad >= 0]
    if plan.friction != "ratio" or count == 0:
        return []
    return [f"normal_stress <= 0 in {count} rows (first row {firsts[0]}): mu is NaN there"]
