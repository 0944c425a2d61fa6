"""Parameter sweeps and stability maps.

A sweep runs the STZ model at constant load-point velocity over a grid of normal stress,
velocity and/or any parameter, on all cores (or a Dask cluster), and classifies each point:
``not-yielded`` (no slip event, and the plastic rate at the end below 1 % of the imposed rate:
the layer never yielded, friction is still rising elastically), ``steady`` (no slip event after
the first), ``periodic`` (>= 3 late events whose recurrence and stress drop vary by < 5 %,
coefficients of variation with ddof = 1), ``irregular`` (>= 3 late events, larger variation),
``few-events`` (1-2 late events: the run is too short to tell), or ``failed``.
"""

import itertools
import time
from dataclasses import dataclass

import pandas as pd

from .. import units
from ..errors import ParameterError
from ..events import late_statistics, native_catalogue
from ..integrate import simulate
from ..loading import constant_rate
from ..model.mapping import linear_stability
from ..model.params import names
from ..model.presets import load_params
from ..parallel import parallel_map
from .progress import progress as progress_bar

#: axes that are loading quantities, with their lab units
LOADING_AXES = {"normal_stress": "MPa", "velocity": "µm/s"}
PERIODIC_CV = 0.05


@dataclass(frozen=True)
class SweepPoint:
    """One grid point: preset/overrides, normal stress [MPa], velocity [µm/s], duration [s]."""

    preset: str
    overrides: tuple
    normal_stress: float
    velocity: float
    duration: float
    method: str = None
    rtol: float = 1e-8


def grid(axes, preset=None, overrides=None, duration=200.0, normal_stress=8.0, velocity=5.0, method=None, rtol=1e-8):
    """SweepPoints for the Cartesian product of ``axes`` ({name: values}); names are
    normal_stress [MPa], velocity [µm/s] or a parameter symbol (SI, as in Table 1)."""
    known = set(names()) | set(LOADING_AXES)
    bad = sorted(set(axes) - known)
    if bad:
        raise ParameterError(f"unknown sweep axis {', '.join(bad)}; use normal_stress, velocity or a parameter symbol")
    if not axes or any(len(v) == 0 for v in axes.values()):
        raise ParameterError("a sweep needs at least one axis with at least one value")
    base = dict(overrides or {})
    load_params(preset, base)  # validate once, early
    points = []
    keys = list(axes)
    for combo in itertools.product(*(axes[k] for k in keys)):
        values = dict(zip(keys, combo))
        over = dict(base)
        over.update({k: v for k, v in values.items() if k not in LOADING_AXES})
        load_params(preset, over)  # each point must be physical
        at = {"normal_stress": normal_stress, "velocity": velocity, **values}  # loading axes over the defaults
        points.append(
            SweepPoint(
                preset,
                tuple(sorted(over.items())),
                float(at["normal_stress"]),
                float(at["velocity"]),
                float(duration),
                method,
                rtol,
            )
        )
    return points


#: plastic rate over imposed rate below which a run without any event has not yielded: the
#: layer still loads elastically (before yield the STZ plastic rate is 0 or nearly so)
NOT_YIELDED_RATIO = 0.01


def classify(catalogue, rate_ratio_end=1.0):
    """Regime and statistics from a run's event catalogue and its plastic rate over the imposed
    rate at the end; the late events and their statistics come from
    :func:`stzlab.events.late_statistics` (module docstring)."""
    st = late_statistics(catalogue)
    out = {
        k: st[k] for k in ("n_events", "n_late", "recurrence", "recurrence_cv", "mu_drop", "mu_drop_cv", "stress_drop")
    }
    if st["n_events"] == 0 and rate_ratio_end < NOT_YIELDED_RATIO:
        out["regime"] = "not-yielded"
    elif st["n_late"] == 0:
        out["regime"] = "steady"
    elif st["n_late"] < 3:
        out["regime"] = "few-events"
    elif st["recurrence_cv"] < PERIODIC_CV and st["mu_drop_cv"] < PERIODIC_CV:
        out["regime"] = "periodic"
    else:
        out["regime"] = "irregular"
    return out


def run_point(point):
    """Simulate one SweepPoint and classify it; returns a flat dict (one table row)."""
    start = time.perf_counter()
    params = load_params(point.preset, dict(point.overrides))
    load = constant_rate(velocity=point.velocity, normal_stress=point.normal_stress, duration=point.duration)
    res = simulate(params, load, method=point.method, rtol=point.rtol, t_eval=[point.duration])
    row = dict(point.overrides)
    row.update(normal_stress=point.normal_stress, velocity=point.velocity, duration=point.duration)
    if not res.ok:
        row.update(regime="failed", message=res.message)
    else:
        ratio = (
            float(res.rate[-1]) / (units.um_per_s_to_m_per_s(point.velocity) / params.h) if point.velocity > 0 else 1.0
        )
        row.update(classify(native_catalogue(res), ratio))
        row["rate_ratio_end"] = ratio
        row["mu_end"] = float(res.y[-1, 0])
    row["k_over_kc"], row["linear_prediction"] = linear_stability(
        params, units.mpa_to_pa(point.normal_stress), units.um_per_s_to_m_per_s(point.velocity)
    )
    row.update(nsteps=res.stats["nsteps"], wall_time=time.perf_counter() - start)
    return row


def run(points, jobs=None, scheduler=None, progress=True):
    """Run all points (in parallel) and return the results table, rows in grid order.

    jobs: worker processes (default: all cores); scheduler: address of a dask.distributed
    scheduler (or a distributed.Client) to run on a cluster instead. progress: a bar on
    stderr when it is a terminal (False: never).
    """
    with progress_bar(len(points), "sweep", unit="point", enabled=None if progress else False) as bar:
        return pd.DataFrame(_run_all(points, jobs, scheduler, bar))


def _run_all(points, jobs, scheduler, bar):
    """Rows of every point in grid order, advancing ``bar`` as each point finishes."""
    results = [None] * len(points)
    for i, row in parallel_map(run_point, points, jobs, scheduler):
        results[i] = row
        bar.update()
    return results
