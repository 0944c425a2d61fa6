"""The paper's claims and their verdicts: stated values, tolerances, the claim record and its roles.

A :class:`Claim` is one row of a figure's claim table: the paper's statement, the stated
value, the value measured in this run (from ``measures``) and a verdict. Tolerances are
ours where the paper gives a round number (docs/reproduce.md §Verdicts). The tables are
built in ``scene_claims`` (the simulated scenes) and ``lab_claims`` (experiments, the
calibration targets and the catalogued record).
"""

import math
from dataclasses import dataclass, replace

import pandas as pd

from . import base_rates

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
    "softening_min": base_rates.SOFTENING_MIN,  # early / late stick stress rate, every p (ours; docs Fig 4)
    "trough_spread": base_rates.TROUGH_SPREAD,  # max - min of the trough s/p over 4-8 MPa (ours)
    "drop_spread": base_rates.DROP_SPREAD,  # (max - min)/mean of the s/p drop over 4-8 MPa (ours)
    "velocity_exponent": base_rates.ONE_OVER_V,  # recurrence ∝ 1/v within ±25 % (ours; docs/reproduce.md §Verdicts)
}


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
    base_off: float = None  # a box log's (table1-rho): the share of its sets missing the targets that pass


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
    counts = claim.counts and role == PREDICTION
    claim = replace(claim, role=role, target=target, counts=counts, base_rate=None, base_pool=None, base_off=None)
    if role == PREDICTION and names:
        rates, pool = base_rates.base_rates(str(preset))
        return with_base_rate(claim, rates.get(rate or target), pool)
    return claim


def with_base_rate(claim, base, pool, off=None):
    """``claim`` carrying base rate ``base`` (None: unknown) of a pool of ``pool`` sets (and, from
    a box log, ``off``: the share of its sets missing the targets that pass); it counts only when
    it counted before and its base rate is known and below :data:`.base_rates.IMPLIED`."""
    counts = claim.counts and base is not None and base < base_rates.IMPLIED
    return replace(claim, counts=counts, base_rate=base, base_pool=pool, base_off=off)


def rate_note(claim):
    """'implied by the targets (base rate 0.98 of 40 sets)', 'base rate 0.11 of 40 sets', '...:
    no target-meeting set passes' (rate 0), 'base rate unknown (3 set(s) in the pool)', or '';
    with a box log's off-target share, '... of 40 sets; 0.97 of the sets that miss the targets'."""
    if claim.base_rate is None:
        return "" if claim.base_pool is None else f"base rate unknown ({claim.base_pool} set(s) in the pool)"
    of = f"of {claim.base_pool} sets"
    if claim.base_off is not None:
        of += f"; {claim.base_off:.2f} of the sets that miss the targets"
    if claim.base_rate >= base_rates.IMPLIED:
        return f"implied by the targets (base rate {claim.base_rate:.2f} {of})"
    return f"base rate {claim.base_rate:.2f} {of}" + (": no target-meeting set passes" if claim.base_rate == 0 else "")


def verdict(ok):
    """PASS / FAIL from a truth value; UNTESTED for None."""
    return UNTESTED if ok is None else (PASS if ok else FAIL)


def as_shown(claim):
    """``claim`` as a table shows it: a prediction that does not count and is not implied by
    the targets (a reference preset's row, a number shown for information such as Fig 4's
    calibration claims, a prediction of a calibrated preset the logs cannot give a base rate
    for) has the role "information"; the base rate of a row shown for information (one not
    counted whatever its rate) is dropped, the pool size of an unknown rate kept."""
    if claim.role != PREDICTION or claim.counts:
        return claim
    if claim.base_rate is None:
        return replace(claim, role=INFORMATION)
    if claim.base_rate < base_rates.IMPLIED:
        return replace(claim, role=INFORMATION, base_rate=None, base_pool=None, base_off=None)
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
