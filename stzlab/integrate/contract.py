"""What every integrator backend returns for one loading segment: :class:`SegmentResult`."""

from typing import NamedTuple

import numpy as np


class SegmentResult(NamedTuple):
    """One segment [t0, t1] integrated by a backend (see :mod:`stzlab.integrate.backends`).

    t [s], y: output times and states (rows of ``spec.state_names``); y_last: the state where
    the integration stopped (t1 on success, else the last acceptable one); crossings: rows
    (time [s], +1 up / -1 down) of the model's rate through the imposed rate; crossing_states:
    the state at each crossing; peaks: the peak rate (model's rate unit, STZ: 1/s) over the
    accepted steps before each down-crossing, NaN for up-crossings; status: 0 success, -1
    failure, -3 unphysical state (guard); message: why, for the user; stats: nsteps, nfev,
    njev, nlu (and nreject where the backend counts it).
    """

    t: np.ndarray
    y: np.ndarray
    y_last: np.ndarray
    crossings: np.ndarray
    crossing_states: np.ndarray
    peaks: np.ndarray
    status: int
    message: str
    stats: dict

    @classmethod
    def failure(cls, y0, message):
        """A segment that produced nothing: no output, stopped at y0 with status -1."""
        y0 = np.asarray(y0, dtype=float)
        n = y0.shape[0]
        return cls(np.zeros(0), np.zeros((0, n)), y0, np.zeros((0, 2)), np.zeros((0, n)), np.zeros(0), -1,
                   message, {})
