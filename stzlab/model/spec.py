"""What the solver needs to know about a model: the ``ModelSpec`` record.

Each model module (``stz``, ``rsf``) builds one ``SPEC``; ``stzlab.integrate`` looks it up
from the type of the parameter object, so the solver stays model-agnostic.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ModelSpec:
    """Kernels and bookkeeping of one model, all the solver knows about it.

    Both backends (the compiled radau5 and scipy's) integrate any model through these
    fields; the compiled dispatch switches on ``model_id``. Kernels work in SI on the
    float64 parameter vector ``th`` that ``pack`` builds for one loading segment.

    Attributes
    ----------
    name : str
        Short name ("stz", "rsf").
    model_id : int
        The model's id in the compiled dispatch (``integrate/radau/dispatch.py``).
    state_names : tuple of str
        Names of the state variables, in the order of ``y``.
    pack : callable
        ``pack(params, normal_stress, velocity) -> th``: normal stress [Pa] and load-point
        velocity [m/s] of one segment.
    rhs, jac : callable
        ``rhs(t, y, th, out)`` writes dy/dt, ``jac(t, y, th, out)`` its analytic Jacobian
        (numba ``register_jitable`` kernels).
    event : callable
        ``event(t, y, th)``: rate minus the imposed rate; its zeros are the crossings that
        delimit slip events.
    guard : callable
        ``guard(t, y, th)``: 0 while the state is physical, > 0 stops the run
        (``Status.GUARD``, with ``guard_message``).
    rate : callable
        ``rate(y, th)``: the slip-rate indicator (STZ: plastic strain rate [1/s]; RSF: slip
        rate [m/s]); ``event = rate - imposed``.
    imposed : callable
        ``imposed(th)``: the rate the loading imposes on the segment (same unit as ``rate``).
    initial_state : callable
        ``initial_state(params, loading) -> y0``.
    transfer : callable
        ``transfer(y, p_old, p_new) -> y``: the state carried across a normal-stress step
        [Pa].
    atol_scale : numpy.ndarray
        Absolute tolerance of each state divided by rtol.
    table : callable
        ``table(simulation) -> {canonical column: array}`` in lab units (the solver builds
        the DataFrame: ``model/`` does not import pandas).
    guard_message : str
        What a guard stop means, for the user.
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
        """Number of state variables."""
        return len(self.state_names)
