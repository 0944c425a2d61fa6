"""The paper's claims and their verdicts: stated values, tolerances and claim tables.

A :class:`Claim` is one row of a figure's claim table: the paper's statement, the stated
value, the value measured in this run (from ``measures``) and a verdict. Tolerances are
ours where the paper gives a round number (docs/reproduce.md §Verdicts).
"""

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..events.stats import finite_mean, late, recurrence_slope, stick_mask
from ..explore import calibrate
from ..model.params import load_params
from . import base_rates
from .measures import late_stats, loading_slopes, plastic_rate_stats
from .protocols import repository_path

#: Values the paper states (Section 4), with the tolerance we use for a verdict
#: (docs/reproduce.md §Verdicts). "≈ 12 µm" is read as 12 µm ± 25 %.
STATED = {
    "recurrence": (10.0, 20.0),  # s, "recurrence time of 10-20 s" (Section 4, Fig 4 text)
    "thickness_drop": (9.0, 15.0),  # µm, "roughly 12 µm" (after eq (18)), ±25 %
    "thickness_drop_nominal": 12.0,  # µm
    "stick_slip_pressures": (4.0, 8.0),  # MPa, Fig 4 caption
    "steady_pressure": 2.0,  # MPa, "at p = 2 MPa and below ... steady sliding"
    "chi_rise_spread": 0.2,  # "roughly independent of p": (max - min)/mean of Δchi below this
    "stick_rate_fraction": 0.9,  # "almost always" gdot_pl >= imposed / 10
    "stick_rate_decades": (-1.5, -0.5),  # "roughly an order of magnitude smaller": log10 ratio
    "slip_rate_ratio": 10.0,  # "exceedingly large during slip": peak >= 10 x imposed
    "velocity_exponent": base_rates.ONE_OVER_V,  # recurrence ∝ 1/v within ±25 % (ours; docs/reproduce.md §Verdicts)
}


#: the targets group of the Penn State glass-bead record at 8 MPa (data/paper_claims.toml)
RECORD_GROUP = "psu-glass-beads-8mpa"


def record_bands(targets=None, group=RECORD_GROUP):
    """{quantity: (lo, hi, velocity [µm/s])} of the PSU biax glass-bead record's catalogued
    values at 8 MPa, from the targets file (Fig 5 bands: catalogued values, not data)."""
    claims = calibrate.load_targets(targets or repository_path("data", "paper_claims.toml"))
    return {t.quantity: (t.lo, t.hi, t.velocity) for t in claims.targets if t.group == group}


# --- claims ---------------------------------------------------------------------------------
PASS, FAIL, UNTESTED = "pass", "fail", "not tested"


@dataclass(frozen=True)
class Claim:
    """One row of a claim table: figure number, preset (or data source), the paper's
    claim, the stated value, the measured value (text made from numbers of this run),
    verdict (pass / fail / not tested), whether it counts toward the figure verdict, its role
    ("target": the preset drawn was calibrated on it; "prediction": held out), the name of
    the calibration target in ``data/paper_claims.toml`` it corresponds to ("" for none) and,
    for a prediction of a calibrated preset, its base rate (:mod:`.base_rates`: the share of
    the logged target-meeting sets that pass it; None when not logged or not calibrated)."""

    figure: str
    source: str
    claim: str
    stated: str
    measured: str
    verdict: str
    counts: bool = True
    role: str = "prediction"
    target: str = ""
    base_rate: float = None
    base_pool: int = None  # the number of sets the base rate is a share of


TARGET, PREDICTION, INFORMATION = "target", "prediction", "information"
#: the calibration targets of data/paper_claims.toml that the claim tables check
TARGETS = {
    "stick_slip": "stick-slip at 4-8 MPa",
    "steady": "steady sliding at 2 MPa and below",
    "recurrence_8": "recurrence 10-20 s at 8 MPa",
    "recurrence_other": "recurrence 10-20 s at 4 and 6 MPa",
    "thickness": "thickness drop about 12 µm",
    "chi_rise": "compactivity rises during stick",
    "chi_drop": "compactivity drops at slip",
    "stick_rate": "stick-phase plastic rate below, but within 10x of, the imposed rate",
    "slope": "recurrence decreases with normal stress",
    "chi_spread": "compactivity rise roughly independent of normal stress",
    "record_recurrence": "record: recurrence 9.66 s",
    "record_stress_drop": "record: stress drop 0.68 MPa",
}


def with_role(claim, preset, target, rate=None):
    """``claim`` tagged with calibration target ``target`` (a name, "" for none) and its role
    for ``preset``: "target" when the preset was calibrated on it (or on every claim without
    saying which), else "prediction". A target does not count toward the figure verdict. A
    prediction of a calibrated preset carries its base rate (of ``target``, or of the
    :data:`.base_rates.EXTRA` name ``rate`` for a quantity the targets do not name) and counts
    only when that base rate is known and below :data:`.base_rates.IMPLIED` (otherwise it is
    implied by the targets, or cannot be shown not to be)."""
    names = base_rates.calibrated_on(preset)
    role = TARGET if names is None or (target and target in names) else PREDICTION
    counts, base, pool = claim.counts and role == PREDICTION, None, None
    if role == PREDICTION and names:
        rates, pool = base_rates.base_rates(str(preset))
        base = rates.get(rate or target)
        counts = counts and base is not None and base < base_rates.IMPLIED
    return replace(claim, role=role, target=target, counts=counts, base_rate=base, base_pool=pool)


def rate_note(claim):
    """'implied by the targets (base rate 0.98 of 40 sets)', 'base rate 0.11 of 40 sets', '...:
    no target-meeting set passes' (rate 0), 'base rate unknown (3 set(s) in the pool)', or ''."""
    if claim.base_rate is None:
        return "" if claim.base_pool is None else f"base rate unknown ({claim.base_pool} set(s) in the pool)"
    of = f"of {claim.base_pool} sets"
    if claim.base_rate >= base_rates.IMPLIED:
        return f"implied by the targets (base rate {claim.base_rate:.2f} {of})"
    return f"base rate {claim.base_rate:.2f} {of}" + (": no target-meeting set passes" if claim.base_rate == 0 else "")


def verdict(ok):
    """PASS / FAIL from a truth value; UNTESTED for None."""
    return UNTESTED if ok is None else (PASS if ok else FAIL)


def as_shown(claim):
    """``claim`` as a table shows it: a prediction that does not count and has no base rate (a
    reference preset's row, a number shown for information, a prediction of a calibrated
    preset the logs cannot give a base rate for) has the role "information"."""
    if claim.role == PREDICTION and not claim.counts and claim.base_rate is None:
        return replace(claim, role=INFORMATION)
    return claim


def claims_frame(claims):
    """A DataFrame of Claim rows (the notebook's claim table), roles :func:`as_shown`."""
    return pd.DataFrame([as_shown(c).__dict__ for c in claims], columns=list(Claim.__dataclass_fields__))


def figure_verdict(claims):
    """PASS when every counted, tested prediction passes; FAIL when one fails; UNTESTED when
    none was tested. Targets (claims the preset was calibrated on) are shown, not counted."""
    tested = [c for c in claims if c.counts and c.role == PREDICTION and c.verdict != UNTESTED]
    if not tested:
        return UNTESTED
    return PASS if all(c.verdict == PASS for c in tested) else FAIL


def _fmt(x, nd=3):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{nd}g}"


def _per_p(values, unit=""):
    return ", ".join(f"{p:g} MPa: {_fmt(v)}{unit}" for p, v in values.items())


def _recurrence_rows(figure, preset, rec, stated, counts):
    """The recurrence claim split as the calibration splits it: at 8 MPa, and at the other
    pressures of ``rec`` {p: s} (each row its own calibration target name)."""
    rl, rh = STATED["recurrence"]
    out = []
    for key, part in (
        ("recurrence_8", {p: v for p, v in rec.items() if p == 8.0}),
        ("recurrence_other", {p: v for p, v in rec.items() if p != 8.0}),
    ):
        if part:
            ok = all(math.isfinite(v) and rl <= v <= rh for v in part.values())
            where = ", ".join(f"{p:g}" for p in part)
            out.append(
                with_role(
                    Claim(
                        figure,
                        preset,
                        f"recurrence time 10-20 s at {where} MPa",
                        stated,
                        "mean recurrence: " + _per_p(part, " s"),
                        verdict(ok),
                        counts,
                    ),
                    preset,
                    TARGETS[key] if key == "recurrence_8" or set(part) <= {4.0, 6.0} else "",
                )
            )
    return out


def stick_slip_claims(figure, runs, counts=True):
    """Fig 4 claims for {p: Run} of one preset: stick-slip at 4-8 MPa, recurrence 10-20 s
    (at 8 MPa and at the other pressures, as calibrated), steady sliding at 2 MPa, stick-phase
    loading slope below the initial one."""
    preset = next(iter(runs.values())).preset
    lo, hi = STATED["stick_slip_pressures"]
    out = []
    stats = {p: late_stats(r) for p, r in runs.items()}
    sel = {p: s for p, s in stats.items() if lo <= p <= hi}
    if sel:
        ok = all(s["n_late"] >= 2 for s in sel.values())
        out.append(
            with_role(
                Claim(
                    figure,
                    preset,
                    "stick-slip at p = 4-8 MPa",
                    "≥ 2 events after the first, each p",
                    "events after the first: " + _per_p({p: s["n_late"] for p, s in sel.items()}),
                    verdict(ok),
                    counts,
                ),
                preset,
                TARGETS["stick_slip"],
            )
        )
        rl, rh = STATED["recurrence"]
        out += _recurrence_rows(
            figure, preset, {p: s["recurrence"] for p, s in sel.items()}, f"{rl:g}-{rh:g} s", counts
        )
    p2 = [p for p in runs if p <= STATED["steady_pressure"]]
    if p2:
        n = {p: stats[p]["n_late"] for p in p2}
        out.append(
            with_role(
                Claim(
                    figure,
                    preset,
                    "p = 2 MPa and below: steady sliding",
                    "0 events after the first",
                    "events after the first: " + _per_p(n),
                    verdict(all(v == 0 for v in n.values())),
                    counts,
                ),
                preset,
                TARGETS["steady"],
            )
        )
    slopes = {p: loading_slopes(r) for p, r in runs.items() if len(r.catalogue) >= 2}
    if slopes:
        ratio = {p: s[1] / s[0] for p, s in slopes.items()}
        out.append(
            with_role(
                Claim(
                    figure,
                    preset,
                    "stick-phase slope of s(t) below the initial loading slope (aseismic slip)",
                    "ratio < 1",
                    "stick / initial slope: " + _per_p(ratio),
                    verdict(all(v < 1 for v in ratio.values())),
                    counts,
                ),
                preset,
                "",
                "stick slope below initial slope",
            )
        )
    return out


def compactivity_claims(figure, runs, counts=True):
    """Fig 6 claims: chi rises during stick and drops at slip; the rise is roughly
    independent of p (p >= 4 MPa); thickness drop ≈ 12 µm."""
    preset = next(iter(runs.values())).preset
    lo, _ = STATED["stick_slip_pressures"]
    runs = {p: r for p, r in runs.items() if p >= lo and len(r.catalogue) >= 2}
    if not runs:
        return [
            Claim(
                figure,
                preset,
                "chi rises during stick, drops at slip",
                "stick-slip at p ≥ 4 MPa",
                "no stick-slip at p ≥ 4 MPa",
                FAIL,
                counts,
            )
        ]
    rising, drops = {}, {}
    for p, r in runs.items():
        m = stick_mask(r.table.time, r.catalogue)
        dchi = np.gradient(r.table.chi.to_numpy(), r.table.time.to_numpy())
        rising[p] = float(np.mean(dchi[m] > 0)) if m.any() else math.nan
        drops[p] = late_stats(r)["chi_drop"]
    out = [
        with_role(
            Claim(
                figure,
                preset,
                "chi increases during the stick phase",
                "fraction of stick time with dchi/dt > 0 ≥ 0.9",
                _per_p(rising),
                verdict(all(v >= 0.9 for v in rising.values())),
                counts,
            ),
            preset,
            TARGETS["chi_rise"],
        ),
        with_role(
            Claim(
                figure,
                preset,
                "chi drops abruptly at slip",
                "Δchi > 0 at every event",
                "mean Δchi: " + _per_p(drops),
                verdict(all(v > 0 for v in drops.values())),
                counts,
            ),
            preset,
            TARGETS["chi_drop"],
        ),
    ]
    vals = np.array(list(drops.values()))
    if len(vals) >= 2:
        spread = float((vals.max() - vals.min()) / vals.mean())
        out.append(
            with_role(
                Claim(
                    figure,
                    preset,
                    "extent of the chi increase roughly independent of p",
                    f"(max-min)/mean of Δchi < {STATED['chi_rise_spread']:g}",
                    f"{spread:.3g}",
                    verdict(spread < STATED["chi_rise_spread"]),
                    counts,
                ),
                preset,
                TARGETS["chi_spread"],
            )
        )
    th = {p: late_stats(r)["thickness_drop"] for p, r in runs.items()}
    out.append(thickness_claim(figure, preset, th, counts))
    return out


def thickness_claim(figure, source, drops, counts=True):
    """Thickness drop per event ≈ 12 µm (stated after eq (18)); ``drops`` {p: µm}."""
    lo, hi = STATED["thickness_drop"]
    ok = all(math.isfinite(v) and lo <= v <= hi for v in drops.values())
    return with_role(
        Claim(
            figure,
            source,
            "thickness drop per event ≈ 12 µm",
            f"{lo:g}-{hi:g} µm (12 µm ± 25 %)",
            "mean drop: " + _per_p(drops, " µm"),
            verdict(ok),
            counts,
        ),
        source,
        TARGETS["thickness"],
    )


def recurrence_claim(figure, source, rec, counts=True):
    """Recurrence 10-20 s at every p of ``rec`` {p: s}: a list of rows, at 8 MPa and at the
    other pressures (the calibration's split, each with its own role)."""
    rl, rh = STATED["recurrence"]
    return _recurrence_rows(figure, source, rec, f"{rl:g}-{rh:g} s (stated, not data)", counts)


def plastic_rate_claims(figure, run, counts=True):
    """Fig 7 claims for one Run (p = 8 MPa)."""
    s = plastic_rate_stats(run)
    if not math.isfinite(s["median_decades"]):
        return [
            Claim(
                figure,
                f"{run.preset}, {run.normal_stress:g} MPa",
                "gdot_pl in the stick phase vs imposed rate",
                "stick-slip",
                f"no stick phase: {len(run.catalogue)} slip events, peak gdot_pl/gdot = {_fmt(s['peak_ratio'])}",
                FAIL,
                counts,
            )
        ]
    lo, hi = STATED["stick_rate_decades"]
    f = STATED["stick_rate_fraction"]
    src = f"{run.preset}, {run.normal_stress:g} MPa"
    return [
        Claim(
            figure,
            src,
            "stick phase: gdot_pl roughly an order of magnitude below the imposed rate "
            "(caption; the text says within a decade: information only)",
            f"median log10(gdot_pl/gdot) in [{lo:g}, {hi:g}]",
            f"{_fmt(s['median_decades'])}",
            verdict(math.isfinite(s["median_decades"]) and lo <= s["median_decades"] <= hi),
            False,
        ),
        with_role(
            Claim(
                figure,
                src,
                "stick phase: gdot_pl almost always within an order of magnitude of the imposed rate",
                f"fraction of stick time with gdot_pl ≥ gdot/10 ≥ {f:g}",
                _fmt(s["fraction_above_tenth"]),
                verdict(math.isfinite(s["fraction_above_tenth"]) and s["fraction_above_tenth"] >= f),
                counts,
            ),
            run.preset,
            TARGETS["stick_rate"],
        ),
        with_role(
            Claim(
                figure,
                src,
                "gdot_pl never drops to 0 during stick",
                "min gdot_pl/gdot > 0",
                _fmt(s["min_ratio"]),
                verdict(math.isfinite(s["min_ratio"]) and s["min_ratio"] > 0),
                counts,
            ),
            run.preset,
            "",
            "stick plastic rate never 0",
        ),
        with_role(
            Claim(
                figure,
                src,
                "gdot_pl exceedingly large during slip",
                f"peak gdot_pl/gdot ≥ {STATED['slip_rate_ratio']:g}",
                _fmt(s["peak_ratio"]),
                verdict(s["peak_ratio"] >= STATED["slip_rate_ratio"]),
                counts,
            ),
            run.preset,
            "",
            "peak plastic rate >= 10x imposed",
        ),
    ]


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


def recurrence_slope_claim(figure, source, points, counts=True):
    """Recurrence decreases with normal stress (Section 1 experiments, Fig 8): least-squares
    slope of the mean recurrence vs p [s/MPa] < 0 (data/paper_claims.toml has the same target)."""
    pts = points[np.isfinite(points["mean"])]
    if len(pts) < 2:
        claim = Claim(
            figure,
            source,
            "recurrence decreases with normal stress",
            "slope < 0 s/MPa",
            f"{len(pts)} pressure(s) with a recurrence",
            FAIL,
            counts,
        )
    else:
        slope = recurrence_slope(pts.normal_stress, pts["mean"])
        claim = Claim(
            figure,
            source,
            "recurrence decreases with normal stress",
            "slope < 0 s/MPa",
            f"{slope:.3g} s/MPa",
            verdict(slope < 0),
            counts,
        )
    return with_role(claim, source, TARGETS["slope"])


def velocity_dependence_claim(figure, source, rec, counts=True):
    """Recurrence ∝ 1/v at one normal stress (a constant stress drop loaded at a rate ∝ v):
    the least-squares exponent of log recurrence against log velocity, ``rec`` {v [µm/s]: s},
    within ±25 % of -1 (STATED["velocity_exponent"]). A prediction: the calibration fits one
    velocity (its base rate: the velocity exponent of the prediction log, base_rates.EXTRA)."""
    lo, hi = STATED["velocity_exponent"]
    pts = {v: r for v, r in rec.items() if math.isfinite(r) and r > 0}
    k = float(np.polyfit(np.log(list(pts)), np.log(list(pts.values())), 1)[0]) if len(pts) >= 2 else math.nan
    where = ", ".join(f"{v:g} µm/s: {_fmt(r)} s" for v, r in rec.items())
    claim = Claim(
        figure,
        source,
        "recurrence ∝ 1/v (constant stress drop, loading rate ∝ v)",
        f"exponent of recurrence vs v in [{lo:g}, {hi:g}]",
        f"{_fmt(k)} ({where})",
        verdict(math.isfinite(k) and lo <= k <= hi),
        counts,
    )
    return with_role(claim, source, "", "recurrence ~ 1/v")


def calibration_claims(figure, preset, targets=None):
    """The calibration targets (``data/paper_claims.toml``) evaluated by ``stzlab.explore.calibrate``
    for ``preset``, one information row per target (the calibration's own reading of the
    paper, next to this report's)."""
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
    return out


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
