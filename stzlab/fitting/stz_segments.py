"""A record with several loadings, fitted jointly by one STZ set (docs/rsf.md §6, "Several
loadings in one record").

The record is split into its loading segments (:func:`loading_windows`): by the load-point
velocity, at the change points of ``events.velocity_changes.detect_velocity_changes`` (the project's one
change-point finder on lp_disp; a change is one of at least ``1 + stz_record.LOADING_SPREAD``
in velocity, the rule by which one loading is told from several), and with ``segment_by =
"normal_stress"`` also by the plateaus of the normal stress (``events.segments.plateaus``,
as ``stzlab events --segment-by``). After a step, the first median recurrence of the new
segment is its transient and is left out (as ``events.segments.by_plateau`` does).

Each segment becomes its own :class:`~.stz_record.Record` (:func:`segments_of`: stacked cycle
and catalogue statistics whitened by that segment's own scatter, the model run at that
segment's velocity and normal stress from the paper's initial state, as a one-loading fit
runs it); a segment that cannot (a hold, too few late events or whole cycles) is listed as
skipped with the reason. The used segments form one :class:`~.stz_record.JointRecord`
(:func:`joint_of`); its residual is the segments' concatenated, so one chi-square and dof =
residuals - varied. :func:`segment_blocks` splits the best residual back per segment.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.stats import chi2

from ..errors import FitError, ParameterError
from ..events import segments as plateau_steps
from ..events.velocity_changes import HOLD_VELOCITY, detect_velocity_changes
from ..events.velocity_changes import SEARCH_ROWS as STEP_SEARCH_ROWS
from . import stz_checks
from .stz_record import LOADING_SPREAD, JointRecord, loading_of, n_residuals, record_of

#: what a record may be segmented by besides the load-point velocity (always)
SEGMENT_BY = ("normal_stress",)


class Window(NamedTuple):
    """One loading of a record: its time range [s], load-point velocity [µm/s], normal
    stress p [MPa] and whether it starts at a step (its transient is then left out)."""

    t_start: float
    t_end: float
    velocity: float
    p: float
    after_step: bool


def _velocity_pieces(t, x):
    """[(t_start, t_end, velocity [µm/s])] of lp_disp x [µm] over time t [s]: the change points
    of ``steps.detect_velocity_changes`` (on at most STEP_SEARCH_ROWS rows, as ``steps.find_steps``)
    that change the velocity by more than LOADING_SPREAD."""
    stride = max(1, len(t) // STEP_SEARCH_ROWS)
    velocities, changes = detect_velocity_changes(t[::stride], x[::stride], min_ratio=1.0 + LOADING_SPREAD)
    edges = [float(t[0]), *changes, float(t[-1])]
    return [(a, b, float(v)) for a, b, v in zip(edges[:-1], edges[1:], velocities)]


def loading_windows(table, normal_stress=None, segment_by=None):
    """The :class:`Window` of each loading of a record (time [s], lp_disp [µm], normal_stress
    [MPa] columns; module docstring): one window for a record at one loading. ``normal_stress``
    [MPa] replaces the column; ``segment_by`` ("normal_stress" or None) also splits the record at
    the column's steps."""
    if segment_by is not None and segment_by not in SEGMENT_BY:
        raise ParameterError(
            f"--segment-by {segment_by}: an STZ fit segments by {', '.join(SEGMENT_BY)} "
            "(and always by the load-point velocity)"
        )
    if segment_by is not None and normal_stress is not None:
        raise ParameterError("--segment-by normal_stress reads the record's column: leave --normal-stress out")
    v0, p0 = loading_of(table, normal_stress)  # the record's columns are checked here
    t, x = table["time"].to_numpy(float), table["lp_disp"].to_numpy(float)
    pieces = _velocity_pieces(t, x) if len(t) >= 20 else [(float(t[0]), float(t[-1]), v0)]
    if segment_by is None:
        plats, first = [(float(t[0]), float(t[-1]), p0)], float(t[0])
    else:
        plats, steps = plateau_steps.plateaus(t, table[segment_by].to_numpy(float))
        first = float(t[0]) if not steps or steps[0][0] > t[0] else steps[0][1]
    out = []
    for a, b, v in pieces:
        for c, d, p in plats:
            lo, hi = max(a, c), min(b, d)
            if hi > lo:
                out.append(Window(lo, hi, v, p, lo > first))
    return out


@dataclass(frozen=True)
class Segment:
    """One loading segment of a record: ``label`` ("5 µm/s, 8 MPa"), time range [s], velocity
    [µm/s], normal stress [MPa], the events its catalogue holds, its full ``record``
    (stz_record.Record, thickness drop included; None when skipped) and ``skipped``: why it is
    not fitted ("" when it is)."""

    label: str
    t_start: float
    t_end: float
    velocity: float
    normal_stress: float
    n_events: int = 0
    record: object = None
    skipped: str = ""


def _label(velocity, p):
    return f"{velocity:.3g} µm/s, {p:.3g} MPa"


def _transient_cut(sub, settings, normal_stress):
    """The rows of a segment after its transient: one median recurrence of its events from its
    start (as ``events.segments.by_plateau``); the rows unchanged with fewer than 2 events."""
    from .. import events

    table = sub if normal_stress is None else sub.assign(normal_stress=normal_stress)
    cat = events.detect(table, events.DetectorSettings.of(settings))
    onsets = cat["t_onset"].to_numpy(float) if len(cat) else np.array([])
    if onsets.size < 2:
        return sub
    cut = float(sub["time"].iloc[0]) + float(np.median(np.diff(onsets)))
    return sub[sub["time"].to_numpy(float) >= cut].reset_index(drop=True)


def segments_of(table, windows, sigma=None, normal_stress=None, settings=None, waveform=True, segment_by=None):
    """The :class:`Segment` of each window (:func:`loading_windows`) of a record: its rows (after
    the transient of a step), its Record (``stz_record.record_of``, at the window's normal stress
    when segmented by it), or the reason it is skipped."""
    t = table["time"].to_numpy(float)
    out = []
    for w in windows:
        p_given = w.p if segment_by is not None else normal_stress
        label = _label(w.velocity, w.p)
        sub = table[(t >= w.t_start) & (t <= w.t_end)].reset_index(drop=True)
        if w.velocity < HOLD_VELOCITY:
            out.append(Segment(label, w.t_start, w.t_end, w.velocity, w.p, skipped="a hold (the load point rests)"))
            continue
        if w.after_step and len(sub) >= 20:
            sub = _transient_cut(sub, settings, p_given)
        if len(sub) < 20:
            out.append(Segment(label, w.t_start, w.t_end, w.velocity, w.p, skipped=f"only {len(sub)} rows"))
            continue
        try:
            rec = record_of(sub, sigma, p_given, settings, waveform=waveform)
        except FitError as exc:
            out.append(Segment(label, w.t_start, w.t_end, w.velocity, w.p, skipped=str(exc)))
            continue
        t0 = float(sub["time"].iloc[0])
        out.append(Segment(_label(rec.velocity, rec.p), t0, w.t_end, rec.velocity, rec.p, len(rec.catalogue), rec))
    return out


def joint_of(segments):
    """The :class:`JointRecord` of the used segments (the reference one has the most residuals);
    FitError when none can be fitted, naming each segment's reason."""
    used = [s for s in segments if not s.skipped]
    if not used:
        raise FitError(
            f"none of the record's {len(segments)} loading segments can be fitted: "
            + "; ".join(f"{s.label} ({s.t_start:.4g}-{s.t_end:.4g} s): {s.skipped}" for s in segments)
        )
    records = tuple(s.record for s in used)
    main = int(np.argmax([n_residuals(r) for r in records]))
    return JointRecord(records, tuple(s.label for s in used), main)


#: fewest residuals per varied parameter for a segment's own chi-square test (segment_blocks)
SEGMENT_TEST_PER_PARAMETER = 10


def segment_blocks(segments, joint, residual, n_vary, rejected):
    """([{label, velocity [µm/s], normal_stress [MPa], t_start, t_end [s], n_events, used,
    skipped, reference, n_residuals, chisqr, dof, redchi, probability}] of every segment, doubts)
    from the best joint ``residual``. A segment's dof is its residuals less its share of the
    varied parameters (n_vary x its share of the residuals: the shares sum to the joint dof);
    a segment whose chi-square is improbable (probability < stz_checks.P_REJECT) while the joint
    one is not (``rejected`` "") is a doubt in words. The share is an approximation (a fitted
    segment's expected chi-square is its residuals less the trace of its block of the hat
    matrix, which depends on how strongly it pins the parameters), so a segment with fewer
    than SEGMENT_TEST_PER_PARAMETER residuals per varied parameter (the events objective's
    five or six) gets no probability of its own (NaN) and no doubt; nor does one that stacks
    too few cycles for its chi-square to be calibrated (``stz_checks.CALIBRATED_CYCLES``)."""
    r = np.asarray(residual, float)
    total, at, k, blocks, doubts = len(r), 0, 0, [], []
    for s in segments:
        block = {
            "label": s.label,
            "velocity": s.velocity,
            "normal_stress": s.normal_stress,
            "t_start": s.t_start,
            "t_end": s.t_end,
            "n_events": s.n_events,
            "used": not s.skipped,
            "skipped": s.skipped or None,
        }
        if not s.skipped:
            n = n_residuals(joint.records[k])
            c, dof = float(np.sum(r[at : at + n] ** 2)), n - n_vary * n / total
            testable = n >= SEGMENT_TEST_PER_PARAMETER * n_vary  # else the share of dof is too rough a guess
            prob = float(chi2.sf(c, dof)) if testable and dof > 0 else math.nan
            block.update(reference=k == joint.main, n_residuals=n, chisqr=c, dof=dof, redchi=c / dof, probability=prob)
            target = getattr(joint.records[k], "target", None)
            tested = not stz_checks.uncalibrated(None if target is None else target.stack.n)
            if not rejected and tested and prob < stz_checks.P_REJECT:
                doubts.append(
                    f"the set does not describe the {s.label} segment: chi-square {c:.4g} for {n} residuals "
                    f"(reduced {c / dof:.3g}, probability {prob:.2g} < {stz_checks.P_REJECT:g})"
                )
            at, k = at + n, k + 1
        blocks.append(block)
    return blocks, doubts


def joint_loadings(joint):
    """The out-of-sample loadings of a joint fit, beyond the range it was fitted over:
    -VELOCITY_STEP of the slowest segment's velocity and +VELOCITY_STEP of the fastest's (each
    at that segment's normal stress), and -NORMAL_STEP_MPA of the lowest normal stress and
    +NORMAL_STEP_MPA of the highest (each at that segment's velocity)."""
    recs = joint.records
    slow, fast = min(recs, key=lambda r: r.velocity), max(recs, key=lambda r: r.velocity)
    low, high = min(recs, key=lambda r: r.p), max(recs, key=lambda r: r.p)
    picks = ((slow, "v -"), (fast, "v +"), (low, "normal stress -"), (high, "normal stress +"))
    return [
        load
        for rec, prefix in picks
        for load in stz_checks.out_of_sample_loadings(rec.velocity, rec.p)
        if load.label.startswith(prefix)
    ]


def reference_rows(table, result):
    """The rows of ``table`` a joint fit's pictures draw: its reference segment's (the record
    of one loading the overlays can run the model under); ``table`` itself for a fit of one."""
    ref = [s for s in result.details.segments if s.get("reference")]
    if not ref:
        return table
    t = table["time"].to_numpy(float)
    return table[(t >= ref[0]["t_start"]) & (t <= ref[0]["t_end"])].reset_index(drop=True)
