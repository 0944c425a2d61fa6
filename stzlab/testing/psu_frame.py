"""A synthetic record as a Penn State lab writes it with pandas (``synthetic.Record.to_csv``)."""

import math

import numpy as np
import pandas as pd


def to_psu_frame(record, extra=True):
    """The record as a lab's pandas DataFrame: Penn State column names (LPDisp [µm],
    ShearStress, NormStress [MPa], LayerThick [µm], Time [s]) and, with ``extra``,
    acoustic-emission-like variance columns and TimeToStartFailure / TimeToEndFailure [s]."""
    tab, shape = record.table, record.shape
    sn = tab["normal_stress"].to_numpy()
    if shape.junk_normal:
        rng = np.random.default_rng(shape.seed + 1)
        sn = 10 ** rng.uniform(-6, math.log10(3e-3), sn.size)
    frame = pd.DataFrame(
        {
            "LPDisp": tab["lp_disp"],
            "ShearStress": tab["shear_stress"],
            "NormStress": sn,
            "LayerThick": tab["layer_thickness"],
            "Time": tab["time"],
        }
    )
    if extra:
        t = tab["time"].to_numpy()
        rng = np.random.default_rng(shape.seed + 2)
        onset, end = record.truth["t_onset"].to_numpy(), record.truth["t_end"].to_numpy()
        near = np.zeros(t.size)
        for a, b in zip(onset, end):
            near += np.exp(-np.maximum(np.abs(t - 0.5 * (a + b)) - 0.5 * (b - a), 0) / 0.2)
        for i in (1, 2):
            frame[f"AE{i}_var"] = rng.lognormal(0.0, 0.3, t.size) * (1 + 50 * near)
        frame["TimeToStartFailure"] = _time_to_next(t, onset)
        frame["TimeToEndFailure"] = _time_to_next(t, end)
    return frame


def _time_to_next(t, marks):
    """Time [s] to the next mark; after the last mark, time to the record's end."""
    k = np.searchsorted(marks, t, side="left")
    nxt = np.concatenate((marks, [t[-1]]))[k]
    return nxt - t
