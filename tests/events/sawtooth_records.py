"""Synthetic sawtooth records with known slip events, for the loading-step tests.

A spring loaded at k v [MPa/s] (v the load-point velocity [µm/s], k = 0.01 MPa/µm) from
1.5 MPa up to 2.0 MPa, then a linear drop of 0.5 MPa over ``drop_s`` s, repeated; 100 Hz,
200 s, noise 0.002 MPa. The load-point velocity is 5 µm/s, then ``v2`` from t = 100 s; the
normal stress is ``sn1`` MPa, then ``sn2`` from ``t_sn`` s (the shear stress scaled with it,
friction continuous, plus a friction dip of ``dip`` over 0.1 s at the step: its direct
effect). The true onsets are those the generator returns (the one drop cut short by the
end of the record excluded).
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd

DT, SPAN, K = 0.01, 200.0, 0.01


@dataclass(frozen=True)
class Sawtooth:
    """A record (lab column names and units) and its true onsets [s] of complete drops."""

    table: pd.DataFrame
    onsets: np.ndarray


def sawtooth(drop_s=3.0, v2=10.0, sn1=8.0, sn2=8.0, t_sn=100.0, dip=0.0, noise=0.002, seed=2):
    """The :class:`Sawtooth` record (see the module docstring)."""
    t = np.arange(0, SPAN, DT)
    v = np.where(t < 100.0, 5.0, v2)
    lp = np.cumsum(v) * DT
    tau, s, slipping, onsets = np.zeros_like(t), 1.5, 0.0, []
    for i in range(t.size):
        if slipping > 0:
            s -= 0.5 / drop_s * DT
            slipping -= DT
        else:
            s += K * v[i] * DT
            if s >= 2.0:
                slipping = drop_s
                onsets.append(t[i])
        tau[i] = s
    onsets = np.array([x for x in onsets if x + drop_s < SPAN - 0.5])
    sn = np.where(t < t_sn, sn1, sn2)
    mu = tau / sn1 - dip * ((t >= t_sn) & (t < t_sn + 0.1))
    tau = mu * sn + np.random.default_rng(seed).normal(0, noise, t.size)
    table = pd.DataFrame({"time": t, "shear_stress": tau, "normal_stress": sn, "lp_disp": lp})
    return Sawtooth(table, onsets)


def matched(found, truth, tol=0.2):
    """How many true onsets [s] have a found onset within ``tol`` s."""
    found = np.asarray(found, dtype=float)
    return sum(bool(found.size and np.min(np.abs(found - x)) <= tol) for x in truth)
