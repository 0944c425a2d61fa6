"""Measurements on the paper's runs and on experiments: catalogues, late-event statistics,
loading slopes, plastic rates, velocity-step and healing measures, time alignment.

Every number a claim table shows is computed here (or in ``stzlab.events.stats``) from the
run; nothing is typed into a notebook. Lab units: MPa, µm, µm/s, s.
"""

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .. import events, units
from ..errors import ParameterError
from ..events import definitions, segments
from ..events.catalogue import catalogue_meta
from ..fitting import stz_waveform
from ..model import mapping, steady, stz


def catalogue(sim, table=None):
    """Event catalogue and summary of a simulation: its model-native events in the catalogue
    schema (``events.native_catalogue``; exact onsets, extrema and eq (18) thickness drops,
    the same catalogue calibration, sweeps and STZ fits use) and ``events.summarize``.
    ``table`` is not needed (kept so that callers with a table read alike)."""
    cat = events.native_catalogue(sim)
    return cat, dict(events.summarize(cat))


def late_stats(run):
    """:func:`stzlab.events.late_statistics` of the run's catalogue plus Δchi = thickness
    drop / h1 (eq (18))."""
    out = events.late_statistics(run.catalogue)
    out["chi_drop"] = definitions.chi_drop(out["thickness_drop"], run.params.h1)
    return out


def loading_slopes(run):
    """(initial, stick) loading slopes [MPa/s] of a run (:func:`stzlab.events.loading_slopes`)."""
    return events.loading_slopes(run.table.time, run.table.shear_stress, run.catalogue)


def prefailure_softening(run, tail=0.1):
    """Softening before failure (Fig 5 text): median over the stick phases after the first
    event of the shear-stress slope over the last ``tail`` of the phase (just before the
    onset) divided by the slope over its central half. 1 = linear loading to failure;
    below 1 = the layer softens before it fails."""
    t = run.table.time.to_numpy()
    s = run.table.shear_stress.to_numpy()
    cat = run.catalogue
    ratios = []
    for k in range(len(cat) - 1):
        a, b = float(cat.t_end.iloc[k]), float(cat.t_onset.iloc[k + 1])
        lo, hi = definitions.stick_window(a, b)
        mid = (t > lo) & (t < hi)
        end = (t > b - tail * (b - a)) & (t < b)
        if mid.sum() >= 3 and end.sum() >= 3:
            ratios.append(np.polyfit(t[end], s[end], 1)[0] / np.polyfit(t[mid], s[mid], 1)[0])
    return float(np.median(ratios)) if ratios else math.nan


def stick_curvature(run):
    """The stick's curvature of one run: its stress rate early in the stick over the rate late
    in it (:func:`stzlab.fitting.stz_waveform.stick_curvature`, the STZ fit's definition: the
    late cycles stacked on one recurrence from their onsets, rates over 15-35 % and 55-80 % of
    it). 1 = a straight ramp to failure; above 1 = the layer softens before it fails (the
    record's is about 2). NaN with fewer than 3 whole late cycles."""
    t = run.table.time.to_numpy(float)
    s = run.table.shear_stress.to_numpy(float)
    rec = events.late(run.catalogue).recurrence.to_numpy(float)
    rec = rec[np.isfinite(rec) & (rec > 0)]
    if not rec.size or t.size < 2:
        return math.nan
    tau = stz_waveform.cycle_grid(float(np.median(rec)), float(np.median(np.diff(t))))
    starts = stz_waveform.onsets(run.catalogue, skip=1), stz_waveform.onsets(run.catalogue)
    st = stz_waveform.stack(t, s, starts[0], tau) or stz_waveform.stack(t, s, starts[1], tau)
    c = stz_waveform.stick_curvature(st)
    return math.nan if c is None else float(c["ratio"])


@dataclass(frozen=True)
class StickShape:
    """What a figure of s/p against time at several normal stresses shows (Fig 4), per normal
    stress [MPa]: the stick's curvature (:func:`stick_curvature`, -), the mean s/p at the
    trough after a slip (dynamic friction, -) and the mean s/p drop per slip (-), over the
    late events. NaN where a run has no late events."""

    curvature: dict
    trough: dict
    drop: dict

    @property
    def softening(self):
        """The smallest curvature over the pressures (NaN if any is NaN)."""
        return _over(self.curvature, min)

    @property
    def trough_spread(self):
        """max - min of the trough s/p over the pressures (-)."""
        return _over(self.trough, lambda v: max(v) - min(v))

    @property
    def drop_spread(self):
        """(max - min) / mean of the s/p drop over the pressures (-)."""
        return _over(self.drop, lambda v: (max(v) - min(v)) / (sum(v) / len(v)))

    def quantities(self):
        """{softening, trough_spread, drop_spread}: the prediction log's names (base_rates.EXTRA)."""
        return {"softening": self.softening, "trough_spread": self.trough_spread, "drop_spread": self.drop_spread}


def _over(values, f):
    v = [float(x) for x in values.values()]
    return float(f(v)) if v and all(math.isfinite(x) for x in v) else math.nan


def stick_shape(runs):
    """The :class:`StickShape` of {p [MPa]: Run} (Fig 4's predictions and their base rates)."""
    stats = {p: events.late_statistics(r.catalogue) for p, r in runs.items()}
    return StickShape(
        {p: stick_curvature(r) for p, r in runs.items()},
        {p: s["mu_trough"] for p, s in stats.items()},
        {p: s["mu_drop"] for p, s in stats.items()},
    )


def plastic_rate_stats(run):
    """Plastic rate in the stick phases relative to the imposed rate: median log10 ratio,
    fraction of stick time with ratio >= 0.1, minimum ratio, and the peak ratio in slip."""
    m = events.stick_mask(run.table.time, run.catalogue)
    ratio = run.table.gdot_pl.to_numpy() / run.imposed_rate
    if not m.any():
        return {
            "median_decades": math.nan,
            "fraction_above_tenth": math.nan,
            "min_ratio": math.nan,
            "peak_ratio": float(ratio.max()),
        }
    return {
        "median_decades": float(np.median(np.log10(ratio[m]))),
        "fraction_above_tenth": float(np.mean(ratio[m] >= 0.1)),
        "min_ratio": float(ratio[m].min()),
        "peak_ratio": float(ratio.max()),
    }


def shear_strain(run):
    """Accumulated shear strain gdot t = load-point displacement / h [-] (Figs 2-3 x axis)."""
    return units.um_to_m(run.table.lp_disp.to_numpy()) / run.params.h


def rsf_mapping(run, velocity):
    """STZ -> RSF A, A-B, B [-, divided by p] and L [-, strain] at the run's pressure and
    ``velocity`` [µm/s] from ``stzlab.model.mapping`` (eqs 11-13)."""
    m = mapping.stz_to_rsf(run.params, units.mpa_to_pa(run.normal_stress), units.um_per_s_to_m_per_s(velocity))
    p = units.mpa_to_pa(run.normal_stress)
    return {
        "A": m.A / p,
        "A_minus_B": m.A_minus_B / p,
        "B": (m.A - m.A_minus_B) / p,
        "L": m.L,
        "mu_ss": m.mu_ss,
        "chi_ss": m.chi_ss,
    }


def steady_friction(run, velocity):
    """Steady-state friction mu_ss at the run's pressure and ``velocity`` [µm/s] (the
    largest-chi root of model.steady.steady_states), NaN if none."""
    th = stz.pack(run.params, units.mpa_to_pa(run.normal_stress), units.um_per_s_to_m_per_s(velocity))
    state = steady.sliding_state(th)
    return state[0] if state else math.nan


def velocity_step_measures(run, velocities, durations):
    """Per step k >= 1: its time [s], friction just before, the extreme just after (direct
    effect) and at the end of the step (evolution), and the algebraic steady states at both
    velocities."""
    t = run.table.time.to_numpy()
    mu = run.table.mu.to_numpy()
    bounds = np.concatenate([[0.0], np.cumsum(durations)])
    rows = []
    for k in range(1, len(velocities)):
        before = mu[t <= bounds[k]][-1]
        seg = (t > bounds[k]) & (t <= bounds[k + 1])
        up = velocities[k] > velocities[k - 1]
        extreme = mu[seg].max() if up else mu[seg].min()
        rows.append(
            {
                "step": k,
                "t_step": bounds[k],
                "v_before": velocities[k - 1],
                "v_after": velocities[k],
                "mu_before": before,
                "mu_direct": extreme,
                "mu_end": mu[seg][-1],
                "mu_ss_before": steady_friction(run, velocities[k - 1]),
                "mu_ss_after": steady_friction(run, velocities[k]),
            }
        )
    return pd.DataFrame(rows)


def step_transient(run, step):
    """Rate-and-state reading of one velocity step (a row of :func:`velocity_step_measures`):
    a = direct effect / ln(v_after/v_before), a - b = steady-state change / ln(v ratio),
    b = a - (a - b), and L [strain] = the shear strain after the peak over which the excess
    friction above the new steady state falls to 1/e of its peak value (the evolution
    distance of eq (13), as strain: L/h). NaN where the transient does not decay."""
    t = run.table.time.to_numpy()
    mu = run.table.mu.to_numpy()
    strain = shear_strain(run)
    lnv = math.log(step.v_after / step.v_before)
    a = (step.mu_direct - step.mu_before) / lnv
    a_b = (step.mu_ss_after - step.mu_ss_before) / lnv
    seg = np.flatnonzero(t > step.t_step)
    k = seg[np.argmax(mu[seg]) if step.v_after > step.v_before else np.argmin(mu[seg])]
    excess = (mu - step.mu_ss_after) * math.copysign(1.0, step.v_after - step.v_before)
    after = np.flatnonzero((np.arange(len(t)) > k) & (excess < excess[k] / math.e))
    L = float(strain[after[0]] - strain[k]) if after.size and excess[k] > 0 else math.nan
    return {"a": a, "a_minus_b": a_b, "b": a - a_b, "L": L}


def healing(run, holds, slide):
    """Per hold: start time [s] and shear strain of the hold, friction before it, the peak
    on re-sliding and Δmu = peak - before (frictional healing), the relaxation (friction
    before minus its minimum in the hold) and the layer thickness change over the hold [µm]
    (eq (18); > 0 dilatant, < 0 compacting)."""
    t = run.table.time.to_numpy()
    mu = run.table.mu.to_numpy()
    th = run.table.layer_thickness.to_numpy()
    rows, start = [], slide
    for hold in holds:
        before = mu[t <= start][-1]
        in_hold = (t > start) & (t <= start + hold)
        reslide = (t > start + hold) & (t <= start + hold + slide)
        peak = mu[reslide].max()
        strain = units.um_to_m(run.table.lp_disp.to_numpy()[t <= start][-1]) / run.params.h
        rows.append(
            {
                "hold": hold,
                "t_hold": start,
                "strain_at_hold": strain,
                "mu_before": before,
                "mu_peak": peak,
                "healing": peak - before,
                "relaxation": before - mu[in_hold].min(),
                "hold_dilation": th[in_hold][-1] - th[t <= start][-1],
            }
        )
        start += hold + slide
    return pd.DataFrame(rows)


def healing_rate(heal):
    """Healing per decade of hold time: least-squares slope of Δmu against log10(hold)."""
    if len(heal) < 2:
        return math.nan
    return float(np.polyfit(np.log10(heal.hold.to_numpy(float)), heal.healing.to_numpy(float), 1)[0])


def experiment_catalogue(table):
    """Catalogue and summary of an experiment table with the lab detector."""
    cat = events.detect(table)
    return cat, dict(events.summarize(cat))


def align_time(model_cat, exp_cat, k_model=1, k_exp=1):
    """Time shift [s] to add to the experiment so that its event ``k_exp`` starts with the
    model's event ``k_model`` (the paper shifts the data horizontally, Fig 5 caption)."""
    if len(model_cat) <= k_model or len(exp_cat) <= k_exp:
        k_model, k_exp = 0, 0
    if not len(model_cat) or not len(exp_cat):
        return 0.0
    return float(model_cat.t_onset.iloc[k_model] - exp_cat.t_onset.iloc[k_exp])


def recurrence_points(runs):
    """Per run: normal stress [MPa], every recurrence interval after the first event [s] and
    their mean (Fig 8's open and filled squares)."""
    rows = []
    for p, r in runs.items():
        rec = events.late(r.catalogue).recurrence.to_numpy(dtype=float)
        rec = rec[np.isfinite(rec)]
        rows.append({"normal_stress": p, "intervals": rec, "mean": float(rec.mean()) if rec.size else math.nan})
    return pd.DataFrame(rows)


def experiment_recurrence(table, cat):
    """Fig 8 circles of one experiment: normal stress [MPa] (rounded to 0.1 MPa; needs a
    ``normal_stress`` column) and recurrence [s] per event.

    A record with normal-stress steps is split into its plateaus
    (:func:`stzlab.events.segments.by_plateau`): a step is not an event, the transient after
    a step is left out, and each recurrence is measured within its plateau. A record without
    steps gives its late events, with the normal stress at each onset."""
    if "normal_stress" not in table:
        raise ParameterError("the experiment table has no normal_stress column (needed for Fig 8)")
    t, sn = table.time.to_numpy(float), table.normal_stress.to_numpy(float)
    plats, transients, at_steps = segments.by_plateau(cat, t, sn)
    if not catalogue_meta(plats).steps:
        lc = events.late(cat)
        p = np.interp(lc.t_onset, t, sn)
        return pd.DataFrame({"normal_stress": np.round(p, 1), "recurrence": lc.recurrence.to_numpy(dtype=float)})
    left_out = set(transients.index) | set(at_steps.index)
    rows = []
    for level, a, b in zip(plats["normal_stress"], plats.t_start, plats.t_end):
        onsets = [on for i, on in zip(cat.index, cat.t_onset) if a <= on <= b and i not in left_out]
        rows += [{"normal_stress": round(float(level), 1), "recurrence": r} for r in np.diff(onsets)]
    return pd.DataFrame(rows, columns=["normal_stress", "recurrence"])
