"""Claim tables against laboratory numbers: one model run vs one experiment, the calibration
targets of ``data/paper_claims.toml`` and the PSU glass-bead record's catalogued values
(Fig 5 bands: catalogued values, not data); each a list of :class:`.claims.Claim` rows."""

import math
from dataclasses import replace

from ..events.stats import finite_mean, late
from ..explore import calibrate
from ..model.presets import load_params
from .claims import INFORMATION, TARGET, TARGETS, Claim, _fmt, verdict, with_role
from .measures import late_stats
from .protocols import repository_path

#: the targets group of the Penn State glass-bead record at 8 MPa (data/paper_claims.toml)
RECORD_GROUP = "psu-glass-beads-8mpa"


def record_bands(targets=None, group=RECORD_GROUP):
    """{quantity: (lo, hi, velocity [µm/s])} of the PSU biax glass-bead record's catalogued
    values at 8 MPa, from the targets file (Fig 5 bands: catalogued values, not data)."""
    claims = calibrate.load_targets(targets or repository_path("data", "paper_claims.toml"))
    return {t.quantity: (t.lo, t.hi, t.velocity) for t in claims.targets if t.group == group}


def experiment_claims(figure, run, exp_cat, label):
    """Model vs one experiment: mean recurrence and stress drop within 25 %."""
    ms, es = (
        late_stats(run),
        {"recurrence": finite_mean(late(exp_cat).recurrence), "stress_drop": finite_mean(late(exp_cat).stress_drop)},
    )
    out = []
    for key, unit in (("recurrence", "s"), ("stress_drop", "MPa")):
        rel = abs(ms[key] - es[key]) / es[key] if es[key] else math.nan
        out.append(
            with_role(
                Claim(
                    figure,
                    f"{run.preset} vs {label}",
                    f"model {key.replace('_', ' ')} agrees with experiment",
                    "within 25 %",
                    f"model {_fmt(ms[key])} {unit}, experiment {_fmt(es[key])} {unit}",
                    verdict(math.isfinite(rel) and rel <= 0.25),
                ),
                run.preset,
                TARGETS[f"record_{key}"],
            )
        )
    return out


def calibration_claims(figure, preset, targets=None):
    """The calibration targets (``data/paper_claims.toml``) evaluated by ``stzlab.explore.calibrate``
    for ``preset``, one row per target (the calibration's own reading of the paper, next to
    this report's): role "target" for those the preset was calibrated on, else "information"
    (shown for context, no base rate: no figure verdict counts these rows)."""
    claims = calibrate.load_targets(targets or repository_path("data", "paper_claims.toml"))
    res = calibrate.evaluate(load_params(preset), claims)
    out = []
    for tg in claims.targets:
        if tg.quantity in calibrate.CROSS_RUN:
            measured = f"{_fmt(res.cross[tg.name])} {calibrate.QUANTITIES[tg.quantity]}".strip()
        else:
            at = "" if tg.velocity is None else f" and {tg.velocity:g} µm/s"
            measured = ", ".join(
                f"{p:g} MPa{at}: {_fmt(res.per_run[k].value(tg.quantity))}" for p, k in zip(tg.runs, tg.run_keys)
            )
        bounds = f"[{_fmt(tg.lo)}, {_fmt(tg.hi)}] {calibrate.QUANTITIES[tg.quantity]}".strip()
        dist = res.distances[tg.name]
        out.append(
            with_role(
                Claim(
                    figure,
                    f"{preset} (calibration claim)",
                    tg.name,
                    f"{tg.quantity} in {bounds}",
                    f"{measured} (distance {_fmt(dist)})",
                    verdict(res.misfits[tg.name] == 0),
                    False,
                ),
                preset,
                tg.name,
            )
        )
    return [
        c if c.role == TARGET else replace(c, role=INFORMATION, base_rate=None, base_pool=None, base_off=None)
        for c in out
    ]


def record_claims(figure, preset, targets=None, group=RECORD_GROUP):
    """The PSU glass-bead record's catalogued values (8 MPa, 5.81 µm/s; ``data/paper_claims.toml``
    group ``psu-glass-beads-8mpa``) against the full model with ``preset``: one counted row per
    value, with its signed distance. A prediction unless the preset was calibrated on it."""
    claims = calibrate.load_targets(targets or repository_path("data", "paper_claims.toml"))
    record = tuple(t for t in claims.targets if t.group == group)
    sub = calibrate.Claims((), claims.velocity, claims.duration, record, claims.path)
    res = calibrate.evaluate(load_params(preset), sub)
    out = []
    for tg in record:
        unit = calibrate.QUANTITIES[tg.quantity]
        value = res.per_run[tg.run_keys[0]].value(tg.quantity)
        measured = (
            f"{tg.runs[0]:g} MPa, {tg.velocity:g} µm/s: {_fmt(value)} {unit} (distance {_fmt(res.distances[tg.name])})"
        )
        out.append(
            with_role(
                Claim(
                    figure,
                    f"{preset} vs PSU record (catalogued)",
                    tg.name,
                    f"[{_fmt(tg.lo)}, {_fmt(tg.hi)}] {unit}".strip(),
                    measured,
                    verdict(res.misfits[tg.name] == 0),
                ),
                preset,
                tg.name,
            )
        )
    return out
