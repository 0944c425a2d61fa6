"""Loading histories: piecewise-constant load-point velocity and normal stress.

A :class:`Loading` is a sequence of :class:`Segment` (duration [s], load-point velocity
[m/s], normal stress [Pa]). Within a segment both are constant; the solver restarts at
every boundary. Load-point displacement is an exact piecewise-linear function of time.
Constructors cover the lab protocols: constant rate, velocity steps, slide-hold-slide,
normal-stress steps, and any table of segments.
"""

import math
from dataclasses import dataclass

import numpy as np

from . import units
from .errors import LoadingError


@dataclass(frozen=True)
class Segment:
    """One piece of a loading history, SI units.

    duration: length of the segment [s], > 0.
    velocity: load-point velocity [m/s], >= 0 (0 = hold).
    normal_stress: normal stress on the layer [Pa], > 0.
    """

    duration: float
    velocity: float
    normal_stress: float


@dataclass(frozen=True)
class Loading:
    """A loading history: segments applied one after another from t = 0."""

    segments: tuple

    def __post_init__(self):
        segs = tuple(self.segments)
        object.__setattr__(self, "segments", segs)
        if not segs:
            raise LoadingError("a loading history needs at least one segment")
        problems = []
        for i, s in enumerate(segs):
            for name in ("duration", "velocity", "normal_stress"):
                v = getattr(s, name)
                if not isinstance(v, (int, float)) or not math.isfinite(v):
                    shown = f"{float(v):g}" if isinstance(v, (int, float)) else repr(v)  # no np.float64(...)
                    problems.append(f"segment {i}: {name}={shown} must be a finite number")
            if problems:
                continue
            if not s.duration > 0:
                problems.append(f"segment {i}: duration={s.duration:g} s must be > 0")
            if not s.velocity >= 0:
                problems.append(f"segment {i}: velocity={units.m_per_s_to_um_per_s(s.velocity):g} µm/s must be >= 0")
            if not s.normal_stress > 0:
                problems.append(f"segment {i}: normal stress={units.pa_to_mpa(s.normal_stress):g} MPa must be > 0")
        if problems:
            raise LoadingError("invalid loading: " + "; ".join(problems))

    @property
    def boundaries(self):
        """Segment start times and the final time [s], length n_segments + 1."""
        return np.concatenate([[0.0], np.cumsum([s.duration for s in self.segments])])

    @property
    def duration(self):
        """Total duration [s]."""
        return float(self.boundaries[-1])

    def segment_index(self, t):
        """Index of the segment containing each time in ``t`` (right-continuous)."""
        b = self.boundaries
        return np.clip(np.searchsorted(b, t, side="right") - 1, 0, len(self.segments) - 1)

    def velocity_at(self, t):
        """Load-point velocity [m/s] at times ``t`` [s]."""
        v = np.array([s.velocity for s in self.segments])
        return v[self.segment_index(t)]

    def normal_stress_at(self, t):
        """Normal stress [Pa] at times ``t`` [s]."""
        p = np.array([s.normal_stress for s in self.segments])
        return p[self.segment_index(t)]

    def lp_disp_at(self, t):
        """Load-point displacement [m] at times ``t`` [s], exact (piecewise linear)."""
        t = np.asarray(t, dtype=float)
        b = self.boundaries
        v = np.array([s.velocity for s in self.segments])
        start_disp = np.concatenate([[0.0], np.cumsum(v * np.diff(b))])
        i = self.segment_index(t)
        return start_disp[i] + v[i] * (t - b[i])


def constant_rate(velocity, normal_stress, duration):
    """Constant load-point velocity [m/s] at constant normal stress [Pa] for ``duration`` [s]."""
    return Loading((Segment(duration, velocity, normal_stress),))


def velocity_steps(velocities, durations, normal_stress):
    """A sequence of load-point velocities [m/s], each held for its duration [s]."""
    if len(velocities) != len(durations):
        raise LoadingError(f"{len(velocities)} velocities but {len(durations)} durations")
    return Loading(tuple(Segment(d, v, normal_stress) for v, d in zip(velocities, durations)))


def slide_hold_slide(velocity, slide, holds, normal_stress):
    """Slide for ``slide`` [s], then for each hold time [s]: hold (v = 0) and slide again."""
    segs = [Segment(slide, velocity, normal_stress)]
    for hold in holds:
        segs += [Segment(hold, 0.0, normal_stress), Segment(slide, velocity, normal_stress)]
    return Loading(tuple(segs))


def normal_stress_steps(normal_stresses, durations, velocity):
    """A sequence of normal stresses [Pa] at constant load-point velocity [m/s]."""
    if len(normal_stresses) != len(durations):
        raise LoadingError(f"{len(normal_stresses)} normal stresses but {len(durations)} durations")
    return Loading(tuple(Segment(d, velocity, p) for p, d in zip(normal_stresses, durations)))


def from_table(durations, velocities, normal_stresses):
    """Any piecewise history: equal-length sequences of durations [s], velocities [m/s], stresses [Pa]."""
    n = {len(durations), len(velocities), len(normal_stresses)}
    if len(n) != 1:
        raise LoadingError("durations, velocities and normal stresses must have the same length")
    return Loading(tuple(Segment(float(d), float(v), float(p)) for d, v, p in zip(durations, velocities, normal_stresses)))
