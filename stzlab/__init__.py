"""stzlab: a workbench for laboratory earthquakes.

Simulate the Shear-Transformation-Zone (STZ) friction model of Lieou et al. (2017, JGR)
and rate-and-state friction under any loading history, read biaxial lab logs, detect slip
events, fit models and rebuild the paper's figures. SI units inside; lab units (MPa, µm,
µm/s) at the edges.

The public API is re-exported here and imported lazily (``import stzlab`` stays cheap):
``simulate``, ``Simulation``, ``STZParams``, ``RSFParams``, ``load_params``, ``Loading``,
``Segment``, ``constant_rate``, ``velocity_steps``, ``slide_hold_slide``, ``read``,
``write``, ``detect``, ``summarize``, ``fit_rsf``, ``fit_stz``, ``StzlabError``.
"""

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "simulate": "solve", "Simulation": "solve",
    "STZParams": "model.params", "load_params": "model.params",
    "RSFParams": "model.rsf",
    "Loading": "loading", "Segment": "loading", "constant_rate": "loading", "velocity_steps": "loading",
    "slide_hold_slide": "loading",
    "read": "data", "write": "data",
    "detect": "events", "summarize": "events",
    "fit_rsf": "fitting.rsf", "fit_stz": "fitting.stz",
    "StzlabError": "errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'stzlab' has no attribute {name!r}")
