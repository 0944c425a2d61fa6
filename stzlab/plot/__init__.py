"""All plotting (matplotlib). Functions take ``ax=None`` and return the Axes; never show().

This module: the paper's figures; ``records``: pictures of one record (events, fits);
``axes``: the Axes and figures both draw on (neither imports this package's top).
"""

import numpy as np

from .axes import _axes, plain_title, subplots  # noqa: F401  (plot.subplots, plot.plain_title)

REGIME_STYLE = {
    "steady": ("tab:blue", "o", "steady sliding"),
    "not-yielded": ("tab:cyan", "v", "never yielded (still loading)"),
    "periodic": ("tab:red", "s", "periodic stick-slip"),
    "irregular": ("tab:orange", "D", "irregular stick-slip"),
    "few-events": ("tab:purple", "^", "1-2 events (run too short)"),
    "failed": ("black", "x", "solver failed"),
}

AXIS_LABELS = {"normal_stress": "normal stress [MPa]", "velocity": "load-point velocity [µm/s]"}


def regime_map(table, x, y, ax=None, title=None, log_x=False, log_y=False):
    """Regime of each sweep point in the (x, y) plane, recurrence [s] annotated where periodic."""
    ax = _axes(ax)
    for regime, (color, marker, label) in REGIME_STYLE.items():
        sel = table[table.regime == regime]
        if len(sel):
            ax.scatter(sel[x], sel[y], c=color, marker=marker, s=70, label=label, edgecolors="k", linewidths=0.5)
    if "recurrence" in table:
        for _, row in table[table.regime.isin(["periodic", "irregular"])].iterrows():
            if np.isfinite(row.recurrence):
                ax.annotate(
                    f"{row.recurrence:.3g} s", (row[x], row[y]), textcoords="offset points", xytext=(5, 5), fontsize=7
                )
    ax.set_xlabel(AXIS_LABELS.get(x, x))
    ax.set_ylabel(AXIS_LABELS.get(y, y))
    if log_x:
        ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ax.legend(fontsize=8, loc="best")
    plain_title(ax, title or "STZ stability map")
    return ax


def save(fig_or_ax, path, dpi=120):
    """Save a figure (or an Axes' figure) to ``path`` atomically (temp name, then rename)."""
    from ..data.writers import atomic_output

    fig = getattr(fig_or_ax, "figure", fig_or_ax)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=str(path).rsplit(".", 1)[-1])
    return path


def use_agg():
    """Draw off-screen with matplotlib's Agg backend (commands write files, never open windows)."""
    import matplotlib

    matplotlib.use("Agg")


def save_and_close(fig, path, dpi=120):
    """:func:`save` the figure to ``path``, then close it (a command draws one figure and exits)."""
    import matplotlib.pyplot as plt

    try:
        return save(fig, path, dpi=dpi)
    finally:
        plt.close(fig)


# --- the paper's figures (stzlab.paper runs; notebooks/ call these) -------------------------
#: colours of the normal stresses [MPa]: blue, green, red for 4, 6, 8 MPa as in Fig 6
PRESSURE_COLORS = {2.0: "tab:gray", 4.0: "tab:blue", 6.0: "tab:green", 8.0: "tab:red"}
IMPOSED_STYLE = {"color": "k", "ls": "--", "lw": 1}
BAND_STYLE = {"color": "gold", "alpha": 0.35}


def pressure_color(p):
    """Colour for normal stress ``p`` [MPa] (PRESSURE_COLORS, else a grey)."""
    return PRESSURE_COLORS.get(float(p), "0.4")


def _time_series(runs, column, ax, ylabel, title, transform=None, log=False):
    ax = _axes(ax)
    for p, run in runs.items():
        y = run.table[column].to_numpy()
        if transform is not None:
            y = transform(y)
        ax.plot(run.table.time, y, color=pressure_color(p), lw=1.2, label=f"p = {p:g} MPa")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(ylabel)
    if log:
        ax.set_yscale("log")
    plain_title(ax, title)
    ax.legend(fontsize=8, loc="best")
    return ax


def friction_time(runs, ax=None, title="Fig. 4: s/p vs time"):
    """Shear stress / normal stress vs time for {p [MPa]: Run} (Fig 4)."""
    return _time_series(runs, "mu", ax, "s/p [–]", title)


def compactivity_time(runs, ax=None, title="Fig. 6: compactivity vs time"):
    """Compactivity chi vs time for {p [MPa]: Run} (Fig 6, top)."""
    return _time_series(runs, "chi", ax, "compactivity χ [–]", title)


def thickness_time(runs, ax=None, title="Fig. 6: layer thickness vs time"):
    """Layer thickness h = h0 + h1 chi [µm] (eq 18) minus its initial value vs time (Fig 6)."""
    return _time_series(
        runs, "layer_thickness", ax, "thickness change h − h(0) [µm]", title, transform=lambda y: y - y[0]
    )


def plastic_rate_time(run, ax=None, title="Fig. 7: plastic shear rate vs time"):
    """Plastic shear rate [1/s] on a log axis with the imposed rate and a tenth of it (Fig 7)."""
    ax = _axes(ax)
    g = run.imposed_rate
    ax.semilogy(
        run.table.time,
        run.table.gdot_pl,
        color=pressure_color(run.normal_stress),
        lw=1.2,
        label=f"model, p = {run.normal_stress:g} MPa",
    )
    ax.axhline(g, label=f"imposed rate {g:g} 1/s", **IMPOSED_STYLE)
    ax.axhline(g / 10, color="0.5", ls=":", lw=1, label="imposed rate / 10")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("plastic shear rate γ̇ᵖˡ [1/s]")
    plain_title(ax, title)
    ax.legend(fontsize=8, loc="lower right")
    return ax


def friction_strain(strain, mu, ax=None, title="", label="STZ model", note=None, marks=None, levels=None):
    """s/p vs accumulated shear strain (Figs 2-3). ``note``: text box (e.g. A, B, L);
    ``marks`` {text: strain}: dotted vertical lines (velocity changes, holds); ``levels``
    {text: s/p}: dashed horizontal lines (steady states)."""
    ax = _axes(ax)
    ax.plot(strain, mu, lw=1.3, label=label)
    for text, x in (marks or {}).items():
        ax.axvline(x, color="0.5", ls=":", lw=1)
        ax.annotate(
            text,
            (x, 0.02),
            xycoords=("data", "axes fraction"),
            rotation=90,
            fontsize=8,
            color="0.3",
            xytext=(3, 0),
            textcoords="offset points",
        )
    for (text, y), color in zip((levels or {}).items(), ("tab:green", "tab:purple", "tab:brown")):
        ax.axhline(y, color=color, ls="--", lw=0.9, label=text)
    if note:
        ax.text(
            0.55,
            0.6,
            note,
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=8,
            bbox={"boxstyle": "round", "fc": "w", "ec": "0.6", "alpha": 0.9},
        )
    ax.set_xlabel("accumulated shear strain γ̇t [–]")
    ax.set_ylabel("s/p [–]")
    plain_title(ax, title)
    ax.legend(fontsize=8, loc="upper right")
    return ax


def stated_band(ax, lo, hi, label, vertical=False):
    """A shaded band [lo, hi] labelled as the paper's *stated* value (not data)."""
    span = ax.axvspan if vertical else ax.axhspan
    span(lo, hi, label=label, zorder=0, **BAND_STYLE)
    return ax


def shear_stress_time(
    run, ax=None, experiment=None, shift=0.0, exp_label="experiment", title="Fig. 5: shear stress, model vs experiment"
):
    """Model shear stress [MPa] vs time; an experiment table (time [s], shear_stress [MPa])
    is overlaid as crosses, shifted by ``shift`` [s] (Fig 5)."""
    ax = _axes(ax)
    ax.plot(
        run.table.time,
        run.table.shear_stress,
        color=pressure_color(run.normal_stress),
        lw=1.3,
        label=f"STZ model ({run.preset}), p = {run.normal_stress:g} MPa",
    )
    if experiment is not None:
        t = experiment.time.to_numpy() + shift
        sel = (t >= run.table.time.iloc[0]) & (t <= run.table.time.iloc[-1])
        step = max(1, int(sel.sum() // 2000))
        ax.plot(
            t[sel][::step],
            experiment.shear_stress.to_numpy()[sel][::step],
            "x",
            ms=3,
            color="k",
            label=f"{exp_label} (shifted {shift:+.1f} s)",
        )
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("shear stress s [MPa]")
    plain_title(ax, title)
    ax.legend(fontsize=8, loc="lower right")
    return ax


def event_values(
    values, ax=None, ylabel=None, title=None, band=None, band_label="", label="model", marker="s", color="tab:red"
):
    """One value per event (e.g. recurrence [s], thickness drop [µm]) vs event number, with
    an optional stated band (lo, hi); call again on the same Axes to add a series."""
    ax = _axes(ax)
    if band is not None:
        stated_band(ax, band[0], band[1], band_label)
    from matplotlib.ticker import MaxNLocator

    ax.plot(np.arange(1, len(values) + 1), values, marker, ls="none", color=color, label=label)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("event number (after the first) [–]")
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if title is not None:
        plain_title(ax, title)
    ax.legend(fontsize=8, loc="best")
    return ax


def recurrence_pressure(
    points, ax=None, experiments=None, band=None, shift=0.2, title="Fig. 8: recurrence interval vs normal stress"
):
    """Recurrence [s] vs normal stress [MPa] (Fig 8): model intervals (open red squares,
    shifted right by ``shift`` MPa as in the paper) and their mean (filled); experiments
    {label: DataFrame(normal_stress, recurrence)} as circles; ``band`` (lo, hi) the stated
    experimental range."""
    ax = _axes(ax)
    if band is not None:
        stated_band(ax, band[0], band[1], "paper's stated experimental range (not data)")
    for i, row in points.reset_index(drop=True).iterrows():
        x = row.normal_stress + shift
        ax.plot(
            np.full(len(row.intervals), x),
            row.intervals,
            "s",
            mfc="none",
            color="tab:red",
            label="model, each interval" if i == 0 else None,
        )
        ax.plot([x], [row["mean"]], "s", color="tab:red", ms=8, label="model, mean" if i == 0 else None)
    for (label, exp), color in zip((experiments or {}).items(), ("tab:blue", "tab:green", "k", "tab:purple")):
        ax.plot(exp.normal_stress, exp.recurrence, "o", mfc="none", color=color, label=label)
    ps = list(points.normal_stress) + [p for e in (experiments or {}).values() for p in e.normal_stress]
    if ps:
        ax.set_xlim(min(ps) - 0.5, max(ps) + shift + 0.5)
    ax.set_xlabel("normal stress p [MPa]")
    ax.set_ylabel("recurrence interval [s]")
    plain_title(ax, title)
    ax.legend(fontsize=8, loc="best")
    return ax


def save_to(fig, directory, name, dpi=110):
    """Save ``fig`` as ``<directory>/<name>.png`` (atomically) when ``directory`` is set; the path or None."""
    if directory is None:
        return None
    import pathlib

    d = pathlib.Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    return save(fig, d / f"{name}.png", dpi=dpi)


def velocity_step_residuals(window, ax=None, title=None):
    """Residuals (data − RSF fit) of one p655 velocity-step window vs time since the step."""
    ax = _axes(ax)
    rsf, t_step = window["rsf"], window["info"]["t_step"]
    step = max(1, len(rsf) // 3000)
    ax.plot(rsf.time[::step] - t_step, (rsf.mu - rsf.mu_model)[::step], ".", ms=1.5, color="0.35")
    ax.axhline(0.0, color="tab:blue", lw=0.8)
    ax.set_xlabel("time since the velocity step [s]")
    ax.set_ylabel("residual μ − μ_RSF [–]")
    plain_title(ax, title or f"p655 RSF residuals: {window['label']}")
    return ax


def velocity_step_fit(window, ax=None, title=None):
    """One p655 velocity-step window: data friction, the RSF fit and the STZ model run under
    the same load-point history, the STZ curve shifted to the data's pre-step mean friction
    (its absolute level differs; the shift is in the legend)."""
    ax = _axes(ax)
    rsf, stz, t_step = window["rsf"], window["stz"], window["info"]["t_step"]
    step = max(1, len(rsf) // 3000)
    ax.plot(rsf.time[::step] - t_step, rsf.mu[::step], ".", ms=1.5, color="0.55", label="p655 data")
    ax.plot(rsf.time - t_step, rsf.mu_model, color="tab:blue", lw=1.3, label="RSF fit")
    pre_data = rsf.mu[rsf.time < t_step].mean()
    st = stz.table
    pre_model = st.mu[st.time < t_step].mean()
    shift = pre_data - pre_model
    ax.plot(st.time - t_step, st.mu + shift, color="tab:red", lw=1.3, label=f"STZ ({stz.preset}), shifted {shift:+.3f}")
    ax.set_xlabel("time since the velocity step [s]")
    ax.set_ylabel("friction μ [–]")
    plain_title(ax, title or f"p655 velocity step: {window['label']}")
    ax.legend(fontsize=8, loc="best")
    return ax


# --- one record: events, RSF fit windows, an STZ fit against it (plot/records.py) -------------
from .records import (  # noqa: E402,F401
    StepPanel,
    catalogue_figure,
    event_histogram,
    event_series,
    event_statistic,
    events_figure,
    model_overlay,
    record_with_events,
    rsf_fit_figure,
    rsf_step,
    rsf_steps_figure,
    rsf_window,
    stz_fit_figure,
)
