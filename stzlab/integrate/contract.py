"""What every integrator backend returns for one loading segment: :class:`SegmentResult`,
and why it stopped: :class:`Status`, one enumeration for both backends."""

from enum import IntEnum
from typing import NamedTuple

import numpy as np


class Status(IntEnum):
    """Why an integration stopped, shared by the compiled (radau5) and the scipy backends.

    The values are radau5's own codes (``integrate/radau/constants.py`` takes them from
    here); ``Simulation.raise_for_status`` picks its advice by member, never by message.
    """

    SUCCESS = 0  #: reached t_end
    EVENT_LIMIT = 1  #: stopped at the max_events-th event (a successful, terminal stop)
    MAX_STEPS = -1  #: the step (radau5) or right-hand-side (scipy) budget ran out before t_end
    STEP_TOO_SMALL = -2  #: step size fell below 10 ulp of t (error test keeps failing)
    GUARD = -3  #: the model's guard flagged the state as unphysical
    NEWTON_FAIL = -4  #: Newton kept failing (divergence, singular matrix) down to the minimal step
    NONFINITE = -5  #: rhs, Jacobian or event function gave NaN/inf
    INVALID_INPUT = -6  #: inconsistent arguments (sizes, tolerances, t_out order/range, ...)
    STEP_FAILED = -7  #: scipy's solve_ivp reported a failed step (its status -1) or raised


class SegmentResult(NamedTuple):
    """One segment [t0, t1] integrated by a backend (see :mod:`stzlab.integrate.backends`).

    t [s], y: output times and states (rows of ``spec.state_names``); y_last: the state where
    the integration stopped (t1 on success, else the last acceptable one); crossings: rows
    (time [s], +1 up / -1 down) of the model's rate through the imposed rate; crossing_states:
    the state at each crossing; peaks: the peak rate (model's rate unit, STZ: 1/s) over the
    accepted steps before each down-crossing, NaN for up-crossings; status: a :class:`Status`
    (SUCCESS, or why it stopped); message: why, for the user; stats: nsteps, nfev, njev, nlu
    (and nreject where the backend counts it).
    """

    t: np.ndarray
    y: np.ndarray
    y_last: np.ndarray
    crossings: np.ndarray
    crossing_states: np.ndarray
    peaks: np.ndarray
    status: Status
    message: str
    stats: dict

    @classmethod
    def failure(cls, y0, message):
        """A segment that produced nothing: no output, stopped at y0 (``Status.STEP_FAILED``)."""
        y0 = np.asarray(y0, dtype=float)
        n = y0.shape[0]
        return cls(
            np.zeros(0),
            np.zeros((0, n)),
            y0,
            np.zeros((0, 2)),
            np.zeros((0, n)),
            np.zeros(0),
            Status.STEP_FAILED,
            message,
            {},
        )
