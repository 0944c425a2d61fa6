"""Plausibility of fitted rate-and-state values for laboratory gouge (docs/rsf.md §5): a fit
can converge, with small standard errors, to values no lab layer has (a p655 229 → 20 µm/s
step once gave them without a word). Each value outside its range is a doubt, one line each:
printed per step, in the JSON's ``doubts`` and in the report.

Ranges (lab gouge and bare rock at 1-100 MPa, as reviewed by Marone 1998, Annu. Rev. Earth
Planet. Sci. 26: a, b ~ 0.001-0.02, Dc ~ 1-100 µm): |a|, |b| (and |b2|) at most
AB_MAX = 0.1, Dc (and Dc2) within DC_RANGE_UM = 0.1-10,000 µm, and a fitted stiffness k
within K_FACTOR = 10 of the record's own loading slope at the step
(:func:`loading_stiffness`), and b ≥ 0 (the evolution effect of every published lab gouge
opposes the direct effect): generous by a factor of 5-100 on the published spreads, so a
value outside is not a lab value, not merely an unusual one.
"""

import math

import numpy as np

#: most |a|, |b|, |b2| of a lab gouge (the published values are at most ~0.02)
AB_MAX = 0.1
#: (least, most) Dc, Dc2 [µm] of a lab gouge (published 1-100 µm)
DC_RANGE_UM = (0.1, 10_000.0)
#: largest factor between a fitted k [1/µm] and the record's loading slope at the step
K_FACTOR = 10.0
#: share of the direct effect friction falls back by after its extreme (the evolution effect)
TURN_BACK = 0.2
#: fewest samples for a loading slope
MIN_SLOPE_SAMPLES = 4


def value_doubts(values):
    """Lines for each of a, b, b2 beyond ±AB_MAX, a negative b, and Dc, Dc2 [µm] outside
    DC_RANGE_UM in ``values`` ({name: value}); [] when all are plausible (or absent)."""
    out = []
    for name in ("a", "b", "b2"):
        v = values.get(name)
        if v is not None and math.isfinite(v) and abs(v) > AB_MAX:
            out.append(f"{name} = {v:.4g} is implausible for a lab gouge (|{name}| ≤ {AB_MAX:g}, docs/rsf.md §5)")
    b = values.get("b")
    if b is not None and math.isfinite(b) and -AB_MAX <= b < 0:
        out.append(
            f"b = {b:.4g} is negative: after the direct effect friction keeps moving the same way instead of "
            "evolving back, which the published lab gouges do not show (b ≥ 0; docs/rsf.md §5): a doubt"
        )
    lo, hi = DC_RANGE_UM
    for name in ("Dc", "Dc2"):
        v = values.get(name)
        if v is not None and math.isfinite(v) and not lo <= v <= hi:
            out.append(f"{name} = {v:.4g} µm is implausible for a lab gouge ({lo:g}–{hi:,.0f} µm, docs/rsf.md §5)")
    return out


def loading_stiffness(window):
    """The stiffness [1/µm] the record shows at its first velocity change from v1 to v2 [µm/s]:
    just after it the layer still slips at v1, so dμ/dt = k (v2 - v1). The rate at the change
    is the linear term of a quadratic in time through friction from the change to the direct
    effect's extreme (``_first_extreme``; time, not the measured lp_disp, whose noise at 1 kHz
    exceeds a sample's motion: the load point follows the window's piecewise-constant history).
    Within 20 % of the true k on up-steps, a factor 2-3.5 low on down-steps (the slip rate
    falls at once; synthetic steps and p655, docs/rsf.md §5); None from fewer than
    MIN_SLOPE_SAMPLES samples."""
    t, mu = window.t, window.mu
    v1, v2 = window.velocities[0], window.velocities[1]
    end = window.change_times[1] if len(window.change_times) > 1 else math.inf
    after = np.flatnonzero((t >= window.change_times[0]) & (t < end))
    if len(after) < MIN_SLOPE_SAMPLES or v1 == v2:
        return None
    rise = (mu[after] - mu[after[0]]) * (1.0 if v2 > v1 else -1.0)  # towards the direct effect
    stretch = after[: _first_extreme(rise) + 1]
    if len(stretch) < MIN_SLOPE_SAMPLES:
        return None
    rate = np.polyfit(t[stretch] - t[stretch[0]], mu[stretch], 2)[1]  # dμ/dt at the change [1/s]
    k = rate / (v2 - v1)
    return float(k) if k > 0 else None


def _first_extreme(rise):
    """Index of the direct effect's extreme in ``rise`` (friction change since the step, signed
    so that the direct effect is positive): the maximum before friction first falls back by
    TURN_BACK of it and by more than 5 noise sigmas (later drifts, a next step, are not it)."""
    noise = 1.4826 * np.median(np.abs(np.diff(rise))) / np.sqrt(2.0)  # robust, per sample
    top = np.maximum.accumulate(rise)
    turned = np.flatnonzero((top - rise > TURN_BACK * top) & (top - rise > 5 * noise) & (top > 5 * noise))
    end = turned[0] if len(turned) else len(rise)
    return int(np.argmax(rise[:end]))


def stiffness_doubt(k, window):
    """A line when the fitted k [1/µm] is more than K_FACTOR from the record's loading slope
    (:func:`loading_stiffness`) of ``window``; None otherwise or without a slope."""
    seen = loading_stiffness(window)
    if seen is None or k is None or not math.isfinite(k) or k <= 0:
        return None
    if seen / K_FACTOR <= k <= seen * K_FACTOR:
        return None
    return (
        f"k = {k:.3g} /µm is more than {K_FACTOR:g}× from the record's loading slope at the step "
        f"({seen:.3g} /µm, docs/rsf.md §5): implausible"
    )


def doubts(values, window=None):
    """Every plausibility doubt of fitted ``values`` ({name: value}; Dc, Dc2 [µm], k [1/µm]),
    the stiffness one only with the ``window`` it was fitted to."""
    out = value_doubts(values)
    line = stiffness_doubt(values.get("k"), window) if window is not None else None
    return out + ([line] if line else [])
