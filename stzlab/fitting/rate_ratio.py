"""A model's steady-state rate dependence against a velocity step's a − b, by magnitude as well
as sign (docs/rsf.md §5): the ratio model / data with its band over the data's interval."""

import math
from dataclasses import dataclass

#: band of the ratio model / data a − b for "the model's rate dependence matches the data's": the
#: same sign and within a factor 3 either way. The data's own a − b moves by about 1.5x between
#: laws, stiffness choices and detrend routes (docs/rsf.md §5, §7), so a factor 3 is the closest a
#: model can be asked to come; a sign check alone passed a 60x disagreement on p655.
RATE_RATIO_BAND = (1 / 3, 3.0)


@dataclass(frozen=True)
class RateDependenceRatio:
    """A model's a − b against a step's: ratio model / data, its band over the data's
    interval (lo, hi; infinite when the data's interval contains 0), whether the model's
    value lies inside the data's interval (``agrees``) and whether the ratio lies in
    RATE_RATIO_BAND (``within_band``: same sign, within a factor 3)."""

    ratio: float
    band: tuple
    agrees: bool
    within_band: bool


def rate_dependence_ratio(model_a_minus_b_over_p, fit, interval=None):
    """Compare a model's steady-state rate dependence (dimensionless a − b; for the STZ model the
    (A − B)/p of ``model.mapping.stz_to_rsf``) with a step's, by magnitude as well as sign.
    ``fit``: a :class:`StepFit` (or anything with ``a_minus_b`` and ``interval``), or the data's
    a − b as a number with its ``interval`` (lo, hi; None: the value alone)."""
    m = float(model_a_minus_b_over_p)
    if isinstance(fit, (int, float)):
        amb = float(fit)
        lo, hi = interval if interval is not None else (amb, amb)
    else:
        amb, (lo, hi) = fit.a_minus_b, fit.interval
    ratio = m / amb if amb else math.inf
    band = (-math.inf, math.inf) if lo <= 0 <= hi else tuple(sorted((m / hi, m / lo)))
    low, high = RATE_RATIO_BAND
    return RateDependenceRatio(
        ratio=ratio,
        band=band,
        agrees=bool(lo <= m <= hi),
        within_band=bool(math.isfinite(ratio) and low <= ratio <= high),
    )
