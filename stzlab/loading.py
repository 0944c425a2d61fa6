"""Loading histories: piecewise-constant load-point velocity and normal stress.

The constructors take lab units, like the CLI and the tables: durations [s], load-point
velocities [µm/s], normal stresses [MPa], keyword-only so that a velocity cannot be passed
as a stress. They convert with the named converters of :mod:`stzlab.units`; the
:class:`Loading` they return stores SI (:class:`Segment`: s, m/s, Pa, under ``_si`` names),
which is what the solver reads, and answers in lab units (``velocity_at`` [µm/s],
``normal_stress_at`` [MPa], ``lp_disp_at`` [µm]; the SI values as ``velocity_at_si``, ...). Within a segment velocity and stress are constant; the solver restarts at
every boundary. Load-point displacement is an exact piecewise-linear function of time.
Constructors cover the lab protocols: constant rate, velocity steps, slide-hold-slide,
normal-stress steps, and any table of segments.
"""

import math
from dataclasses import dataclass

import numpy as np

from .errors import LoadingError
from .units import (
    LAB_LIMITS,
    implausible,
    m_per_s_to_um_per_s,
    m_to_um,
    mpa_to_pa,
    pa_to_mpa,
    um_per_s_to_m_per_s,
)

#: what an implausible value most likely means, added to the message
_LAB_UNITS = "the constructors take lab units, µm/s and MPa, not SI m/s and Pa"


@dataclass(frozen=True)
class Segment:
    """One piece of a loading history, stored in SI (built by the constructors below from
    lab units); ``velocity`` [µm/s] and ``normal_stress`` [MPa] give it in lab units.

    duration: length of the segment [s], > 0.
    velocity_si: load-point velocity [m/s], >= 0 (0 = hold).
    normal_stress_si: normal stress on the layer [Pa], > 0.
    """

    duration: float
    velocity_si: float
    normal_stress_si: float

    @property
    def velocity(self):
        """Load-point velocity [µm/s]."""
        return m_per_s_to_um_per_s(self.velocity_si)

    @property
    def normal_stress(self):
        """Normal stress [MPa]."""
        return pa_to_mpa(self.normal_stress_si)


@dataclass(frozen=True)
class Loading:
    """A loading history: segments applied one after another from t = 0.

    Parameters
    ----------
    segments : tuple of Segment
        The segments (SI inside; build them with the lab-unit constructors such as
        ``constant_rate`` or ``lab_segment``). At least one; each checked (finite, duration
        > 0, velocity >= 0, normal stress > 0, within what a lab applies).
    """

    segments: tuple

    def __post_init__(self):
        segs = tuple(self.segments)
        object.__setattr__(self, "segments", segs)
        if not segs:
            raise LoadingError("a loading history needs at least one segment")
        problems = []
        for i, s in enumerate(segs):
            for name in ("duration", "velocity_si", "normal_stress_si"):
                v = getattr(s, name)
                if not isinstance(v, (int, float)) or not math.isfinite(v):
                    shown = f"{float(v):g}" if isinstance(v, (int, float)) else repr(v)  # no np.float64(...)
                    problems.append(f"segment {i}: {name}={shown} must be a finite number")
            if problems:
                continue
            if not s.duration > 0:
                problems.append(f"segment {i}: duration={s.duration} s must be > 0")
            if not s.velocity_si >= 0:
                problems.append(f"segment {i}: velocity={s.velocity:g} µm/s must be >= 0")
            if not s.normal_stress_si > 0:
                problems.append(f"segment {i}: normal stress={s.normal_stress:g} MPa must be > 0")
            problems += _implausible_segment(i, s)
        if problems:
            hint = f"; {_LAB_UNITS}" if any("plausible" in p for p in problems) else ""
            raise LoadingError("invalid loading: " + "; ".join(problems) + hint)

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
        """Load-point velocity [µm/s] at times ``t`` [s]."""
        return m_per_s_to_um_per_s(self.velocity_at_si(t))

    def normal_stress_at(self, t):
        """Normal stress [MPa] at times ``t`` [s]."""
        return pa_to_mpa(self.normal_stress_at_si(t))

    def lp_disp_at(self, t):
        """Load-point displacement [µm] at times ``t`` [s], exact (piecewise linear)."""
        return m_to_um(self.lp_disp_at_si(t))

    def velocity_at_si(self, t):
        """Load-point velocity [m/s] at times ``t`` [s] (what the solver uses)."""
        v = np.array([s.velocity_si for s in self.segments])
        return v[self.segment_index(t)]

    def normal_stress_at_si(self, t):
        """Normal stress [Pa] at times ``t`` [s] (what the solver uses)."""
        p = np.array([s.normal_stress_si for s in self.segments])
        return p[self.segment_index(t)]

    def lp_disp_at_si(self, t):
        """Load-point displacement [m] at times ``t`` [s], exact (piecewise linear)."""
        t = np.asarray(t, dtype=float)
        b = self.boundaries
        v = np.array([s.velocity_si for s in self.segments])
        start_disp = np.concatenate([[0.0], np.cumsum(v * np.diff(b))])
        i = self.segment_index(t)
        return start_disp[i] + v[i] * (t - b[i])


def _implausible_segment(i, s):
    """Problems of segment ``i`` outside the lab limits (units.LAB_LIMITS): a normal stress
    outside 0.01-2000 MPa or a velocity above 1e7 µm/s. Slow velocities are checked by the
    protocol constructors only (a measured hold may creep at any small rate)."""
    out = []
    v, p = s.velocity, s.normal_stress
    if v > LAB_LIMITS["velocity"][1]:
        out.append(f"segment {i}: velocity {implausible('velocity', v)}")
    if s.normal_stress_si > 0 and implausible("normal_stress", p):
        out.append(f"segment {i}: normal stress {implausible('normal_stress', p)}")
    return out


def _sliding(loading):
    """``loading``, after checking that every sliding segment of a protocol is not slower
    than a lab can drive (units.LAB_LIMITS: 1e-4 µm/s), which is what a velocity given in m/s
    looks like."""
    for i, s in enumerate(loading.segments):
        v = s.velocity
        if s.velocity_si > 0 and implausible("velocity", v):
            raise LoadingError(f"invalid loading: segment {i}: velocity {implausible('velocity', v)}; {_LAB_UNITS}")
    return loading


def _number(name, value):
    try:
        return float(value)
    except (TypeError, ValueError):
        raise LoadingError(f"{name}={value!r} is not a number") from None


def lab_segment(duration, velocity, normal_stress):
    """A :class:`Segment` from lab units: duration [s], load-point velocity [µm/s], normal
    stress [MPa]."""
    return Segment(
        _number("duration", duration),
        um_per_s_to_m_per_s(_number("velocity", velocity)),
        mpa_to_pa(_number("normal_stress", normal_stress)),
    )


def _same_length(**seqs):
    if len({len(v) for v in seqs.values()}) != 1:
        raise LoadingError(" and ".join(f"{len(v)} {k}" for k, v in seqs.items()) + ": lengths must match")


def constant_rate(*, velocity, normal_stress, duration):
    """Slide at one load-point velocity under one normal stress.

    Parameters
    ----------
    velocity : float
        Load-point velocity [µm/s].
    normal_stress : float
        Normal stress [MPa].
    duration : float
        Duration [s].

    Returns
    -------
    Loading
        The history, in lab units (its SI values under ``_si`` names).

    Raises
    ------
    LoadingError
        A value that is not a finite number, a duration not > 0, a negative velocity, a
        normal stress not > 0, a value outside what a lab can apply (``units.LAB_LIMITS``:
        SI given where lab units are expected), or sequences of different lengths.

    Examples
    --------
    >>> constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0).duration
    100.0
    """
    return _sliding(Loading((lab_segment(duration, velocity, normal_stress),)))


def velocity_steps(*, velocities, durations, normal_stress):
    """Velocity steps: each load-point velocity held for its duration, one normal stress.

    Parameters
    ----------
    velocities : sequence of float
        Load-point velocities [µm/s], one per segment.
    durations : sequence of float
        How long each is held [s] (as many as ``velocities``).
    normal_stress : float
        Normal stress [MPa].

    Returns
    -------
    Loading
        The history, in lab units (its SI values under ``_si`` names).

    Raises
    ------
    LoadingError
        A value that is not a finite number, a duration not > 0, a negative velocity, a
        normal stress not > 0, a value outside what a lab can apply (``units.LAB_LIMITS``:
        SI given where lab units are expected), or sequences of different lengths.
    """
    _same_length(velocities=velocities, durations=durations)
    return _sliding(Loading(tuple(lab_segment(d, v, normal_stress) for v, d in zip(velocities, durations))))


def slide_hold_slide(*, velocity, slide, holds, normal_stress):
    """Slide-hold-slide: slide, then for each hold stop the load point and slide again.

    Parameters
    ----------
    velocity : float
        Load-point velocity of the slides [µm/s].
    slide : float
        Duration of each slide [s].
    holds : sequence of float
        Duration of each hold (velocity 0) [s].
    normal_stress : float
        Normal stress [MPa].

    Returns
    -------
    Loading
        The history, in lab units (its SI values under ``_si`` names).

    Raises
    ------
    LoadingError
        A value that is not a finite number, a duration not > 0, a negative velocity, a
        normal stress not > 0, a value outside what a lab can apply (``units.LAB_LIMITS``:
        SI given where lab units are expected), or sequences of different lengths.
    """
    segs = [lab_segment(slide, velocity, normal_stress)]
    for hold in holds:
        segs += [lab_segment(hold, 0.0, normal_stress), lab_segment(slide, velocity, normal_stress)]
    return _sliding(Loading(tuple(segs)))


def normal_stress_steps(*, normal_stresses, durations, velocity):
    """Normal-stress steps: each normal stress held for its duration, one velocity.

    Parameters
    ----------
    normal_stresses : sequence of float
        Normal stresses [MPa], one per segment.
    durations : sequence of float
        How long each is held [s] (as many as ``normal_stresses``).
    velocity : float
        Load-point velocity [µm/s].

    Returns
    -------
    Loading
        The history, in lab units (its SI values under ``_si`` names).

    Raises
    ------
    LoadingError
        A value that is not a finite number, a duration not > 0, a negative velocity, a
        normal stress not > 0, a value outside what a lab can apply (``units.LAB_LIMITS``:
        SI given where lab units are expected), or sequences of different lengths.
    """
    _same_length(normal_stresses=normal_stresses, durations=durations)
    return _sliding(Loading(tuple(lab_segment(d, velocity, p) for p, d in zip(normal_stresses, durations))))


def from_table(*, durations, velocities, normal_stresses):
    """Any piecewise-constant history, one segment per row of three equal-length sequences.

    Parameters
    ----------
    durations : sequence of float
        Segment durations [s].
    velocities : sequence of float
        Load-point velocity of each segment [µm/s].
    normal_stresses : sequence of float
        Normal stress of each segment [MPa].

    Returns
    -------
    Loading
        The history, in lab units (its SI values under ``_si`` names).

    Raises
    ------
    LoadingError
        A value that is not a finite number, a duration not > 0, a negative velocity, a
        normal stress not > 0, a value outside what a lab can apply (``units.LAB_LIMITS``:
        SI given where lab units are expected), or sequences of different lengths.
    """
    _same_length(durations=durations, velocities=velocities, normal_stresses=normal_stresses)
    return Loading(tuple(lab_segment(d, v, p) for d, v, p in zip(durations, velocities, normal_stresses)))
