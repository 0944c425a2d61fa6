"""The paper's loading protocols (Lieou et al. 2017, Section 4 and Figures 2-8) and runs.

A scene runs the STZ model under the loading of one figure at a preset; this module holds
the protocols, the quick/full settings of each scene and :class:`Run`, one simulation with
its table, catalogue and summary. Lab units at this edge: normal stress [MPa], velocity
[µm/s], time [s]; the model runs in SI (``stzlab.units`` converts).
"""

import pathlib
from dataclasses import dataclass, field, replace

import pandas as pd

from ..data import read, reduce
from ..errors import ParameterError
from ..integrate import simulate
from ..loading import constant_rate, slide_hold_slide, velocity_steps
from ..model import steady, stz
from ..model.presets import load_params, presets
from . import ingredients
from .measures import catalogue

#: the paper's loading (Section 4): v = 5 µm/s, h = 500 µm, gdot = 1e-2 /s
VELOCITY = 5.0  # µm/s


CALIBRATED = "paper-calibrated"


FALLBACK = "table1-r0x10"


AS_PRINTED = "table1"


#: quick-mode (CI) and full settings per scene; a notebook parameter left at None takes these
SETTINGS = {
    "stick_slip": {
        False: {"pressures": [2.0, 4.0, 6.0, 8.0], "duration": 200.0, "dt": 0.01},
        True: {"pressures": [2.0, 4.0, 8.0], "duration": 100.0, "dt": 0.02},
    },
    "compactivity": {
        False: {"pressures": [4.0, 6.0, 8.0], "duration": 200.0, "dt": 0.01},
        True: {"pressures": [4.0, 8.0], "duration": 100.0, "dt": 0.02},
    },
    "recurrence": {
        False: {"pressures": [4.0, 5.0, 6.0, 7.0, 8.0], "duration": 200.0, "dt": 0.01},
        True: {"pressures": [4.0, 8.0], "duration": 100.0, "dt": 0.02},
    },
    "single": {
        False: {"pressures": [8.0], "duration": 200.0, "dt": 0.005},
        True: {"pressures": [8.0], "duration": 100.0, "dt": 0.01},
    },
    "velocity_step": {
        False: {"pressures": [8.0], "velocities": [5.0, 50.0, 5.0], "durations": [200.0, 60.0, 200.0], "dt": 0.02},
        True: {"pressures": [8.0], "velocities": [5.0, 50.0, 5.0], "durations": [200.0, 30.0, 100.0], "dt": 0.05},
    },
    "slide_hold_slide": {
        False: {"pressures": [8.0], "holds": [3.0, 10.0, 30.0, 100.0], "slide": 150.0, "dt": 0.02},
        True: {"pressures": [8.0], "holds": [3.0, 30.0], "slide": 120.0, "dt": 0.05},
    },
}


def settings(scene, quick=False, **given):
    """Scene settings: the ``given`` values that are not None, the rest from SETTINGS."""
    if scene not in SETTINGS:
        raise ParameterError(f"unknown scene {scene!r}; use one of {', '.join(SETTINGS)}")
    out = dict(SETTINGS[scene][bool(quick)])
    out.update({k: v for k, v in given.items() if v is not None})
    out["quick"] = bool(quick)
    return out


def default_preset():
    """The calibrated preset when it is shipped, else ``table1-r0x10``."""
    return CALIBRATED if CALIBRATED in presets() else FALLBACK


def resolve_preset(preset):
    """``preset`` itself, or :func:`default_preset` for None."""
    return default_preset() if preset is None else preset


# --- runs ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Run:
    """One simulation of a scene: preset, normal stress [MPa], the Simulation, its canonical
    table, event catalogue and summary (see :func:`catalogue`)."""

    preset: str
    normal_stress: float
    sim: object
    table: pd.DataFrame
    catalogue: pd.DataFrame
    summary: dict
    overrides: dict = field(default_factory=dict)
    ingredients: object = None  # the IngredientChoice the run was made with (stzlab.paper.ingredients)

    @property
    def params(self):
        return self.sim.params

    @property
    def imposed_rate(self):
        """Imposed shear rate of the first segment, v/h [1/s]."""
        return self.sim.loading.segments[0].velocity_si / self.sim.params.h


def simulate_run(preset, loading, dt, overrides=None):
    """Run ``preset`` (+ overrides) under ``loading`` with uniform output every ``dt`` [s];
    a failed integration raises SolverError with the solver's reason."""
    params = load_params(preset, overrides or {})
    sim = simulate(params, loading, dt=dt).raise_for_status()
    table = sim.table()
    cat, summary = catalogue(sim, table)
    p = loading.segments[0].normal_stress
    return Run(preset, float(p), sim, table, cat, summary, dict(overrides or {}))


def with_ingredients(figure, preset, overrides=None):
    """``overrides`` on top of all of ``figure``'s MINIMAL ingredients switched off, unchecked
    (figs 2-3 have none); figure None = the full model."""
    if figure is None:
        return overrides
    return {**ingredients.scene_overrides(figure, preset), **(overrides or {})}


def choose_ingredients(figure, preset, pressures, duration, velocity=VELOCITY, dt=0.01, overrides=None):
    """The IngredientChoice of ``figure``'s constant-rate runs of ``preset`` at ``pressures``
    [MPa] over ``duration`` [s] (:func:`stzlab.paper.ingredients.choose`: a short paired run,
    reduced against full model, per pressure); ``overrides`` apply to both models."""
    preset = resolve_preset(preset)

    def runner(ov, p, span):
        load = constant_rate(velocity=velocity, normal_stress=p, duration=float(span))
        return simulate_run(preset, load, dt, {**(ov or {}), **(overrides or {})})

    return ingredients.choose(figure, preset, runner, [float(p) for p in pressures], float(duration), base=overrides)


def stick_slip(preset, pressures, duration, velocity=VELOCITY, dt=0.01, overrides=None, figure=None):
    """Constant-rate runs at each normal stress [MPa] for ``duration`` [s] at ``velocity``
    [µm/s] from the paper's initial state: {p: Run} (Figs 4-8). ``figure`` ("fig4", ...)
    runs the reduced ingredient set :func:`choose_ingredients` finds within 1 % of the full
    model for this preset, else the full model; each Run carries the choice (``ingredients``)."""
    preset = resolve_preset(preset)
    choice = None
    if figure is not None:
        choice = choose_ingredients(figure, preset, pressures, duration, velocity, dt, overrides)
    ov = {**(choice.overrides if choice else {}), **(overrides or {})}
    out = {}
    for p in pressures:
        p = float(p)
        run = choice.runs.get(p) if choice else None
        if run is None:
            load = constant_rate(velocity=velocity, normal_stress=p, duration=float(duration))
            run = simulate_run(preset, load, dt, ov)
        out[p] = replace(run, ingredients=choice)
    return out


# --- Figures 2 and 3: rate-and-state-like transients -----------------------------------------
def velocity_step(preset, normal_stress, velocities, durations, dt=0.02, overrides=None, figure=None):
    """Velocity-step run (Fig 2): load-point velocities [µm/s] held for durations [s] at
    normal stress [MPa]; ``figure`` as in :func:`stick_slip`."""
    preset = resolve_preset(preset)
    load = velocity_steps(velocities=list(velocities), durations=list(durations), normal_stress=normal_stress)
    return simulate_run(preset, load, dt, with_ingredients(figure, preset, overrides))


def slide_hold(preset, normal_stress, holds, slide, velocity=VELOCITY, dt=0.02, overrides=None, figure=None):
    """Slide-hold-slide run (Fig 3): slide [s] at ``velocity`` [µm/s], then each hold [s]
    followed by a slide, at normal stress [MPa]; ``figure`` as in :func:`stick_slip`."""
    preset = resolve_preset(preset)
    load = slide_hold_slide(velocity=velocity, slide=float(slide), holds=list(holds), normal_stress=normal_stress)
    return simulate_run(preset, load, dt, with_ingredients(figure, preset, overrides))


# --- Figures 5 and 8: experiments -----------------------------------------------------------
def read_experiment(path, recipe=None):
    """An experiment record as a tidy table (``stzlab.data.read``, then ``stzlab.data.reduce`` with
    ``recipe`` if given). Raises DataError-family errors from the readers."""
    table = read(path)
    if recipe is not None:
        table = reduce.apply(table, reduce.load_recipe(recipe))
    return table


def as_paths(value):
    """A list of paths from None, one path or a list of paths (notebook parameters)."""
    if value is None:
        return []
    return [value] if isinstance(value, (str, bytes)) or hasattr(value, "__fspath__") else list(value)


# --- real data: p655 ------------------------------------------------------------------------
def repository_path(*parts):
    """A path inside the source repository: next to the package (a clone or an editable
    install), else under the current directory (a regular install run from the clone)."""
    here = pathlib.Path(__file__).resolve().parents[2].joinpath(*parts)
    return here if here.exists() else pathlib.Path.cwd().joinpath(*parts)


def steady_start(params, normal_stress, velocity):
    """``params`` with the initial state at the steady state for normal stress [Pa] and
    load-point velocity [m/s] (largest-chi root), or unchanged when there is none."""
    state = steady.sliding_state(stz.pack(params, normal_stress, velocity))
    if state is None:
        return params
    return params.replace(mu_init=state[0], chi_init=state[1])
