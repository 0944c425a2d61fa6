"""Model-native slip events in the catalogue schema.

A simulation knows its events exactly: the solver locates the times where the plastic rate
crosses the imposed rate (onset up, end down) and the states there (``Simulation.events``;
for the STZ model friction is extremal at both crossings, so they are the peak and the
trough). :func:`native_catalogue` puts them into the same schema as the lab detector's
catalogue, so that every statistic in :mod:`stzlab.events.stats` serves both. Thickness and
slip are exact functions of the states (eq (18): h = h0 + h1 chi), never re-measured from a
sampled table; the lab detector run on the simulated table agrees with them to the table's
resolution (tests/test_events.py).

:func:`pair_crossings` turns the crossings the integrator records (plain arrays) into the
events table (``Simulation.events`` calls it). :func:`native_catalogue` takes the
``Simulation`` by duck typing (``events``, ``params``, ``loading``): this module does not
import the integrator.
"""

import math

import numpy as np
import pandas as pd

from .. import units
from .catalogue import make_catalogue

NATIVE_SOURCE = "model-native events (solver crossings)"
#: a crossing pair counts as a slip event when the peak rate exceeds this multiple of the
#: imposed rate (model.md §8); smaller excursions are creep oscillations
SLIP_FACTOR = 2.0
#: ... and friction (the first state of every model) drops by at least this much between
#: onset and end: integration noise makes tiny rate spikes near the yield surface (Δmu ~ 1e-5
#: at loose tolerances) that are not stress drops (model.md §8)
MIN_MU_DROP = 1e-4


def pair_crossings(crossings, peaks, states, state_names, factor=SLIP_FACTOR, min_drop=MIN_MU_DROP, boundaries=()):
    """Slip events from the rate crossings a simulation recorded.

    crossings: rows (time [s], +1 up / -1 down) of the model's rate through the imposed rate;
    peaks: the peak rate over the imposed rate before each crossing (used at down-crossings);
    states: the state at each crossing (columns ``state_names``, the first is friction mu).
    An up-crossing and the next down-crossing form an event when the peak ratio reaches
    ``factor`` and friction drops by at least ``min_drop`` (model.md §8); a pair that spans a
    loading-segment boundary (``boundaries`` [s]) is not an event: the imposed rate jumped
    there (a velocity step), the slip rate did not. Returns one row per event: t_onset,
    t_end, duration [s], peak_rate_ratio and every state at onset and end.
    """
    boundaries = np.asarray(boundaries, dtype=float)
    rows = []
    onset = None
    for k, ((t, direction), peak) in enumerate(zip(crossings, peaks)):
        if direction > 0:
            onset = k
        elif onset is not None:
            spans = np.any((boundaries > crossings[onset][0]) & (boundaries <= t))
            if peak >= factor and states[onset][0] - states[k][0] >= min_drop and not spans:
                row = [crossings[onset][0], t, t - crossings[onset][0], peak]
                rows.append(row + [v for j in range(len(state_names)) for v in (states[onset][j], states[k][j])])
            onset = None
    cols = ["t_onset", "t_end", "duration", "peak_rate_ratio"]
    cols += [f"{n}_{w}" for n in state_names for w in ("onset", "end")]
    return pd.DataFrame(rows, columns=cols)


def native_catalogue(sim):
    """Catalogue (lab units) of the model-native events of a simulation ``sim``.

    stress values = friction at the crossings x the normal stress at the onset [MPa];
    thickness_drop and dilation_before = h1 x the chi differences [µm] (STZ only);
    slip = plastic slip between the crossings [µm] (STZ: s_pl state); peak_slip_rate =
    peak rate ratio x the load-point velocity at the onset [µm/s]; loading_slope is not
    measured natively (NaN).
    """
    ev = sim.events
    onset = ev["t_onset"].to_numpy(float)
    p_mpa = units.pa_to_mpa(np.array([sim.loading.normal_stress_at(t) for t in onset], dtype=float))
    v_um = units.m_per_s_to_um_per_s(np.array([sim.loading.velocity_at(t) for t in onset], dtype=float))
    mu_on, mu_end = ev["mu_onset"].to_numpy(float), ev["mu_end"].to_numpy(float)
    cols = {"t_end": ev["t_end"].to_numpy(float),
            "shear_stress_peak": mu_on * p_mpa, "shear_stress_trough": mu_end * p_mpa,
            "mu_peak": mu_on, "mu_drop": mu_on - mu_end,
            "peak_slip_rate": ev["peak_rate_ratio"].to_numpy(float) * v_um}
    h1 = getattr(sim.params, "h1", None)
    if "chi_onset" in ev and h1 is not None:
        h1_um = units.m_to_um(h1)
        chi_on, chi_end = ev["chi_onset"].to_numpy(float), ev["chi_end"].to_numpy(float)
        cols["thickness_drop"] = h1_um * (chi_on - chi_end)
        cols["dilation_before"] = h1_um * (chi_on - np.concatenate(([np.nan], chi_end[:-1])))
    if "s_pl_onset" in ev:
        cols["slip"] = units.m_to_um(ev["s_pl_end"].to_numpy(float) - ev["s_pl_onset"].to_numpy(float))
    cat = make_catalogue(onset, **cols)
    duration = float(sim.t[-1] - sim.t[0]) if len(sim.t) else math.nan
    cat.attrs.update({"source": NATIVE_SOURCE, "record_duration": duration,
                      "normal_stress": float(np.median(p_mpa)) if p_mpa.size
                      else units.pa_to_mpa(float(sim.loading.segments[0].normal_stress))})
    return cat
