"""Model-native slip events in the catalogue schema.

A simulation knows its events exactly: the solver locates the times where the plastic rate
crosses the imposed rate (onset up, end down) and the states there (``Simulation.events``;
for the STZ model friction is extremal at both crossings, so they are the peak and the
trough). :func:`native_catalogue` puts them into the same schema as the lab detector's
catalogue, so that every statistic in :mod:`stzlab.events.stats` serves both. Thickness and
slip are exact functions of the states (eq (18): h = h0 + h1 chi), never re-measured from a
sampled table; the lab detector run on the simulated table agrees with them to the table's
resolution (tests/test_events.py).

:func:`native_catalogue` takes the ``Simulation`` by duck typing (``events``, ``params``,
``loading``, ``t``): this module does not import the integrator, and the integrator does not
import it (``Simulation.events`` pairs its own crossings: :mod:`stzlab.integrate.crossings`).
"""

import math

import numpy as np

from .. import units
from .catalogue import make_catalogue

NATIVE_SOURCE = "model-native events (solver crossings)"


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
