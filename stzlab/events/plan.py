"""Record-level decisions of the detector, made from a deterministic sample of the record
(``scan.sample_blocks``) before any chunk is read: the record defaults, the effective
settings, how friction is formed, the absurd-sample limits and the slip signal. A record
of up to 64 x 4096 rows is its own sample, so there these are whole-record values.
"""

import numpy as np

from ..errors import DataError
from ..units import MU_IMPLAUSIBLE
from . import scan, values, velocity_changes
from .store import check_rows, read_sample
from .stream import Plan


def _sample(store, sample=None):
    """The sampled blocks {name: array} (with their first rows), checked row by row;
    ``sample``: the blocks already read (events.store.read_sample), else they are read here."""
    names = tuple(n for n in ("time", "shear_stress", "mu", "normal_stress", "lp_disp") if n in store.names)
    ranges = scan.sample_blocks(store.n_rows)
    blocks = read_sample(store, names) if sample is None else [{n: b[n] for n in names} for b in sample]
    taus = np.concatenate([b["shear_stress"] for b in blocks])
    absurd = scan.absurd_limits(taus) if np.isfinite(taus).all() else None
    for (a, _), b in zip(ranges, blocks):
        check_rows(store, b["time"], b["shear_stress"], a, absurd=absurd)
    return ranges, blocks, absurd


def _friction(ranges, blocks):
    """(friction kind, median friction, median normal stress [MPa], notes) from the sample:
    ``mu`` from the table, else shear/normal stress. Normal stress <= 0 in over half the
    rows is an error; a median friction outside 0-50 drops friction with a warning."""
    joined = {k: np.concatenate([b[k] for b in blocks]) for k in blocks[0] if k != "lp_disp"}
    sn = joined.get("normal_stress")
    sn_median = float(np.nanmedian(sn)) if sn is not None else np.nan
    if "mu" in joined:
        return "mu", float(np.nanmedian(joined["mu"])), sn_median, []
    if sn is None:
        return None, np.nan, np.nan, []
    bad = np.flatnonzero(~(sn > 0))
    if bad.size > 0.5 * sn.size:
        rows = np.concatenate([np.arange(a, b) for a, b in ranges])
        raise DataError(
            f"row {rows[bad[0]]}, column 'normal_stress': {sn[bad[0]]!r} MPa is not > 0 "
            f"(in {bad.size} of {sn.size} rows), so friction cannot be derived; give "
            f"the applied normal stress (CLI: --normal-stress MPA) or drop the column"
        )
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(sn > 0, joined["shear_stress"] / sn, np.nan)
    med = float(np.nanmedian(mu))
    if not 0 <= med <= MU_IMPLAUSIBLE:
        return (
            None,
            np.nan,
            np.nan,
            [
                f"friction shear_stress/normal_stress has median {med:.3g}: the "
                f"normal-stress column is not the applied stress in MPa; mu omitted "
                f"(CLI: give --normal-stress MPA)"
            ],
        )
    return "ratio", med, sn_median, []


def make_plan(store, resolve, sample=None):
    """:class:`stream.Plan` of a store; ``resolve(base)`` turns the record defaults into
    the effective settings.Settings (from DetectorSettings.resolve); ``sample``: the sampled
    blocks if already read (``store.read_sample``)."""
    ranges, blocks, absurd = _sample(store, sample)
    friction, friction_median, sn_median, notes = _friction(ranges, blocks)
    base = scan.record_defaults([(b["time"], b["shear_stress"]) for b in blocks], loading_pieces(blocks))
    cfg = resolve(base)
    slip_kind, slip_source, has_rate = values.slip_signal(store.names, cfg.stiffness)
    return Plan(
        base=base,
        cfg=cfg,
        friction=friction,
        friction_median=friction_median,
        normal_stress=sn_median,
        absurd=absurd,
        slip_kind=slip_kind,
        slip_source=slip_source,
        has_rate=has_rate,
        notes=tuple(notes),
        n_rows=store.n_rows,
    )


def loading_pieces(blocks):
    """The sampled blocks as pieces [(t [s], tau [MPa], loading number), ...] of one load-point
    velocity each: the blocks cut at the velocity steps of their ``lp_disp`` [µm]
    (``velocity_changes.step_transients`` on every k-th row of a block, at most SEARCH_ROWS),
    a piece numbered by the steps before it, so that the stick-rate spread behind the
    default min_rate is that within each loading. None when no block has a step."""
    cuts = []
    for b in blocks:
        if "lp_disp" in b and b["time"].size >= 20:
            k = max(1, b["time"].size // velocity_changes.SEARCH_ROWS)
            cuts += [s.t_step for s in velocity_changes.step_transients(b["time"][::k], b["lp_disp"][::k])]
    if not cuts:
        return None
    cuts, out = np.sort(cuts), []
    for b in blocks:
        t, tau = b["time"], b["shear_stress"]
        edges = [0, *np.searchsorted(t, cuts[(cuts > t[0]) & (cuts < t[-1])]), t.size]
        for i, j in zip(edges[:-1], edges[1:]):
            if j - i >= 4:
                out.append((t[i:j], tau[i:j], int(np.searchsorted(cuts, t[i], side="right"))))
    return out
