"""How a catalogue scores against a synthetic record's truth (``synthetic.score``)."""

import math

import numpy as np


def score(catalogue, truth, rate_hz):
    """How well a catalogue (columns t_onset [s], stress_drop [MPa]) finds the truth events.

    A detected event matches the nearest unmatched truth event whose onset is within
    max(half the truth event's duration, 3 sample intervals, 6 ms). Returns a dict:
    precision, recall (matched / detected, matched / truth), onset_error_max [s] (largest
    |onset - true onset| of the matched events), drop_error_max (largest |drop / true
    drop - 1|), recurrence_error (|mean recurrence / true mean recurrence - 1| over all
    events; NaN with fewer than two of either), n_detected, n_truth, n_matched.
    """
    on = np.asarray(catalogue["t_onset"], dtype=float)
    drop = np.asarray(catalogue["stress_drop"], dtype=float)
    t_on = truth["t_onset"].to_numpy(float)
    t_drop = truth["stress_drop"].to_numpy(float)
    window = np.maximum(0.5 * truth["duration"].to_numpy(float), max(3.0 / rate_hz, 6e-3))
    pairs = sorted(
        (abs(on[i] - t_on[j]), i, j)
        for i in range(on.size)
        for j in range(t_on.size)
        if abs(on[i] - t_on[j]) <= window[j]
    )
    used_i, used_j, matched = set(), set(), []
    for _, i, j in pairs:
        if i not in used_i and j not in used_j:
            used_i.add(i), used_j.add(j), matched.append((i, j))
    onset_err = [abs(on[i] - t_on[j]) for i, j in matched]
    drop_err = [abs(drop[i] / t_drop[j] - 1) for i, j in matched]
    rec = np.diff(np.sort(on)).mean() if on.size > 1 else math.nan
    t_rec = np.diff(np.sort(t_on)).mean() if t_on.size > 1 else math.nan
    return {
        "precision": len(matched) / on.size if on.size else 1.0,
        "recall": len(matched) / t_on.size if t_on.size else 1.0,
        "onset_error_max": max(onset_err) if onset_err else math.nan,
        "drop_error_max": max(drop_err) if drop_err else math.nan,
        "recurrence_error": abs(rec / t_rec - 1) if t_rec == t_rec and rec == rec else math.nan,
        "n_detected": int(on.size),
        "n_truth": int(t_on.size),
        "n_matched": len(matched),
    }
