"""The detector's selection rules, applied to each window's candidates by the chunked
driver (:mod:`stzlab.events.stream`): thresholds (``accept``), the glitch test's rate
(``fast_rise_rule``), normal-stress steps discounted from glitch rises
(``less_normal_steps``) and the merging of close events (``merge``). Settings in physical
units (s, MPa, MPa/s); see ``docs/events.md``.
"""

import numpy as np

from . import definitions as D
from . import scan
from .signal import Integral, finite_or_fill, interp_at


def fast_rise_rule(base):
    """The glitch test's rate [MPa/s] above which a rise counts, for an event's drop [MPa]
    and duration [s]: faster than 10 % of its mean fall rate and 5 x the loading rate."""

    def fast_rise(drop, duration):
        return max(
            scan.GLITCH_RATE_FRACTION * drop / max(duration, base.fine_interval),
            scan.GLITCH_LOADING * base.loading_rate,
        )

    return fast_rise


def accept(t, on, end, drop, rise, mu, cfg, levels=None, tau=None):
    """Boolean mask of the candidates passing every threshold (each on its own values).
    ``min_mu_drop`` is compared with the catalogue's mu_drop: friction at the peak and trough
    ``levels`` [MPa] (``definitions.friction_at``, scaled by the one-sided means of ``mu`` and
    the shear stress ``tau``), or the one-sided means' difference without them."""
    duration = t[end] - t[on]
    ok = (drop >= cfg.min_drop) & (duration >= cfg.min_duration) & (end > on)
    ok &= duration <= cfg.max_duration
    with np.errstate(divide="ignore", invalid="ignore"):
        ok &= drop >= cfg.min_rate * duration
    ok &= rise < cfg.glitch_fraction * drop
    if cfg.min_mu_drop is not None:
        mu_i = Integral(t, finite_or_fill(mu, 0.0))
        w = cfg.smooth
        before, after = mu_i.mean(t[on] - w, t[on]), mu_i.mean(t[end], t[end] + w)
        if levels is not None and tau is not None:
            tau_i = Integral(t, finite_or_fill(tau, 0.0))
            before = D.friction_at(levels[0], before, tau_i.mean(t[on] - w, t[on]))
            after = D.friction_at(levels[1], after, tau_i.mean(t[end], t[end] + w))
        with np.errstate(invalid="ignore"):
            ok &= D.friction_drop(before, after) >= cfg.min_mu_drop
    return ok


def less_normal_steps(t, rise, on, end, sn, window, friction):
    """Glitch rises [MPa] less the part a normal-stress change explains (median friction
    ``friction`` x the normal-stress change ``sn`` [MPa] over the glitch window before the
    onset or after the end): a shear-stress rise that follows a normal-stress step is
    loading, not an instrument glitch. ``sn`` None (no friction formed): unchanged."""
    if sn is None or on.size == 0:
        return rise
    before = np.abs(interp_at(t[on], t, sn) - interp_at(t[on] - window, t, sn))
    after = np.abs(interp_at(t[end] + window, t, sn) - interp_at(t[end], t, sn))
    return np.maximum(rise - friction * np.maximum(before, after), 0.0)


def merge(t_on, t_end, gap):
    """(index of each merged event's first part, of its last part): accepted events whose
    end and the next onset are closer than ``gap`` s become one (first onset and peak,
    last end and trough)."""
    idx = np.arange(t_on.size)
    if t_on.size < 2 or gap <= 0:
        return idx, idx
    new = np.concatenate(([True], t_on[1:] - t_end[:-1] >= gap))
    first = np.flatnonzero(new)
    last = np.concatenate((first[1:], [t_on.size])) - 1
    return first, last
