"""Pictures of one record: its events, RSF fits of its velocity steps, an STZ fit against it.

Drawn from plain tables (canonical columns, lab units) and event catalogues
(``stzlab.events`` schema), so that the same functions serve ``stzlab events|fit --plot``,
``stzlab report`` and the notebooks. Single-panel functions take ``ax=None`` and return the
Axes; the ``*_figure`` functions compose them and return the Figure, each Axes labelled
(``ax.get_label()``) by its role. Artists a test or a caller looks for carry a gid.
"""

from dataclasses import dataclass

import numpy as np

from .axes import _axes, plain_title, subplots

#: colour and marker of each event class (``event_class``: fast drops vs slow relaxations)
CLASS_STYLE = {"fast": ("tab:red", "fast"), "slow": ("tab:blue", "slow"), "unknown": ("0.2", "across a time gap")}
#: record value at an event's peak and trough, per plotted column: (peak, trough) from the catalogue
EVENT_LEVELS = {
    "shear_stress": (lambda c: c["shear_stress_peak"], lambda c: c["shear_stress_trough"]),
    "mu": (lambda c: c["mu_peak"], lambda c: c["mu_peak"] - c["mu_drop"]),
}
COLUMN_LABELS = {"shear_stress": "shear stress [MPa]", "mu": "friction μ [–]"}
#: points drawn of a long record: beyond this a min/max envelope per bin keeps every extremum
MAX_POINTS = 20_000
#: per-event statistics of an STZ fit figure: catalogue column, axis label
EVENT_PANELS = (
    ("shear_stress_peak", "peak shear stress [MPa]"),
    ("shear_stress_trough", "trough shear stress [MPa]"),
    ("stress_drop", "stress drop [MPa]"),
    ("recurrence", "recurrence [s]"),
)


def envelope(t, y, max_points=MAX_POINTS):
    """(t, y) thinned to about ``max_points`` samples keeping each bin's minimum and
    maximum (a stress drop stays as deep as in the record); unchanged when short enough."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    n = len(t)
    if n <= max_points:
        return t, y
    m = -(-n // max(1, max_points // 2))
    nb = n // m
    idx = np.arange(nb * m).reshape(nb, m)
    yy = y[: nb * m].reshape(nb, m)
    rows = np.arange(nb)
    lo = idx[rows, np.argmin(np.where(np.isnan(yy), np.inf, yy), axis=1)]
    hi = idx[rows, np.argmax(np.where(np.isnan(yy), -np.inf, yy), axis=1)]
    keep = np.unique(np.concatenate([lo, hi, np.arange(nb * m, n)]))
    return t[keep], y[keep]


def _classes(catalogue):
    """{class: rows of the catalogue}; a catalogue without ``event_class`` counts as fast."""
    if "event_class" not in catalogue:
        return {"fast": catalogue}
    return {c: catalogue[catalogue["event_class"] == c] for c in CLASS_STYLE if (catalogue["event_class"] == c).any()}


def record_with_events(table, catalogue, ax=None, column="shear_stress", title=None):
    """The record (``column`` vs time [s]) with each event's peak (▼ at its onset) and
    trough (▲ at its end) marked, fast and slow events in their own colours (CLASS_STYLE).
    Marker lines have gid ``peaks-<class>`` / ``troughs-<class>``."""
    ax = _axes(ax)
    t, y = envelope(table["time"], table[column])
    ax.plot(t, y, color="0.45", lw=0.7, label="record", gid="record")
    peak_of, trough_of = EVENT_LEVELS[column]
    for cls, rows in _classes(catalogue).items():
        color, name = CLASS_STYLE[cls]
        ax.plot(
            rows["t_onset"],
            peak_of(rows),
            "v",
            color=color,
            ms=5,
            ls="none",
            gid=f"peaks-{cls}",
            label=f"{name} event peak ({len(rows)})",
        )
        ax.plot(
            rows["t_end"],
            trough_of(rows),
            "^",
            mfc="none",
            color=color,
            ms=5,
            ls="none",
            gid=f"troughs-{cls}",
            label=f"{name} event trough",
        )
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(COLUMN_LABELS[column])
    plain_title(ax, title or f"{len(catalogue)} slip event(s)")
    ax.legend(fontsize=8, loc="best")
    return ax


#: bins of an event histogram, and the relative spread (range / largest magnitude) below which
#: the values count as one value and get one bin: float64 cannot split a range of a few ulp
#: into bins (a model run's recurrences are equal to ~1e-15), and nothing below 1e-9 is a
#: difference worth a histogram
HIST_BINS, SAME_VALUE_SPREAD = 20, 1e-9


def histogram_edges(values, bins=HIST_BINS):
    """Bin edges (in the values' unit) of a histogram of the finite ``values``: ``bins``
    equal bins over their range; one bin centred on them, ±0.5 % of their magnitude wide
    (±0.5 at zero), when their spread is below SAME_VALUE_SPREAD (or there is one value)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return np.array([-0.5, 0.5])
    lo, hi = float(v.min()), float(v.max())
    if hi - lo > SAME_VALUE_SPREAD * max(abs(lo), abs(hi)):
        return np.linspace(lo, hi, int(bins) + 1)
    centre = 0.5 * (lo + hi)
    half = 0.005 * abs(centre) or 0.5
    return np.array([centre - half, centre + half])


def event_histogram(catalogue, column, ax=None, xlabel=None, bins=HIST_BINS):
    """Histogram of one catalogue column (finite values), stacked by event class, over
    :func:`histogram_edges` (the one binning of every histogram drawn)."""
    ax = _axes(ax)
    groups = {c: rows[column].to_numpy(float) for c, rows in _classes(catalogue).items()}
    groups = {c: v[np.isfinite(v)] for c, v in groups.items()}
    groups = {c: v for c, v in groups.items() if v.size}
    if groups:
        edges = histogram_edges(np.concatenate(list(groups.values())), bins)
        ax.hist(
            list(groups.values()),
            bins=edges,
            stacked=True,
            color=[CLASS_STYLE[c][0] for c in groups],
            label=[f"{CLASS_STYLE[c][1]} ({v.size})" for c, v in groups.items()],
        )
        ax.legend(fontsize=8, loc="best")
    else:
        ax.text(0.5, 0.5, "no values", transform=ax.transAxes, ha="center", va="center", color="0.4")
    from matplotlib.ticker import MaxNLocator, ScalarFormatter

    ax.xaxis.set_major_locator(MaxNLocator(5))
    # plain tick values: an offset label ("1e-6+2.7402") hides the values of a narrow histogram
    ax.xaxis.set_major_formatter(ScalarFormatter(useOffset=False))
    ax.set_xlabel(xlabel or column)
    ax.set_ylabel("events [count]")
    return ax


def events_figure(table, catalogue, column="shear_stress", title=None):
    """The record with its events marked (Axes 'record') above the histograms of recurrence
    [s] ('recurrence') and stress drop [MPa] ('drop'): the picture of ``stzlab events --plot``."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 7), constrained_layout=True)
    axes = fig.subplot_mosaic([["record", "record"], ["recurrence", "drop"]], height_ratios=[1.6, 1])
    record_with_events(table, catalogue, ax=axes["record"], column=column, title=title)
    event_histogram(catalogue, "recurrence", ax=axes["recurrence"], xlabel="recurrence interval [s]")
    event_histogram(catalogue, "stress_drop", ax=axes["drop"], xlabel="stress drop [MPa]")
    for name, ax in axes.items():
        ax.set_label(name)
    return fig


#: per-event values over a record drawn by :func:`catalogue_figure`: column, axis label
SERIES_PANELS = (("stress_drop", "stress drop [MPa]"), ("recurrence", "recurrence [s]"), ("duration", "duration [s]"))


def event_series(catalogue, column, ax=None, ylabel=None):
    """One catalogue column vs event onset time [s], by event class (gid 'series-<class>')."""
    ax = _axes(ax)
    for cls, rows in _classes(catalogue).items():
        color, name = CLASS_STYLE[cls]
        ax.plot(rows["t_onset"], rows[column], "o", ms=4, color=color, ls="none", label=name, gid=f"series-{cls}")
    ax.set_xlabel("event onset t [s]")
    ax.set_ylabel(ylabel or column)
    if len(catalogue):
        ax.legend(fontsize=8, loc="best")
    return ax


def catalogue_figure(catalogue, title=None):
    """Stress drop, recurrence and duration of every event vs its onset (Axes named by column,
    SERIES_PANELS): drift and transients over the record at a glance."""
    fig, axes = subplots(1, len(SERIES_PANELS), width=4.2, height=3.2)
    for ax, (column, label) in zip(axes[0], SERIES_PANELS):
        event_series(catalogue, column, ax=ax, ylabel=label)
        ax.set_label(column)
    if title:
        plain_title(fig, title)
    return fig


def rsf_window(curve, ax=None, ax_residual=None, title=None):
    """One RSF fit window as xlook's qi shows it: friction vs load-point displacement [µm]
    (data as dots, gid 'data'; the fit on top, gid 'fit') and, on ``ax_residual``, the
    residual data − fit (gid 'residual'). ``curve``: columns lp_disp [µm], mu, mu_model."""
    ax = _axes(ax)
    x, mu, model = (curve[c].to_numpy(float) for c in ("lp_disp", "mu", "mu_model"))
    ax.plot(x, mu, ".", ms=2, color="0.5", label="data", gid="data")
    ax.plot(x, model, color="tab:red", lw=1.3, label="RSF fit", gid="fit")
    ax.set_ylabel("friction μ [–]")
    plain_title(ax, title or "")
    ax.legend(fontsize=8, loc="best")
    if ax_residual is not None:
        ax_residual.plot(x, mu - model, ".", ms=2, color="0.35", gid="residual")
        ax_residual.axhline(0.0, color="tab:red", lw=0.8)
        ax_residual.set_ylabel("data − fit [–]")
        ax_residual.set_xlabel("load-point displacement [µm]")
    else:
        ax.set_xlabel("load-point displacement [µm]")
    return ax


def _panels_over_residuals(n, ncols, width, height):
    """A figure of ``n`` panels, each over its residual panel (heights 3:1), ``ncols`` wide:
    (fig, [(top, bottom), ...]); the grid's unused cells hidden."""
    cols = max(1, min(n, ncols))
    rows = -(-n // cols)
    fig, axes = subplots(
        2 * rows, cols, width=width, height=height, sharex=False, gridspec_kw={"height_ratios": [3, 1] * rows}
    )
    pairs = [(axes[2 * (i // cols), i % cols], axes[2 * (i // cols) + 1, i % cols]) for i in range(rows * cols)]
    for top, bottom in pairs[n:]:
        top.set_visible(False)
        bottom.set_visible(False)
    return fig, pairs[:n]


def rsf_fit_figure(curves, titles=None, ncols=3):
    """Every window of an RSF fit (``FitResult.curves()``), each a fit panel ('fit-i') over
    its residual panel ('residual-i'): the picture of ``stzlab fit rsf --plot``."""
    n = len(curves)
    fig, pairs = _panels_over_residuals(n, ncols, 5.0, 1.9)
    for i, (curve, (top, bottom)) in enumerate(zip(curves, pairs)):
        bottom.sharex(top)
        rsf_window(curve, ax=top, ax_residual=bottom, title=(titles or [None] * n)[i])
        top.set_label(f"fit-{i}")
        bottom.set_label(f"residual-{i}")
    return fig


@dataclass(frozen=True)
class StepPanel:
    """What one velocity-step panel shows: ``curve`` (columns lp_disp [µm], mu, mu_model, optional
    lp_nominal [µm], the load point without its noise, along which the fit is drawn), the
    step's load-point displacement ``x_step`` [µm], the zoom (lo, hi) [µm], the pre-step window
    ``pre_lp`` (lo, hi) [µm] and its ``trend`` [1/µm] (the detrended data are mu − trend
    (lp_disp − x_step)), the value ``lines`` written in the panel and its ``title``."""

    curve: object
    x_step: float
    zoom: tuple
    pre_lp: tuple
    trend: float
    lines: tuple
    title: str = ""


def rsf_step(panel, ax=None, ax_residual=None):
    """One velocity step zoomed (:class:`StepPanel`): data (gid 'data'), fit ('fit'),
    detrended data ('detrended', shifted onto the data at the step; not drawn when the trend is
    0, detrend 'none' or 'near'), the step ('step'),
    the pre-step window ('pre-window'), the values with σ (text, gid 'values'); on
    ``ax_residual`` the residual data − fit ('residual') over the same zoom."""
    ax = _axes(ax)
    c = panel.curve
    x, mu, model = (c[k].to_numpy(float) for k in ("lp_disp", "mu", "mu_model"))
    lo, hi = panel.zoom
    keep = (x >= lo) & (x <= hi)
    flat = mu - panel.trend * (x - panel.x_step)
    ax.plot(x[keep], mu[keep], ".", ms=2, color="0.55", label="data", gid="data")
    if panel.trend:  # no trend removed: the detrended data are the data
        ax.plot(x[keep], flat[keep], ".", ms=1.5, color="tab:blue", alpha=0.5, label="detrended data", gid="detrended")
    xm = c["lp_nominal"].to_numpy(float) if "lp_nominal" in c else x  # the fit along the nominal load point
    ax.plot(xm[keep], model[keep], color="tab:red", lw=1.3, label="RSF fit", gid="fit")
    ax.axvline(panel.x_step, color="0.3", lw=0.8, ls=":", gid="step")
    ax.axvspan(
        max(panel.pre_lp[0], lo),
        panel.pre_lp[1],
        color="tab:green",
        alpha=0.08,
        label="pre-step window",
        gid="pre-window",
    )
    ax.set_xlim(lo, hi)
    ax.text(
        1.02,
        1.0,
        "\n".join(panel.lines),
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=7.5,
        family="monospace",
        gid="values",
    )
    ax.set_ylabel("friction μ [–]")
    ax.set_title(panel.title, fontsize=9)
    ax.legend(fontsize=7, loc="best")
    if ax_residual is not None:
        ax_residual.plot(x[keep], (mu - model)[keep], ".", ms=2, color="0.35", gid="residual")
        ax_residual.axhline(0.0, color="tab:red", lw=0.8)
        ax_residual.set_xlim(lo, hi)
        ax_residual.set_ylabel("data − fit [–]")
        ax_residual.set_xlabel("load-point displacement [µm]")
    return ax


def rsf_steps_figure(panels, ncols=2):
    """Every step of a record (:class:`StepPanel` each) as a zoomed fit panel ('step-i') over
    its residual ('residual-i'): the picture of ``stzlab fit rsf FILE --plot``."""
    fig, pairs = _panels_over_residuals(len(panels), ncols, 9.0, 2.6)
    for i, (panel, (top, bottom)) in enumerate(zip(panels, pairs)):
        rsf_step(panel, ax=top, ax_residual=bottom)
        top.set_label(f"step-{i}")
        bottom.set_label(f"residual-{i}")
    return fig


def model_overlay(record, model, ax=None, column="shear_stress", shift=0.0, model_label="STZ model"):
    """The record (gid 'record') and the model table (gid 'model', its time already shifted
    by ``shift`` [s] onto the record's clock) of ``column`` vs time [s]."""
    ax = _axes(ax)
    t, y = envelope(record["time"], record[column])
    ax.plot(t, y, color="0.55", lw=2.0, label="record", gid="record")
    tm, ym = envelope(model["time"], model[column])
    ax.plot(tm, ym, color="tab:red", lw=1.1, label=f"{model_label} (shifted {shift:+.2f} s)", gid="model")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(COLUMN_LABELS[column])
    ax.legend(fontsize=8, loc="best")
    return ax


def event_statistic(record_events, model_events, column, ax=None, ylabel=None, band=None):
    """One per-event value (catalogue ``column``) vs event number for the record (circles,
    gid 'record') and the model (squares, gid 'model'), with the record's band (lo, hi)
    shaded (gid 'band')."""
    ax = _axes(ax)
    from matplotlib.ticker import MaxNLocator, ScalarFormatter

    if band is not None and all(np.isfinite(band)):
        ax.axhspan(band[0], band[1], color="0.85", zorder=0, label="record mean ± std", gid="band")
    shown = []
    for events, style, name in ((record_events, ("o", "0.3"), "record"), (model_events, ("s", "tab:red"), "model")):
        v = events[column].to_numpy(float)
        shown.append(v[np.isfinite(v)])
        ax.plot(np.arange(1, len(v) + 1), v, style[0], color=style[1], mfc="none", ls="none", label=name, gid=name)
    _open_flat_axis(ax, np.concatenate(shown))
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.yaxis.set_major_formatter(ScalarFormatter(useOffset=False))  # values, not "1e-6+2.7402"
    ax.set_xlabel("late event number [–]")
    ax.set_ylabel(ylabel or column)
    ax.legend(fontsize=7, loc="best")
    return ax


#: values agreeing to this relative spread are one value: the axis opens to FLAT_SPAN of it
FLAT_AGREEMENT, FLAT_SPAN = 1e-9, 1e-3


def _open_flat_axis(ax, values):
    """Values that agree to FLAT_AGREEMENT of their size (a model's constant recurrence, 22.91 s
    to 1e-11) span FLAT_SPAN of it on the y axis, not a rounding error labelled in 14 digits;
    the band drawn is left as it is when it is wider."""
    if values.size and np.ptp(values) <= FLAT_AGREEMENT * max(np.max(np.abs(values)), np.finfo(float).tiny):
        mid = float(np.mean(values))
        half = 0.5 * FLAT_SPAN * max(abs(mid), 1.0)
        lo, hi = ax.get_ylim()
        ax.set_ylim(min(lo, mid - half), max(hi, mid + half))


def stz_fit_figure(
    record, model, record_events, model_events, bands=None, shift=0.0, title=None, model_label="STZ fit"
):
    """An STZ fit against its record: the record and the model aligned (Axes 'overlay') over
    the per-event peak, trough, drop and recurrence of both with the record's bands (Axes
    named by catalogue column, EVENT_PANELS): the picture of ``stzlab fit stz --plot``.
    ``record_events``/``model_events``: the late events of each (model times shifted)."""
    import matplotlib.pyplot as plt

    names = [c for c, _ in EVENT_PANELS]
    fig = plt.figure(figsize=(13, 7.5), constrained_layout=True)
    axes = fig.subplot_mosaic([["overlay"] * len(names), names], height_ratios=[1.5, 1])
    model_overlay(record, model, ax=axes["overlay"], shift=shift, model_label=model_label)
    plain_title(axes["overlay"], title or "record and fitted model, aligned on the first late event")
    for column, label in EVENT_PANELS:
        event_statistic(
            record_events, model_events, column, ax=axes[column], ylabel=label, band=(bands or {}).get(column)
        )
    for name, ax in axes.items():
        ax.set_label(name)
    return fig
