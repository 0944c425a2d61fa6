"""Claim tables of the simulated scenes (Figures 4, 6, 7 and 8): stick-slip and steady sliding,
compactivity rise and drop, thickness drop, recurrence, plastic rate, and how recurrence
varies with normal stress and loading velocity; each a list of :class:`.claims.Claim` rows."""

import math

import numpy as np

from ..events.stats import recurrence_slope, stick_mask
from .claims import FAIL, STATED, TARGETS, Claim, _fmt, _per_p, verdict, with_role
from .measures import late_stats, loading_slopes, plastic_rate_stats, stick_shape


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


def stick_shape_claims(figure, preset, runs, counts=True):
    """Fig 4's shape predictions for {p: Run} at 4-8 MPa (measures.stick_shape; tolerances
    STATED, docs/reproduction.md Fig 4): pre-failure softening at every p, and, with two or
    more pressures, the trough s/p (dynamic friction) and the s/p drop the same across p. Each
    a prediction with its base_rates.EXTRA base rate."""
    sh = stick_shape(runs)
    rows = (
        (
            "pre-failure softening: the stick's stress rate falls before failure, every p",
            f"early / late stick stress rate ≥ {STATED['softening_min']:g}",
            "early / late: " + _per_p(sh.curvature),
            sh.softening >= STATED["softening_min"],
            "pre-failure softening at 4-8 MPa",
        ),
        (
            "dynamic friction (s/p at the trough) the same at 4-8 MPa",
            f"max - min ≤ {STATED['trough_spread']:g}",
            f"trough s/p: {_per_p(sh.trough)}; max - min {_fmt(sh.trough_spread)}",
            sh.trough_spread <= STATED["trough_spread"],
            "trough s/p the same at 4-8 MPa",
        ),
        (
            "s/p drop per slip the same at 4-8 MPa",
            f"(max - min)/mean ≤ {STATED['drop_spread']:g}",
            f"s/p drop: {_per_p(sh.drop)}; (max - min)/mean {_fmt(sh.drop_spread)}",
            sh.drop_spread <= STATED["drop_spread"],
            "s/p drop the same at 4-8 MPa",
        ),
    )
    rows = rows if len(runs) >= 2 else rows[:1]  # a spread needs two pressures
    return [
        with_role(Claim(figure, preset, claim, stated, measured, verdict(bool(ok)), counts), preset, "", rate)
        for claim, stated, measured, ok, rate in rows
    ]


def stick_slip_claims(figure, runs, counts=True):
    """Fig 4 claims for {p: Run} of one preset: stick-slip at 4-8 MPa, recurrence 10-20 s
    (at 8 MPa and at the other pressures, as calibrated), steady sliding at 2 MPa, stick-phase
    loading slope below the initial one, and the shape predictions (:func:`stick_shape_claims`)."""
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
        out += stick_shape_claims(figure, preset, {p: runs[p] for p in sel}, counts)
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
