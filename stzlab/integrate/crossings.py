"""Slip events of a simulation from the rate crossings the integrator located.

The solver records every time the model's plastic rate crosses the imposed rate (up at an
onset, down at an end), the peak rate between crossings and the states there;
:func:`pair_crossings` pairs them into the events table of ``Simulation.events``
(docs/model.md §8). :func:`stzlab.events.native.native_catalogue` turns that table into the
catalogue schema; the integrator never imports ``events``.
"""

import numpy as np
import pandas as pd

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
