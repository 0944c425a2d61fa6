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

import functools
import warnings

import numpy as np

from ..errors import DataError, ParameterError
from ..units import implausible
from . import doubts, step_artefacts, stream, values
from .catalogue import catalogue_meta, with_catalogue_meta
from .plan import make_plan
from .settings import DetectorSettings
from .store import DETECTOR_COLUMNS, TableStore, require_columns

# --------------------------------------------------------------------------- detector


def detect(table, settings=None, *, chunk_rows=None, workers=None, client=None, **options):
    """Catalogue of the slip events (stress drops) in a lab or simulated record.

    Parameters
    ----------
    table : pandas.DataFrame
        Tidy table with ``time`` [s] (strictly increasing, any sampling) and
        ``shear_stress`` [MPa]; ``mu``, ``normal_stress`` [MPa], ``layer_thickness`` [µm],
        ``lp_disp`` [µm], ``slip`` [µm], ``ec_disp`` [µm] are used where present.
    settings : DetectorSettings or {field: value}, optional
        The detector's settings (``stzlab.events.settings``: each one's unit, default and
        meaning); ``options`` (its field names, e.g. ``min_drop=0.05`` [MPa],
        ``smooth=0.01`` [s]) replace single values. None = derived from the record
        (docs/events.md §Defaults).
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
    settings = DetectorSettings.of(settings, **options)
    store = TableStore(table)
    cat = detect_store(store, settings, chunk_rows=chunk_rows, workers=workers, client=client)
    notes = store.notes + _implausible_stresses(store)
    for note in notes[len(store.notes) :]:
        warnings.warn(note, stacklevel=2)
    meta = catalogue_meta(cat)
    return with_catalogue_meta(cat, meta, warnings=tuple(meta.warnings) + tuple(notes))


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
                out.append(
                    f"column {name!r}: median {why}: are its units MPa? (detect takes "
                    f"stresses in MPa; drops are reported in the table's units)"
                )
    return out


def detect_store(
    store, settings=None, *, chunk_rows=None, workers=None, client=None, progress=None, sample=None, **options
):
    """:func:`detect` on a column store (``events.store``): a record of any length, read
    chunk by chunk; ``progress(done, total)`` is called as chunks finish (a second pass,
    over the few cores holding events a window could not decide, may add to ``done``);
    ``sample``: the store's sampled blocks when the caller has read them already
    (``events.store.read_sample``, with every column). Settings as for :func:`detect`.
    Returns the catalogue DataFrame (:func:`catalogue_store` as a DataFrame)."""
    cat = catalogue_store(
        store,
        settings,
        chunk_rows=chunk_rows,
        workers=workers,
        client=client,
        progress=progress,
        sample=sample,
        **options,
    )
    return cat.to_frame()


def catalogue_store(
    store, settings=None, *, chunk_rows=None, workers=None, client=None, progress=None, sample=None, **options
):
    """:func:`detect_store`'s catalogue as :class:`~stzlab.events.columns.Columns` (the same
    columns and metadata, no pandas: what ``stzlab events`` prints)."""
    settings = DetectorSettings.of(settings, **options)
    require_columns(store)
    if chunk_rows is not None and (not isinstance(chunk_rows, (int, np.integer)) or chunk_rows < 1):
        raise ParameterError(f"chunk_rows = {chunk_rows!r}: must be a whole number of rows >= 1")
    plan = make_plan(store, settings.resolve, sample)
    if plan.cfg.min_mu_drop is not None and plan.friction is None:
        raise DataError("min_mu_drop needs a 'mu' or 'normal_stress' column in the table")
    parts = stream.cores(store.n_rows, chunk_rows)
    names = tuple(n for n in DETECTOR_COLUMNS if n in store.names)
    done = [0]

    def tick():
        done[0] += 1
        if progress:
            progress(done[0], len(parts))

    found = stream.fan_out(functools.partial(stream.scan_chunk, store, plan, names=names), parts, workers, client, tick)
    notes = (
        list(plan.notes)
        + settings.threshold_notes(plan.cfg)
        + stream.friction_warnings(plan, found)
        + stream.gap_warnings(plan, found)
    )
    ev = stream.finish_events(store, plan, parts, found, names, workers, client, tick)
    ev, at_steps = _without_step_transients(store, plan, ev)
    notes += at_steps
    cat = values.assemble(plan, ev.t_on, ev.t_end, ev.peak, ev.trough, ev.local, ev.slope)
    t_last = float(store.read(("time",), store.n_rows - 1, store.n_rows)["time"][0])
    duration = t_last - ev.t_first
    notes += values.gap_warnings(cat) + doubts.event_doubts(cat, duration)  # time in ms read as s
    source = str(getattr(store, "source", "") or "")
    return with_catalogue_meta(cat, record_duration=duration, source=source, warnings=tuple(notes))


def _without_step_transients(store, plan, ev):
    """(``ev`` without the drops at loading steps, the warning naming them): a drop whose
    onset or end lies in a load-point velocity or normal-stress step's window, and which is
    not like the record's slip events (``step_artefacts.artefacts``), is the friction's
    response to the step, not a slip event. A record of one loading keeps every event."""
    if not ev.t_on.size:
        return ev, []
    steps = step_artefacts.loading_steps(store, plan.cfg.smooth)
    if not steps:
        return ev, []
    out, controls = step_artefacts.artefacts(steps, ev.t_on, ev.t_end, step_artefacts.friction_drops(plan, ev))
    if not out.any():
        return ev, []
    keep = ~out
    kept = ev._replace(
        t_on=ev.t_on[keep],
        t_end=ev.t_end[keep],
        peak=ev.peak[keep],
        trough=ev.trough[keep],
        local={k: v[keep] for k, v in ev.local.items()},
        slope=ev.slope[keep],
    )
    onsets = [float(t) for t in ev.t_on[out]]
    return kept, step_artefacts.warning(onsets, [c for c, o in zip(controls, out) if o])
