"""Checks of a fitted STZ set where it was not fitted, and of the character of its slips
(``fitting.stz``, docs/rsf.md §6).

Out of sample (:func:`out_of_sample_loadings`, :func:`run_at`): the best set is run at the
record's normal stress and ±VELOCITY_STEP of its velocity, and at its velocity and
±NORMAL_STEP_MPA of its normal stress (the neighbouring stresses a lab would use), each
run catalogued by the record's detector settings; regime, recurrence and friction range of
each. A set whose stick-slip disappears, or whose friction leaves [0, 1], within
±VELOCITY_STEP of the fitted velocity is a doubt (:func:`out_of_sample_doubts`).

Slip character (:func:`slip_character`): median duration, peak slip rate and fall rate of
the late events, and their majority class (the catalogue's ``event_class``), for the record
and the model alike; a duration within SAMPLING_LIMIT sampling intervals is an upper bound
(the record cannot resolve a shorter slip). Record and model more than SLIP_FACTOR apart
are a doubt, in words (:func:`slip_doubts`).

Goodness of fit (:func:`rejection`): a best fit whose chi-square is improbable for its degrees
of freedom (upper-tail probability below P_REJECT) does not describe the record; its standard
errors are not printed (the JSON keeps them, flagged). The test needs a calibrated chi-square:
the waveform objective's, at the true set, is about its degrees of freedom from
CALIBRATED_CYCLES stacked cycles on whatever the record, and 2-3 times them at 6-10 cycles on a
record that starts from the model's initial state (its first cycles ring down, and the model,
run longer, averages its cycles over another window; a record that starts in steady stick-slip
scores about its dof from 3 cycles on: reports/waveform_calibration.md). Below
CALIBRATED_CYCLES the test is not applied and :func:`uncalibrated` says so (the standard errors
are printed with that doubt).
"""

import math
from typing import NamedTuple

import numpy as np
from scipy.stats import chi2

from .. import events
from ..integrate import simulate
from ..loading import constant_rate

#: out-of-sample runs: relative velocity step, and normal-stress step [MPa]
VELOCITY_STEP = 0.15
NORMAL_STEP_MPA = 2.0
#: friction range a stick-slip run must stay in [-]
MU_RANGE = (0.0, 1.0)
#: record and model slip characters further apart than this factor are a doubt
SLIP_FACTOR = 3.0
#: a median duration within this many sampling intervals is at the record's resolution
SAMPLING_LIMIT = 2.0


#: upper-tail probability of the best chi-square below which the model does not describe the record
P_REJECT = 1e-3


#: fewest stacked cycles from which the waveform chi-square of the true set is calibrated (N*)
CALIBRATED_CYCLES = 15


def uncalibrated(cycles):
    """The doubt of a waveform fit of ``cycles`` stacked cycles (None: no waveform, '') whose
    chi-square is not calibrated (fewer than CALIBRATED_CYCLES), else ''."""
    if cycles is None or cycles >= CALIBRATED_CYCLES:
        return ""
    return (
        f"chi-square is not calibrated with {cycles} cycles (fewer than {CALIBRATED_CYCLES}): the model is not tested"
    )


def rejection(chisqr, dof):
    """'' when a best fit's chi-square is probable for ``dof`` degrees of freedom (chi-square
    upper-tail probability >= P_REJECT), else the words saying the model does not describe the
    record (with dof < 1 there is nothing to test: '')."""
    if dof < 1 or not math.isfinite(chisqr):
        return ""
    p = float(chi2.sf(chisqr, dof))
    if p >= P_REJECT:
        return ""
    return (
        f"the model does not describe this record: chi-square {chisqr:.4g} for {dof} degrees of freedom "
        f"(reduced {chisqr / dof:.3g}, probability {p:.2g} < {P_REJECT:g}); its standard errors mean nothing"
    )


def reject(out, dof, cycles=None):
    """:func:`rejection` of an lmfit MinimizerResult ``out`` with ``dof`` degrees of freedom
    ('' without a test: fewer than CALIBRATED_CYCLES stacked ``cycles``); when it rejects, the standard errors and correlations of ``out.params`` are cleared, so
    lmfit's report prints none (the FitResult, built before, keeps them for the JSON)."""
    why = "" if uncalibrated(cycles) else rejection(float(np.sum(np.asarray(out.residual, float) ** 2)), dof)
    for p in out.params.values() if why else ():
        p.stderr, p.correl = None, None
    return why


class Loading(NamedTuple):
    """One run's constant loading: ``label``, velocity [µm/s], normal stress p [MPa]."""

    label: str
    velocity: float
    p: float


def out_of_sample_loadings(velocity, p):
    """The :class:`Loading` of each out-of-sample run of a record loaded at velocity [µm/s]
    and normal stress p [MPa] (a normal stress that would not be positive is left out)."""
    runs = [
        Loading(f"v {sign}{VELOCITY_STEP:.0%}", velocity * (1 + s * VELOCITY_STEP), p)
        for sign, s in (("-", -1), ("+", 1))
    ]
    runs += [
        Loading(f"normal stress {sign}{NORMAL_STEP_MPA:g} MPa", velocity, p + s * NORMAL_STEP_MPA)
        for sign, s in (("-", -1), ("+", 1))
        if p + s * NORMAL_STEP_MPA > 0
    ]
    return runs


def run_at(task):
    """Worker: {label, velocity [µm/s], normal_stress [MPa], regime, n_events, recurrence [s],
    mu_min, mu_max} of one run (params, Loading, duration [s], dt [s], rtol, detector
    settings). Regime "stick-slip" when the late events go on to the run's end
    (``fitting.stz.sustained``), "steady sliding" without, "solver failed" when the run fails;
    the friction range is over the run's second half (after its first loading)."""
    from .stz_objective import sustained  # the one rule for sustained stick-slip

    params, load, duration, dt, rtol, settings = task
    out = {
        "label": load.label,
        "velocity": load.velocity,
        "normal_stress": load.p,
        "regime": "solver failed",
        "n_events": 0,
        "recurrence": None,
        "mu_min": None,
        "mu_max": None,
    }
    res = simulate(
        params,
        constant_rate(velocity=load.velocity, normal_stress=load.p, duration=duration),
        rtol=rtol,
        dt=dt,
        max_steps=400_000,
    )
    if not res.ok:
        return out
    table = res.table()
    mu = table["mu"].to_numpy(float)[len(table) // 2 :]
    out.update(mu_min=float(np.min(mu)), mu_max=float(np.max(mu)))
    cat = events.detect(table, settings) if len(table) > 10 else events.make_catalogue([])
    late = events.late(cat)
    out["n_events"] = len(cat)
    ok = len(cat) > 1 and sustained(cat, duration)
    out["regime"] = "stick-slip" if ok else "steady sliding"
    if ok:
        out["recurrence"] = float(np.nanmedian(late["recurrence"].to_numpy(float)))
    return out


def out_of_sample_doubts(runs):
    """Doubts of the out-of-sample runs: within ±VELOCITY_STEP of the fitted velocity the
    stick-slip disappears or the friction leaves MU_RANGE."""
    out = []
    for r in runs:
        if not r["label"].startswith("v "):
            continue
        if r["regime"] != "stick-slip":
            out.append(
                f"the fitted set does not stick-slip at {r['label']} of the fitted velocity "
                f"({r['velocity']:.4g} µm/s): {r['regime']}"
            )
        if r["mu_min"] is not None and not (MU_RANGE[0] <= r["mu_min"] and r["mu_max"] <= MU_RANGE[1]):
            out.append(
                f"the fitted set's friction leaves [{MU_RANGE[0]:g}, {MU_RANGE[1]:g}] at {r['label']} of the "
                f"fitted velocity: {r['mu_min']:.3g} to {r['mu_max']:.3g}"
            )
    return out


def slip_character(catalogue, dt):
    """{duration [s], duration_upper_bound, peak_slip_rate [µm/s] (None without a slip
    column), fall_rate [MPa/s], class} of the late events of a detector catalogue of a
    table sampled every dt [s]: medians, and the majority ``event_class``; None with no
    late event. A duration within SAMPLING_LIMIT intervals is an upper bound."""
    late = events.late(catalogue)
    if not len(late):
        return None

    def median(col):
        v = late[col].to_numpy(float) if col in late else np.array([])
        v = v[np.isfinite(v)]
        return float(np.median(v)) if v.size else None

    duration = median("duration")
    classes = late["event_class"].astype(str).value_counts() if "event_class" in late else None
    return {
        "duration": duration,
        "duration_upper_bound": bool(duration is not None and duration <= SAMPLING_LIMIT * dt * (1 + 1e-9)),
        "peak_slip_rate": median("peak_slip_rate"),
        "fall_rate": median("fall_rate"),
        "class": None if classes is None or classes.empty else str(classes.index[0]),
    }


def slip_doubts(record, model):
    """Doubts comparing the slip character of the record and the model (:func:`slip_character`):
    a different class, in words, and a duration or peak slip rate more than SLIP_FACTOR
    apart (a duration at the sampling limit on both sides, or on the record's side with the
    model's shorter, cannot be compared: the record only bounds it)."""
    if record is None or model is None:
        return []
    out = []
    if record["class"] and model["class"] and record["class"] != model["class"]:
        out.append(f"the model's slips are {model['class']} where the record's are {record['class']}")
    d_r, d_m = record["duration"], model["duration"]
    bounded = record["duration_upper_bound"] and (model["duration_upper_bound"] or (d_m or 0) <= (d_r or 0))
    if d_r and d_m and not bounded and _apart(d_r, d_m):
        out.append(
            f"the model's slips last {d_m:.3g} s where the record's last {d_r:.3g} s "
            f"(more than {SLIP_FACTOR:g} times {'shorter' if d_m < d_r else 'longer'})"
        )
    v_r, v_m = record["peak_slip_rate"], model["peak_slip_rate"]
    if v_r and v_m and not bounded and _apart(v_r, v_m):
        out.append(
            f"the model's peak slip rate {v_m:.3g} µm/s is more than {SLIP_FACTOR:g} times the record's {v_r:.3g} µm/s"
            if v_m > v_r
            else f"the model's peak slip rate {v_m:.3g} µm/s is less than 1/{SLIP_FACTOR:g} of the record's "
            f"{v_r:.3g} µm/s"
        )
    return out


def _apart(a, b):
    return a > 0 and b > 0 and max(a / b, b / a) > SLIP_FACTOR
