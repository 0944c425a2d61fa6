"""``--plot FIG.png`` of ``stzlab events``, ``fit rsf`` and ``fit stz``: the option (an output
under the output policy, ``_common.add_output``) and the picture each draws (``stzlab.plot``,
Agg backend, written atomically with the command's other outputs)."""

from ._common import FIGURE, add_output


def add_plot_option(parser, what):
    """``--plot FIG.png``: a figure file (PNG, PDF, SVG, ...) showing ``what``."""
    add_output(parser, "--plot", suffixes=FIGURE, metavar="FIG.png", help=f"also draw {what} into this figure file")


def _save(fig, path):
    from .. import plot

    plot.save_and_close(fig, path)


def events_plot(args, catalogue, table=None):
    """The record with each event marked and the recurrence and drop histograms
    (``plot.events_figure``); the record is read again (whole) when the streamed
    detector did not keep it."""
    from .. import data, plot
    from ..data import plausible

    if table is None:
        table = data.read(args.files[0], format=args.format, columns=args.columns, require=("time", "shear_stress"))
        if args.normal_stress is not None:
            table = plausible.with_normal_stress(table, args.normal_stress)
    plot.use_agg()
    _save(plot.events_figure(table, catalogue, title=f"{args.files[0]}: {len(catalogue)} slip event(s)"), args.plot)


def rsf_plot(result, path):
    """Data, fit and residual of every window vs load-point displacement (``plot.rsf_fit_figure``)."""
    from .. import plot

    plot.use_agg()
    titles = [f"{w.label} ({result.details.law} law)" for w in result.details.windows]
    _save(plot.rsf_fit_figure(result.curves(), titles=titles), path)


def stz_plot(table, result, path):
    """The record and the fitted model aligned on the first late event, with the per-event
    statistics of both and the record's bands (``fitting.overlay``, ``plot.stz_fit_figure``)."""
    from .. import plot
    from ..fitting.overlay import overlay

    plot.use_agg()
    ov = overlay(table, result.details.params)
    fitted = ", ".join(f"{k} = {result.values[k]:.4g}" for k in result.json_names)
    _save(plot.stz_fit_figure(ov.record, ov.model, ov.record_events, ov.model_events, ov.bands, ov.shift,
                              title=f"STZ fit ({fitted}) at {ov.velocity:.3g} µm/s, {ov.normal_stress:.3g} MPa"), path)


def stz_checks_plot(table, result, path, detector=None, normal_stress=None):
    """The stacked cycles of the record and the fitted model and the out-of-sample runs
    (``fitting.overlay.cycle_overlay``, ``plot.stz_checks.stz_checks_figure``)."""
    from .. import plot
    from ..fitting.overlay import cycle_overlay
    from ..plot.stz_checks import stz_checks_figure

    plot.use_agg()
    cyc = cycle_overlay(table, result.details.params, detector, normal_stress)
    load = result.details.loading
    fitted = dict(cyc.fitted, label=f"fitted ({load['velocity']:.3g} µm/s, {load['normal_stress']:.3g} MPa)")
    _save(stz_checks_figure(cyc.record, cyc.stderr, cyc.model, result.details.out_of_sample, fitted,
                            title="STZ fit: stacked cycles and the best set out of sample"), path)
