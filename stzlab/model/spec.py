"""What the solver needs to know about a model: the ``ModelSpec`` record.

Each model module (``stz``, ``rsf``) builds one ``SPEC``; ``stzlab.integrate`` looks it up
from the type of the parameter object, so the solver stays model-agnostic.
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class ModelSpec:
    """Kernels and bookkeeping of one model.

    name: short name ("stz", "rsf"); model_id: integer used by the compiled dispatcher;
    state_names: names of the states; pack(params, normal_stress [Pa], velocity [m/s]) -> th;
    rhs(t, y, th, out), jac(t, y, th, out), event(t, y, th), guard(t, y, th): kernels
    (register_jitable); rate(y, th): the slip-rate indicator whose crossing of imposed(th)
    defines events (event = rate - imposed); initial_state(params, loading) -> y0;
    transfer(y, p_old, p_new) -> y after a normal-stress step; atol_scale: absolute tolerance
    per state divided by rtol; table(simulation) -> {canonical column: array} in lab units
    (the solver makes the DataFrame: model/ does not import pandas).
    """

    name: str
    model_id: int
    state_names: tuple
    pack: Callable
    rhs: Callable
    jac: Callable
    event: Callable
    guard: Callable
    rate: Callable
    imposed: Callable
    initial_state: Callable
    transfer: Callable
    atol_scale: np.ndarray
    table: Callable
    guard_message: str = "the state left the physical range"

    @property
    def n_state(self):
        return len(self.state_names)
