"""Pictures of an STZ fit's checks (``fitting.stz_checks``, ``fitting.stz_waveform``): the
stacked cycle of the record (mean ± standard error) and of the fitted model on one grid,
and the out-of-sample runs (regime and friction range at each loading). What ``stzlab fit
stz --plot-checks`` and ``stzlab report`` draw."""

REGIME_COLOURS = {"stick-slip": "tab:red", "steady sliding": "tab:blue", "solver failed": "black"}


def stacked_cycle(record, stderr, model, ax=None):
    """The record's stacked cycle (CycleStack: tau [s], mean [MPa]) with its standard-error
    band ``stderr`` [MPa], and the model's (None: not drawn)."""
    from . import _axes

    ax = _axes(ax)
    ax.fill_between(record.tau, record.mean - stderr, record.mean + stderr, color="0.8", label="record ± s.e.")
    ax.plot(record.tau, record.mean, color="k", lw=1.2, label=f"record, {record.n} cycles")
    if model is not None:
        ax.plot(model.tau, model.mean, color="tab:red", lw=1.2, ls="--", label=f"model, {model.n} cycles")
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("time since slip onset [s]")
    ax.set_ylabel("shear stress [MPa]")
    ax.legend(fontsize=8)
    return ax


def out_of_sample(runs, fitted, ax=None):
    """Friction range [-] of each out-of-sample run ({label, regime, mu_min, mu_max}) and of
    the fitted loading ``fitted`` (same keys), coloured by regime."""
    from . import _axes

    ax = _axes(ax)
    rows = [fitted] + list(runs)
    for i, r in enumerate(rows):
        colour = REGIME_COLOURS.get(r["regime"], "0.5")
        if r["mu_min"] is not None:
            ax.plot([i, i], [r["mu_min"], r["mu_max"]], color=colour, lw=6, solid_capstyle="butt")
        rec = "" if r.get("recurrence") is None else f"\n{r['recurrence']:.3g} s"
        ax.annotate(
            f"{r['regime']}{rec}",
            (i, r["mu_max"] if r["mu_max"] is not None else 0.0),
            textcoords="offset points",
            xytext=(0, 4),
            ha="center",
            fontsize=7,
        )
    ax.set_xticks(range(len(rows)), [r["label"] for r in rows], rotation=20, fontsize=8)
    ax.set_ylabel("friction range [-]")
    ax.axhspan(0.0, 1.0, color="0.95", zorder=-1)
    return ax


def stz_checks_figure(record, stderr, model, runs, fitted, title=None):
    """A figure: :func:`stacked_cycle` beside :func:`out_of_sample`."""
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5), constrained_layout=True)
    stacked_cycle(record, stderr, model, ax=a)
    out_of_sample(runs, fitted, ax=b)
    if title:
        fig.suptitle(title)
    return fig
