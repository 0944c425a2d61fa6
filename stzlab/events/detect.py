"""The slip-event detector: one detector for lab logs and simulations.

The detector works on any tidy table with ``time`` [s] and ``shear_stress`` [MPa] (and uses
``mu``, ``normal_stress``, ``layer_thickness``, ``lp_disp``, ``slip``, ``ec_disp`` where
present), so lab records and ``stzlab simulate`` output are catalogued by the same code.
Candidates come from :mod:`stzlab.events.scan` (multi-scale, defaults derived from the
record: noise, sampling, stick loading rate); the thresholds here only select among them,
so loosening one never removes an event. Every setting is in physical units (s, MPa,
MPa/s), never in samples. Algorithm, defaults, streaming contract and columns:
``docs/events.md``.
"""

import dataclasses
import functools
import math
import warnings

import numpy as np

from ..errors import DataError, ParameterError
from ..units import implausible
from . import definitions, scan, stream, values
from .plan import make_plan
from .store import DETECTOR_COLUMNS, TableStore, require_columns


#: Defaults that are not derived from the record (docs/events.md §Defaults).
SAMPLES_PER_WINDOW = 10  # per-event values of other columns: means over 10 finest intervals
GLITCH_WINDOW = scan.GLITCH_WINDOW  # s; longest instrument glitch we reject (p655: 1.2 s)
GLITCH_FRACTION = scan.GLITCH_FRACTION  # a fast rise >= half the drop next to it marks a glitch
SLOPE_WINDOW = definitions.STICK_WINDOW  # loading slope fitted over the central half of the stick
RATE_SPREADS = 3.0  # default min_rate: at least 3 x the spread of the stick stress rate


@dataclasses.dataclass(frozen=True)
class Settings:
    """Effective detector settings for one record, after defaults were resolved.

    smooth [s], min_drop [MPa], min_mu_drop [-] (None = not used), min_rate [MPa/s],
    min_duration, max_duration [s], min_separation [s], glitch_window [s], glitch_fraction [-],
    slope_window (fractions of the stick interval), noise [MPa] (per-sample noise sigma),
    stiffness [MPa/µm] (None = no elastic correction), loading_rate [MPa/s] (stick-phase
    stress rate), fine_interval [s], reach [s] (farthest any decision about an event
    looks: the overlap a chunked run needs).
    """

    smooth: float
    min_drop: float
    min_mu_drop: object
    min_rate: float
    min_duration: float
    max_duration: float
    min_separation: float
    glitch_window: float
    glitch_fraction: float
    slope_window: tuple
    noise: float
    stiffness: object
    loading_rate: float
    fine_interval: float
    reach: float


# --------------------------------------------------------------------------- settings


def _check_positive(name, value, allow_zero=False):
    if value is None:
        return
    if not isinstance(value, (int, float, np.integer, np.floating)) or isinstance(value, bool):
        raise ParameterError(f"{name} = {value!r}: must be a number, not {type(value).__name__}")
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        want = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} = {value!r}: must be a finite number {want}")


def _resolve_settings(base, *, smooth=None, min_drop=None, min_mu_drop=None, min_rate=None,
                      min_duration=0.0, max_duration=scan.MAX_DURATION, min_separation=0.0, glitch_window=GLITCH_WINDOW,
                      glitch_fraction=GLITCH_FRACTION, slope_window=SLOPE_WINDOW,
                      stiffness=None):
    """Effective :class:`Settings` from the record defaults ``base`` (scan.Defaults); a
    setting of None means 'derive it' (docs/events.md §Defaults): smooth = 10 finest
    intervals; min_drop = max(10 sigma, 1 % of the stress range); max_duration = 8 s; min_rate = max(stick loading rate, 3 x the spread of
    the stick stress rate)."""
    for name, value in (("smooth", smooth), ("min_drop", min_drop), ("min_mu_drop", min_mu_drop),
                        ("min_rate", min_rate), ("glitch_window", glitch_window),
                        ("max_duration", max_duration),
                        ("stiffness", stiffness)):
        _check_positive(name, value)
    _check_positive("min_duration", min_duration, allow_zero=True)
    _check_positive("min_separation", min_separation, allow_zero=True)
    if not (isinstance(glitch_fraction, (int, float)) and math.isfinite(glitch_fraction) and glitch_fraction > 0):
        raise ParameterError(f"glitch_fraction = {glitch_fraction!r}: must be a finite number > 0")
    try:
        lo, hi = (float(x) for x in slope_window)
    except (TypeError, ValueError):
        lo = hi = math.nan
    if not 0 <= lo < hi <= 1:
        raise ParameterError(f"slope_window = {slope_window!r}: need 0 <= start < end <= 1 "
                             f"(fractions of the stick interval)")
    if min_rate is None:
        min_rate = max(base.loading_rate, RATE_SPREADS * base.rate_spread)
    return Settings(
        smooth=SAMPLES_PER_WINDOW * base.fine_interval if smooth is None else float(smooth),
        min_drop=(max(scan.DROP_SIGMAS * base.noise, scan.DROP_FRACTION * base.stress_level)
                  if min_drop is None else float(min_drop)),
        min_mu_drop=None if min_mu_drop is None else float(min_mu_drop),
        min_rate=float(min_rate),
        min_duration=float(min_duration),
        max_duration=float(max_duration),
        min_separation=float(min_separation or 0.0),
        glitch_window=float(glitch_window),
        glitch_fraction=float(glitch_fraction),
        slope_window=(float(lo), float(hi)),
        noise=base.noise,
        stiffness=None if stiffness is None else float(stiffness),
        loading_rate=base.loading_rate,
        fine_interval=base.fine_interval,
        reach=base.reach + float(glitch_window) - scan.GLITCH_WINDOW,
    )


# --------------------------------------------------------------------------- detector


def detect(table, *, min_drop=None, min_mu_drop=None, min_rate=None, min_duration=0.0,
           max_duration=scan.MAX_DURATION, min_separation=0.0, smooth=None, glitch_window=GLITCH_WINDOW,
           glitch_fraction=GLITCH_FRACTION, slope_window=SLOPE_WINDOW, stiffness=None,
           chunk_rows=None, workers=None, client=None):
    """Catalogue of the slip events (stress drops) in a lab or simulated record.

    Parameters (all optional; None = derived from the record, see docs/events.md)
    ----------
    table : pandas.DataFrame
        Tidy table with ``time`` [s] (strictly increasing, any sampling) and
        ``shear_stress`` [MPa]; ``mu``, ``normal_stress`` [MPa], ``layer_thickness`` [µm],
        ``lp_disp`` [µm], ``slip`` [µm], ``ec_disp`` [µm] are used where present.
    min_drop : float
        Smallest stress drop kept [MPa]; default 10 x the record's noise level.
    min_mu_drop : float
        Smallest friction drop kept [-] (needs ``mu`` or ``normal_stress``); default unused.
    min_rate : float
        Smallest mean rate of fall, stress_drop / duration [MPa/s]; default the stick-phase
        loading rate of the record (a slip falls faster than the stick loads).
    min_duration, max_duration : float
        Shortest and longest event kept [s]; default 0 and 8 s (a slow relaxation over
        many seconds, e.g. after a velocity step down, is not a slip).
    min_separation : float
        Accepted events closer than this (end to next onset) are one event [s]; default 0.
    smooth : float
        Averaging window [s] of the per-event values of other columns (mu, thickness,
        slip); default 10 x the finest sampling interval. The detection does not use it.
    glitch_window, glitch_fraction : float
        A drop with a fast rise of >= glitch_fraction x its size within glitch_window s
        before its onset or after its end is an instrument glitch, not an event.
    slope_window : (float, float)
        Part of the stick interval (fractions) over which ``loading_slope`` is fitted.
    stiffness : float
        Apparatus stiffness [MPa/µm] for elastically corrected slip from ``lp_disp``.
    chunk_rows, workers, client :
        Work in chunks of ``chunk_rows`` rows (None: one chunk) on ``workers`` threads
        (None: every core) or on a dask.distributed ``client``; the catalogue is the same
        (docs/events.md §Streaming).

    Thresholds only select among candidates found independently of them, so loosening
    min_drop, min_mu_drop, min_rate, min_duration, glitch_fraction or min_separation
    never removes an event (docs/events.md §Monotone thresholds).

    Returns
    -------
    pandas.DataFrame
        One row per event, columns :data:`CATALOG_COLUMNS`; ``attrs`` holds ``units``,
        ``settings`` (effective values), ``slip_source``, ``normal_stress`` [MPa] (median
        of the record), ``aseismic_fraction``, ``record_duration`` [s], ``source`` and
        ``warnings``. No events is a valid answer (an empty catalogue).
    """
    settings = dict(min_drop=min_drop, min_mu_drop=min_mu_drop, min_rate=min_rate,
                    min_duration=min_duration, max_duration=max_duration,
                    min_separation=min_separation, smooth=smooth, glitch_window=glitch_window,
                    glitch_fraction=glitch_fraction, slope_window=slope_window, stiffness=stiffness)
    store = TableStore(table)
    cat = detect_store(store, chunk_rows=chunk_rows, workers=workers, client=client, **settings)
    notes = store.notes + _implausible_stresses(store)
    for note in notes[len(store.notes):]:
        warnings.warn(note, stacklevel=2)
    cat.attrs["warnings"] = list(cat.attrs.get("warnings", [])) + notes
    return cat


def _implausible_stresses(store):
    """Warnings for stress columns whose median is outside the lab limits
    (units.LAB_LIMITS, as ``read`` and ``stzlab events`` warn): stresses in Pa, or kPa."""
    out = []
    for name in ("shear_stress", "normal_stress"):
        if name in store.names:
            v = store.read((name,), 0, store.n_rows)[name]
            v = v[np.isfinite(v)]
            why = implausible(name, float(np.median(v))) if v.size else None
            if why:
                out.append(f"column {name!r}: median {why}: are its units MPa? (detect takes "
                           f"stresses in MPa; drops are reported in the table's units)")
    return out


def detect_store(store, *, chunk_rows=None, workers=None, client=None, progress=None, sample=None,
                 **settings):
    """:func:`detect` on a column store (``events.store``): a record of any length, read
    chunk by chunk; ``progress(done, total)`` is called as chunks finish (a second pass,
    over the few cores holding events a window could not decide, may add to ``done``);
    ``sample``: the store's sampled blocks when the caller has read them already
    (``events.store.read_sample``, with every column). Settings as for :func:`detect`."""
    require_columns(store)
    if chunk_rows is not None and (not isinstance(chunk_rows, (int, np.integer)) or chunk_rows < 1):
        raise ParameterError(f"chunk_rows = {chunk_rows!r}: must be a whole number of rows >= 1")
    plan = make_plan(store, lambda base: _resolve_settings(base, **settings), sample)
    if plan.cfg.min_mu_drop is not None and plan.friction is None:
        raise DataError("min_mu_drop needs a 'mu' or 'normal_stress' column in the table")
    parts = stream.cores(store.n_rows, chunk_rows)
    names = tuple(n for n in DETECTOR_COLUMNS if n in store.names)
    done = [0]

    def tick():
        done[0] += 1
        if progress:
            progress(done[0], len(parts))
    found = stream.fan_out(functools.partial(stream.scan_chunk, store, plan, names=names),
                           parts, workers, client, tick)
    notes = list(plan.notes) + stream.friction_warnings(plan, found) + stream.gap_warnings(plan, found)
    t_first, t_on, t_end, peak, trough, local, slope = stream.finish_events(
        store, plan, parts, found, names, workers, client, tick)
    cat = values.assemble(plan, t_on, t_end, peak, trough, local, slope)
    t_last = float(store.read(("time",), store.n_rows - 1, store.n_rows)["time"][0])
    cat.attrs.update({"record_duration": t_last - t_first, "source": str(store.attrs.get("source", "")),
                      "warnings": notes})
    return cat
