"""stzlab: a workbench for laboratory earthquakes.

Simulate the Shear-Transformation-Zone (STZ) friction model of Lieou et al. (2017, JGR)
and rate-and-state friction under any loading history, read biaxial lab logs, detect slip
events, fit models and rebuild the paper's figures. SI units inside; lab units (MPa, µm,
µm/s, s) at the edges, the Python API included::

    import stzlab
    run = stzlab.simulate(stzlab.load_params("table1-r0x10"),
                          stzlab.constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0), dt=0.01)
    events = stzlab.detect(run.table())  # µm/s and MPa in, MPa and µm out

The public API is re-exported here and imported lazily (``import stzlab`` stays cheap):
``simulate``, ``Simulation``, ``STZParams``, ``RSFParams``, ``load_params``, ``Loading``,
``constant_rate``, ``velocity_steps``, ``slide_hold_slide``, ``normal_stress_steps``,
``from_table``, ``read``, ``write``, ``detect``, ``DetectorSettings``, ``summarize``,
``fit_rsf``, ``fit_stz``, ``StzlabError``. The loading constructors take µm/s, MPa and s,
keyword-only; ``Loading`` and ``Simulation`` answer in lab units (their SI arrays are named
``..._si``).
"""

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "simulate": "integrate",
    "Simulation": "integrate",
    "STZParams": "model.params",
    "load_params": "model.presets",
    "RSFParams": "model.rsf",
    "Loading": "loading",
    "constant_rate": "loading",
    "velocity_steps": "loading",
    "slide_hold_slide": "loading",
    "normal_stress_steps": "loading",
    "from_table": "loading",
    "read": "data",
    "write": "data",
    "detect": "events",
    "DetectorSettings": "events",
    "summarize": "events",
    "fit_rsf": "fitting.rsf",
    "fit_stz": "fitting.stz",
    "StzlabError": "errors",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'stzlab' has no attribute {name!r}")
