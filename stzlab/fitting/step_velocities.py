"""Load-point velocities on lp_disp: the check that velocities given for a window (the user's
``--velocities``, or the step finder's) are the record's, the running velocity, and the
windows around steps of known velocities (``locate_velocity_steps``, xlook's way of fitting a
record's repeated steps: ``fitting.rsf``)."""

import math

import numpy as np

from ..errors import FitError
from ..events.velocity_changes import line_fit as _line

#: how far a given velocity may be from the one measured on lp_disp over its piece: a
#: fraction of the given value, plus a fraction of the window's fastest velocity (for holds)
VELOCITY_TOLERANCE = (0.25, 0.02)
#: how messages name velocities the user gave
USER = "--velocities"


def check_velocities(label, given, measured, edges, given_by=USER):
    """FitError unless every given velocity [µm/s] matches the slope of lp_disp over its piece
    (``measured``, pieces between ``edges`` [s]) within VELOCITY_TOLERANCE: velocities that
    the record does not show would be fitted as steps that never happened; ``given_by`` names
    who gave them (:data:`USER`, or the step finder)."""
    rel, floor = VELOCITY_TOLERANCE
    top = max(max(given), max(measured))
    for k, (g, m) in enumerate(zip(given, measured)):
        if abs(m - g) > rel * abs(g) + floor * top:
            shown = ", ".join(f"{v:.3g}" for v in measured)
            steps = (
                "the record has no velocity step here (its load point moves at one rate)"
                if max(measured) <= (1 + rel) * min(measured)
                else "the record's steps differ"
            )
            advice = "give the record's velocities, or leave --velocities out" if given_by == USER else "not fitted"
            raise FitError(
                f"{label}: {given_by} {', '.join(f'{v:g}' for v in given)} µm/s do not match the "
                f"record: piece {k + 1} ({edges[k]:.6g}-{edges[k + 1]:.6g} s) moves at {m:.3g} µm/s, not "
                f"{g:g} (lp_disp slopes per piece: {shown} µm/s); {steps}: {advice}"
            )


def running_velocity(t, lp_disp, width):
    """Load-point velocity [µm/s] in consecutive time bins of ``width`` [s]: (bin start
    row, bin end row, slope); bins with fewer than 3 points get NaN."""
    t = np.asarray(t, dtype=float)
    edges = np.searchsorted(t, np.arange(t[0], t[-1] + width, width))
    out = []
    for s, e in zip(edges[:-1], edges[1:]):
        v = _line(t[s:e], np.asarray(lp_disp[s:e], dtype=float))[0] if e - s >= 3 else math.nan
        out.append((int(s), int(e), v))
    return out


def locate_velocity_steps(table, v_before, v_after, rel_tol=0.3, width=2.0, pre=20.0, post=None, min_bins=2):
    """Windows around every step of the load-point velocity from ~v_before to ~v_after [µm/s].

    The velocity is estimated in time bins of ``width`` [s]; a step is a run of at least
    ``min_bins`` bins within ``rel_tol`` of v_before followed (after at most two transition
    bins) by such a run at v_after. Each window starts at most ``pre`` [s] before the step
    and ends with the v_after run (or ``post`` [s] after the step). Returns a list of
    dicts(rows=(start, end), t_step [s]) for :func:`window_from_table` (rows end exclusive).
    """
    t = table["time"].to_numpy(dtype=float)
    bins = running_velocity(t, table["lp_disp"].to_numpy(dtype=float), width)

    def label(v):
        if not math.isfinite(v):
            return 0
        return 1 if abs(v / v_before - 1) < rel_tol else (2 if abs(v / v_after - 1) < rel_tol else 0)

    labels = [label(v) for _, _, v in bins]
    runs, k = [], 0  # (label, first bin, last bin)
    while k < len(labels):
        j = k
        while j + 1 < len(labels) and labels[j + 1] == labels[k]:
            j += 1
        runs.append((labels[k], k, j))
        k = j + 1
    steps = []
    for i, (lab, b0, b1) in enumerate(runs):
        if lab != 1 or b1 - b0 + 1 < min_bins:
            continue
        for nxt in runs[i + 1 : i + 3]:
            if nxt[0] == 2 and nxt[1] - b1 <= 3 and nxt[2] - nxt[1] + 1 >= min_bins:
                t_step = t[bins[b1][1] - 1] if nxt[1] == b1 + 1 else t[bins[nxt[1]][0]]
                start_row = max(bins[b0][0], int(np.searchsorted(t, t_step - pre)))
                end_row = bins[nxt[2]][1]
                if post is not None:
                    end_row = min(end_row, int(np.searchsorted(t, t_step + post)))
                steps.append({"rows": (start_row, end_row), "t_step": float(t_step)})
                break
            if nxt[0] != 0:
                break
    return steps
