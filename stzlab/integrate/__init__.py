"""Integration of the friction models: ``simulate(params, loading)`` -> immutable ``Simulation``.

``simulation`` (simulate, Simulation, the model registry ``MODELS``), ``backends`` (the
registry of segment integrators, ``METHODS``), ``contract`` (``SegmentResult``, what a
backend returns), ``scipy_backend`` (solve_ivp's Radau, BDF, LSODA) and ``radau/`` (the
compiled Radau IIA, numba).
"""

from .backends import DEFAULT_METHOD, METHODS
from .simulation import DEFAULT_RTOL, LOOSEST_TRUSTED_RTOL, MODELS, Simulation, model_spec, simulate

__all__ = [
    "DEFAULT_METHOD",
    "DEFAULT_RTOL",
    "LOOSEST_TRUSTED_RTOL",
    "METHODS",
    "MODELS",
    "Simulation",
    "model_spec",
    "simulate",
]
