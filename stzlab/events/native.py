"""Model-native slip events in the catalogue schema.

A simulation knows its events exactly: the solver locates the times where the plastic rate
crosses the imposed rate (onset up, end down) and the states there (``Simulation.events``;
for the STZ model friction is extremal at both crossings, so they are the peak and the
trough). :func:`native_catalogue` puts them into the same schema as the lab detector's
catalogue, so that every statistic in :mod:`stzlab.events.stats` serves both, and computes
every value with the lab catalogue's own definitions (:mod:`stzlab.events.definitions`)
from the model's table columns at the crossings, exact, never re-measured from a sampled
table. The lab detector run on the simulated table agrees with them to the table's
resolution (tests/events/test_definitions.py says how closely, value by value).

:func:`native_catalogue` takes the ``Simulation`` by duck typing (``events``, ``loading``,
``t``): this module does not import the integrator, and the integrator does not
import it (``Simulation.events`` pairs its own crossings: :mod:`stzlab.integrate.crossings`).
"""

import math

import numpy as np

from . import definitions as D
from .catalogue import make_catalogue, with_catalogue_meta

NATIVE_SOURCE = "model-native events (solver crossings)"


def native_catalogue(sim):
    """Catalogue (lab units) of the model-native events of a simulation ``sim``.

    Every value is the one definition of :mod:`stzlab.events.definitions` applied to the
    model's table columns at the two crossings (``sim.events``: ``<column>_onset``,
    ``<column>_end``), where the lab catalogue applies it to window means of the sampled
    table: shear_stress_peak/trough [MPa] and mu_peak, mu_drop at onset and end (for STZ,
    friction is extremal at both crossings); thickness_drop, dilation_before [µm] from
    layer_thickness (STZ: eq (18)); slip [µm] from slip; peak_slip_rate = peak rate ratio x
    the load-point velocity at the onset [µm/s]; loading_slope is not measured natively (NaN).
    """
    ev = sim.events
    onset = ev["t_onset"].to_numpy(float)

    def at(column):
        return ev[f"{column}_onset"].to_numpy(float), ev[f"{column}_end"].to_numpy(float)

    v_um = np.array([sim.loading.velocity_at(t) for t in onset], dtype=float)
    tau_on, tau_end = at("shear_stress")
    mu_on, mu_end = (D.friction_at(tau, mu, tau) for tau, mu in zip((tau_on, tau_end), at("mu")))
    cols = {
        "t_end": ev["t_end"].to_numpy(float),
        "mu_peak": mu_on,
        "mu_drop": D.friction_drop(mu_on, mu_end),
        "peak_slip_rate": ev["peak_rate_ratio"].to_numpy(float) * v_um,
        "gap_in_drop": np.zeros(onset.size),  # the crossings are the solver's, exact: no gap
    }
    cols["shear_stress_peak"], cols["shear_stress_trough"] = tau_on, tau_end
    if "layer_thickness_onset" in ev:
        h_on, h_end = at("layer_thickness")
        cols["thickness_drop"] = D.thickness_drop(h_on, h_end)
        cols["dilation_before"] = D.dilation_before(h_on, h_end)
    if "slip_onset" in ev:
        cols["slip"] = D.slip(*at("slip"))
    cat = make_catalogue(onset, **cols)
    p_mpa = ev["normal_stress_onset"].to_numpy(float)
    duration = float(sim.t[-1] - sim.t[0]) if len(sim.t) else math.nan
    p_median = float(np.median(p_mpa)) if p_mpa.size else float(sim.loading.segments[0].normal_stress)
    return with_catalogue_meta(cat, source=NATIVE_SOURCE, record_duration=duration, normal_stress=p_median)
