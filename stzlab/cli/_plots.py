"""``--plot FIG.png`` of ``stzlab events``, ``fit rsf`` and ``fit stz``: the option (an output
under the output policy, ``_common.add_output``) and the picture each draws (``stzlab.plot``,
Agg backend, written atomically with the command's other outputs)."""

import pathlib
import textwrap

import numpy as np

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


def rsf_steps_plot(fits, path):
    """Each fitted step zoomed (``plot.rsf_steps_figure`` of :func:`step_panels`) and, when the
    fits carry an emcee posterior and corner is installed, a corner plot beside ``path``
    (``<stem>-corner-<step><suffix>``)."""
    from .. import plot

    plot.use_agg()
    _save(plot.rsf_steps_figure(step_panels(fits)), path)
    for f in fits:
        if f.posterior and "chain" in f.posterior:
            _corner(f, path)


def step_panels(fits):
    """A ``plot.StepPanel`` per fitted step: zoomed from ZOOM_DC[0] Dc before the step (or the
    last quarter of the pre-step window, if longer, but not longer than the post-step window) to ZOOM_DC[1] Dc after it (or the
    first quarter of the post-step window, whichever is longer), the
    values as ``fitting.rsf_report.value_lines`` writes them."""
    from .. import plot
    from ..fitting.rsf_report import value_lines

    panels = []
    for f in fits:
        if f.result is None:
            continue
        curve = f.result.curves()[0]
        x, t = curve["lp_disp"].to_numpy(float), curve["time"].to_numpy(float)
        x_step = float(np.interp(f.step.t_step, t, x))
        v = np.where(t < f.step.t_step, f.step.v_before, f.step.v_after)
        curve["lp_nominal"] = x_step + v * (t - f.step.t_step)
        dc = max(f.result.values["Dc"], f.result.values.get("Dc2", 0.0))
        before = max(ZOOM_DC[0] * dc, min(0.25 * (f.pre_lp[1] - f.pre_lp[0]), x[-1] - x_step))
        lo = max(x[0], x_step - before)
        hi = min(x[-1], max(x_step + ZOOM_DC[1] * dc, x_step + 0.25 * (x[-1] - x_step)))
        title = (
            f"step {f.step.number}: {f.step.v_before:.3g} → {f.step.v_after:.3g} µm/s at {f.step.t_step:.6g} s, "
            f"{f.law} law, detrend {f.routes[0].detrend}"
        )
        doubts = f.doubts()
        if doubts:  # the title says there is a doubt, the notes beside the values say which
            title += f"\nDOUBT: {doubts[0]}" + (f" (+{len(doubts) - 1} more)" if len(doubts) > 1 else "")
        notes = [line for d in (f.sign_words(), *doubts) if d for line in textwrap.wrap(f"! {d}", 48)]
        panels.append(
            plot.StepPanel(curve, x_step, (lo, hi), f.pre_lp, f.routes[0].trend, tuple(value_lines(f) + notes), title)
        )
    return panels


#: zoom of a step panel: Dc before and after the step
ZOOM_DC = (5.0, 15.0)


def _corner(fit, path):
    """A corner plot of the step's posterior chain, when the corner package is installed."""
    try:
        import corner
    except ImportError:
        return
    import pandas as pd

    chain = pd.DataFrame(fit.posterior["chain"])
    p = pathlib.Path(path)
    fig = corner.corner(chain.to_numpy(), labels=list(chain.columns))
    _save(fig, p.with_name(f"{p.stem}-corner-{fit.step.number}{p.suffix}"))


def stz_plot(table, result, path):
    """The record and the fitted model aligned on the first late event, with the per-event
    statistics of both and the record's bands (``fitting.overlay``, ``plot.stz_fit_figure``)."""
    from .. import plot
    from ..fitting.overlay import overlay

    plot.use_agg()
    ov = overlay(table, result.details.params)
    fitted = ", ".join(f"{k} = {result.values[k]:.4g}" for k in result.json_names)
    _save(
        plot.stz_fit_figure(
            ov.record,
            ov.model,
            ov.record_events,
            ov.model_events,
            ov.bands,
            ov.shift,
            title=f"STZ fit ({fitted}) at {ov.velocity:.3g} µm/s, {ov.normal_stress:.3g} MPa",
        ),
        path,
    )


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
    _save(
        stz_checks_figure(
            cyc.record,
            cyc.stderr,
            cyc.model,
            result.details.out_of_sample,
            fitted,
            title="STZ fit: stacked cycles and the best set out of sample",
        ),
        path,
    )
