"""The one definition of every per-event value, for the lab and the model catalogue alike.

An event has a *before* side (its onset) and an *after* side (its end). The lab catalogue
(:func:`stzlab.events.values.assemble`) measures each canonical column there as a one-sided
mean over the detector's window ``smooth`` of the sampled record; the model catalogue
(:func:`stzlab.events.native.native_catalogue`) takes the model's own table columns at the
solver's rate crossings, exactly. Both then call the functions below, so a definition is
changed in one place for both (docs/architecture.md §One definition per event value).
Inputs and outputs are arrays or Series, one entry per event (or scalars), in lab units:
stress [MPa], thickness and slip [µm], friction [-].
"""

import numpy as np

from .. import units

#: fractions of each stick phase (previous event's end, or the record's start, to the next
#: onset) over which its loading slope is fitted: the central half
STICK_WINDOW = (0.25, 0.75)


def stress_drop(peak, trough):
    """Shear-stress drop [MPa]: the level at the peak (onset) less the level at the trough (end)."""
    return peak - trough


def friction_at(level, mu_side, tau_side):
    """Friction [-] at the shear-stress ``level`` [MPa] of one side of an event (the peak at
    the onset, the trough at the end): the level times that side's friction per stress
    (``mu_side`` / ``tau_side``, measured together: one-sided means of the lab record, the
    model's values at a crossing). So mu_peak, mu_drop and the stress levels say one thing:
    on a constant normal stress sigma, friction_at(peak) - friction_at(trough) is exactly
    stress_drop / sigma. NaN where the side's stress is 0 or not a number."""
    level, mu_side, tau_side = (np.asarray(a, dtype=float) for a in (level, mu_side, tau_side))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(tau_side != 0, level * (mu_side / tau_side), np.nan)


def friction_drop(mu_before, mu_after):
    """Friction drop [-]: friction at the onset less friction at the end."""
    return mu_before - mu_after


def mu_trough(mu_peak, mu_drop):
    """Friction at the end of an event (the trough) [-] from the catalogue's peak and drop."""
    return mu_peak - mu_drop


def thickness_drop(h_before, h_after):
    """Layer compaction during an event [µm]: thickness at the onset less thickness at the end."""
    return h_before - h_after


def dilation_before(h_before, h_after):
    """Layer dilation over the stick before each event [µm]: thickness at its onset less the
    thickness at the end of the event before (NaN for the first event)."""
    h_after = np.asarray(h_after, dtype=float)
    return np.asarray(h_before, dtype=float) - np.concatenate(([np.nan], h_after[:-1]))


def slip(slip_before, slip_after):
    """Slip during an event [µm]: slip at the end less slip at the onset."""
    return slip_after - slip_before


def chi_drop(thickness_drop_um, h1):
    """Drop of the effective temperature chi during an event [-]: the thickness drop [µm]
    over eq (18)'s h1 [m] (h = h0 + h1 chi)."""
    return thickness_drop_um / units.m_to_um(h1)


def stick_window(stick_start, onset, window=STICK_WINDOW):
    """(start, stop) times [s] of the part of each stick phase, from ``stick_start`` to the
    next ``onset`` [s], that the fractions ``window`` select (default :data:`STICK_WINDOW`)."""
    stick_start = np.asarray(stick_start, dtype=float)
    span = np.asarray(onset, dtype=float) - stick_start
    lo, hi = window
    return stick_start + lo * span, stick_start + hi * span


def gap_in_drop(t, on, end):
    """Longest time gap [s] inside one event's drop (``units.gap_steps``, a logger dropout:
    a step over GAP_FACTOR times both its neighbours) between its onset and end samples
    ``on`` <= ``end`` of the times ``t`` [s]; 0 when the drop is sampled throughout. Across a
    gap the onset is only bounded (the sample before it, at the peak level, is the earliest
    it can be, the sample after it the latest) and the duration is not known."""
    lo, hi = max(on - 1, 0), min(end + 2, len(t))
    step = np.diff(t[lo:hi])
    inside = (np.arange(lo, hi - 1) >= on) & (np.arange(lo + 1, hi) <= end)
    gaps = step[units.gap_steps(step) & inside]
    return float(gaps.max()) if gaps.size else 0.0
