"""Claims of Figures 2 and 3: rate-and-state-like transients outside the stick-slip regime.

A velocity step (Fig 2) and a slide-hold-slide test (Fig 3) of a stably sliding preset.
Each table shows the paper's qualitative claims (predictions; for table1-rho each with its
base rate over the box log, :func:`with_box_rates`), the direct effect's size that rho was set
on (table1-rho's target), the STZ->RSF mapping of eqs (11)-(13) beside the rate-and-state
coefficients read off the run, the healing per decade of hold time, the relaxation in the
holds and the sign of the hold's volume change (information; docs/reproduction.md, 'Figures 2
and 3').
"""

import math

import numpy as np

from ..events.velocity_changes import boundary_artefacts
from .base_rates import BOX_LOGS, DIRECT_EFFECT_BAND, box_off_rates, box_rates, calibrated_on
from .claims import PREDICTION, TARGET, UNTESTED, Claim, verdict, with_base_rate
from .measures import healing_rate, step_transient


def _no_stick_slip(figure, src, run, tol=1e-3):
    """No model-native slip event (rate crossing with a peak >= 2x the imposed rate and a
    friction drop) away from the loading's segment boundaries: at a velocity change the
    imposed rate jumps through gdot_pl, and the solver pairs those boundary crossings into
    a segment-long "event" (docs/reproduce.md), which is not a stick-slip event: the
    detector's rule for drops at a lab record's velocity steps (``boundary_artefacts``),
    here with ``tol`` [s] on either side of each boundary."""
    ev = run.sim.events
    artefact = boundary_artefacts(ev.t_onset, ev.t_end, run.sim.loading.boundaries, tol, tol)
    real = np.flatnonzero(~artefact).tolist()
    return Claim(
        figure,
        src,
        "outside the stick-slip regime",
        "0 model-native slip events (away from velocity changes)",
        f"{len(real)} events ({len(ev) - len(real)} boundary artefacts ignored)",
        verdict(not real),
    )


#: the name under which table1-rho's file says what rho was set on (its ``_calibrated_on``)
DIRECT_EFFECT_TARGET = "direct effect: eq (11) A/p = 0.003 at 8 MPa, 5 µm/s"
#: smallest steady-state friction change we call a change (the resolution of Fig 3's healing)
STEADY_RESOLUTION = 1e-4


def _direct_effect(figure, src, s):
    """The direct effect at one step: friction first moves with the velocity. A prediction for
    every preset: rho's target is eq (11)'s linearised A/p (:func:`_direct_effect_size`), and
    the full model's jump need not follow it (a set that stick-slips at the faster velocity
    loses it)."""
    sign = 1.0 if s.v_after > s.v_before else -1.0
    direct = sign * (s.mu_direct - s.mu_before)
    return Claim(
        figure,
        src,
        f"direct effect at step {s.v_before:g}→{s.v_after:g} µm/s",
        "friction first moves with the velocity (Δmu·sign > 0)",
        f"{direct:.3g}",
        verdict(direct > 0),
    )


def _direct_effect_size(figure, src, run, mapping, velocity):
    """The size of the direct effect that rho was set on: eq (11)'s A/p at ``velocity`` [µm/s]
    within :data:`.base_rates.DIRECT_EFFECT_BAND`. A target of a preset calibrated on
    :data:`DIRECT_EFFECT_TARGET` (shown, not counted); information for any other."""
    lo, hi = DIRECT_EFFECT_BAND
    a = mapping["A"]
    target = DIRECT_EFFECT_TARGET in (calibrated_on(run.preset) or ())
    return Claim(
        figure,
        src,
        f"direct effect's size: eq (11) A/p at {velocity:g} µm/s (what rho was set on)",
        f"{lo:g}-{hi:g} (the lab range of a the p655 report screens against)",
        f"{a:.3g}",
        verdict(lo <= a <= hi),
        False,
        TARGET if target else PREDICTION,
        DIRECT_EFFECT_TARGET if target else "",
    )


def _evolution(figure, src, s):
    """The evolution to the steady state at the faster velocity: lower than at the slower one
    by more than :data:`STEADY_RESOLUTION` (velocity weakening over the step, what rate-and-
    state's b > a gives). Nothing in rho's choice sets it: eq (12)'s (A - B)/p is +0.002 at
    5 µm/s (velocity strengthening there), so the sign over 5 -> 50 µm/s is a prediction."""
    d = s.mu_ss_after - s.mu_ss_before
    return Claim(
        figure,
        src,
        f"evolution to a lower steady state at {s.v_after:g} µm/s",
        f"mu_ss({s.v_after:g}) - mu_ss({s.v_before:g}) < -{STEADY_RESOLUTION:g}",
        f"{d:.3g} ({d / math.log(s.v_after / s.v_before):.3g} per ln v)",
        verdict(d < -STEADY_RESOLUTION),
    )


def velocity_step_claims(figure, run, steps, mapping=None):
    """Fig 2 claims: no stick-slip; per step the direct effect (friction moves with the
    velocity at the step) and the approach to the new steady state; for the up-step, the
    evolution to a lower steady state (:func:`_evolution`); with ``mapping`` (eqs (11)-(13) at
    the first velocity) the direct effect's size rho was set on (:func:`_direct_effect_size`)
    and the mapping beside the measured step (:func:`mapping_rows`)."""
    src = f"{run.preset}, {run.normal_stress:g} MPa"
    out = [_no_stick_slip(figure, src, run)]
    for _, s in steps.iterrows():
        out.append(_direct_effect(figure, src, s))
        if s.v_after > s.v_before:
            out.append(_evolution(figure, src, s))
        err = abs(s.mu_end - s.mu_ss_after)
        out.append(
            Claim(
                figure,
                src,
                f"gradual approach to the new steady state ({s.v_after:g} µm/s)",
                "|mu(end) - mu_ss| < 1e-3",
                f"{err:.2g} (mu_ss = {s.mu_ss_after:.5f})",
                verdict(err < 1e-3),
            )
        )
    if mapping is not None:
        out.append(_direct_effect_size(figure, src, run, mapping, steps.iloc[0].v_before))
        out += mapping_rows(figure, src, run, steps, mapping)
    return with_box_rates(figure, run.preset, out)


def with_box_rates(figure, preset, claims):
    """``claims`` with their base rates where ``preset`` has a box log (:data:`.base_rates.BOX_LOGS`,
    table1-rho): each counted prediction carries the share of the log's target-meeting sets
    that pass it (its name there: "fig<figure>: <claim>"; beside it the share of the sets that
    miss the target, ``base_off``) and counts only below :data:`.base_rates.IMPLIED`; claims of
    any other preset as they are."""
    if str(preset) not in BOX_LOGS:
        return claims
    rates, pool = box_rates(str(preset))
    off = box_off_rates(str(preset))
    out = []
    for c in claims:
        name = f"fig{figure}: {c.claim}"
        out.append(with_base_rate(c, rates.get(name), pool, off.get(name)) if c.role == PREDICTION and c.counts else c)
    return out


def mapping_rows(figure, src, run, steps, mapping):
    """Information rows: A/p, B/p and L of eqs (11)-(13) at the first velocity and the run's
    rho, beside a, b and L read off the first step (:func:`.measures.step_transient`)."""
    s = steps.iloc[0]
    m = step_transient(run, s)
    rho = f"rho = {run.params.rho:.3g}"
    rows = (
        (
            "A/p (eq 11, a coefficient per ln v at the slower velocity) vs the direct jump / ln(v2/v1)",
            mapping["A"],
            m["a"],
        ),
        ("B/p (eq 12, at the slower velocity) vs a - Δmu_ss / ln(v2/v1) over the whole step", mapping["B"], m["b"]),
        ("L (eq 13, strain) vs strain for the excess over mu_ss to fall to 1/e", mapping["L"], m["L"]),
    )
    return [
        Claim(
            figure,
            src,
            f"{what} ({s.v_before:g}→{s.v_after:g} µm/s)",
            f"eqs (11)-(13), {rho}: {eq:.3g}",
            f"measured {_g(val)} (ratio {_g(val / eq if eq else math.nan)})",
            UNTESTED,
            False,
        )
        for what, eq, val in rows
    ]


def _g(x):
    return "–" if x is None or not math.isfinite(x) else f"{x:.3g}"


#: smallest healing Δmu we call a peak: about the friction noise of a biaxial record (1e-4,
#: cf. reports/p655_rsf_fits.md noise 2-4e-4)
HEALING_RESOLUTION = 1e-4


def slide_hold_claims(figure, run, heal):
    """Fig 3 claims: no stick-slip; a peak on re-sliding after each hold (healing) that
    grows with the hold time (typical of sheared granular layers). Information rows: the
    healing per decade of hold time, the relaxation in the holds and the sign of the hold's
    volume change (dilatant here, compacting in the lab)."""
    src = f"{run.preset}, {run.normal_stress:g} MPa"
    h = heal.healing.to_numpy()
    per_hold = lambda col, nd=3: ", ".join(f"{a:g} s: {b:.{nd}g}" for a, b in zip(heal.hold, heal[col]))
    dil = heal.hold_dilation.to_numpy()
    claims = [
        _no_stick_slip(figure, src, run),
        Claim(
            figure,
            src,
            "peak friction on re-sliding after a hold",
            f"Δmu > {HEALING_RESOLUTION:g} (lab friction resolution) after every hold",
            per_hold("healing"),
            verdict(bool(np.all(h > HEALING_RESOLUTION))),
        ),
        Claim(
            figure,
            src,
            "healing grows with hold time",
            "Δmu increasing in hold time",
            "differences: " + ", ".join(f"{d:.3g}" for d in np.diff(h)),
            verdict(bool(np.all(np.diff(h) > 0))),
        ),
        Claim(
            figure,
            src,
            "healing per decade of hold time (information)",
            "lab glass beads: 30-50x larger (docs/reproduction.md)",
            f"{_g(healing_rate(heal))} per decade",
            UNTESTED,
            False,
        ),
        Claim(
            figure,
            src,
            "relaxation in the hold (information)",
            "friction before minus its minimum in the hold",
            per_hold("relaxation", 2),
            UNTESTED,
            False,
        ),
        Claim(
            figure,
            src,
            "volume change in the hold (information: labs see compaction)",
            "layer thickness change < 0 (compaction)",
            per_hold("hold_dilation", 2)
            + " µm ("
            + ("dilatant" if np.all(dil > 0) else "compacting" if np.all(dil < 0) else "mixed")
            + ")",
            verdict(bool(np.all(dil < 0))),
            False,
        ),
    ]
    return with_box_rates(figure, run.preset, claims)
