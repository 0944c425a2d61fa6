"""``stzlab fit rsf FILE``: rate-and-state spring-slider fits of every velocity step of FILE
(columns time [s], lp_disp [µm], mu; ``fitting.rsf_steps``), or of the step(s) in one
window (``--rows/--time``); ``--steps`` lists the steps found."""

import dataclasses
import json
import math
import pathlib
import sys
import warnings

from ..data.writers import write_text
from ..errors import FitError
from ._common import add_input, add_output, add_record_options, read_for_command
from ._fit_common import check_budget, fit_range, unconverged
from ._plots import add_plot_option, rsf_plot, rsf_steps_plot


def add_rsf(models):
    cmd = models.add_parser(
        "rsf",
        help="rate-and-state friction (aging, slip or PRZ law)",
        description="Fit a, b, Dc (and k) of a rate-and-state spring-slider to every velocity "
        "step of a reduced table (time [s], lp_disp [µm], mu), or to the step(s) in "
        "one window (--rows/--time); a − b with its uncertainty over detrend choices.",
    )
    add_input(cmd, "file", metavar="FILE", help="reduced table (CSV/Parquet) with columns time, lp_disp, mu")
    add_record_options(cmd, file=False)
    cmd.add_argument("--law", default="aging", help="state evolution law: aging, slip or prz (default aging)")
    cmd.add_argument(
        "--stiffness",
        default="fit",
        metavar="K|fit",
        help="machine stiffness k [1/µm] held fixed, or 'fit' to fit it (default)",
    )
    window = cmd.add_mutually_exclusive_group()
    window.add_argument("--rows", metavar="START:END", help="fit one window: rows of FILE from 0, END exclusive")
    window.add_argument("--time", metavar="START:END", help="fit one window: time [s], inclusive")
    window.add_argument("--steps", action="store_true", help="list the velocity steps found, without fitting")
    cmd.add_argument(
        "--velocities",
        metavar="V1,V2,...",
        help="load-point velocities [µm/s] of the pieces of a window (default: detected from lp_disp)",
    )
    cmd.add_argument(
        "--detrend",
        choices=("pre", "none", "fit"),
        default=None,
        help="the reported route: pre = a line in slip fitted before the step, none, fit = a trend "
        "fitted with the step (default for the steps found: pre when the pre-step trend persists "
        "after the step, else no trend on the stretch next to the step; none when the record "
        "cannot decide (docs/rsf.md §5) and for a window; "
        "the other routes give the spread)",
    )
    cmd.add_argument("--trend", action="store_true", help="same as --detrend fit")
    cmd.add_argument(
        "--max-nfev",
        type=int,
        default=None,
        metavar="N",
        help="model evaluation budget (a fit that does not converge within it is an error, exit 2)",
    )
    cmd.add_argument(
        "--emcee",
        type=int,
        default=None,
        metavar="STEPS",
        help="also sample the posterior of each step's reported fit with lmfit's emcee method, STEPS "
        "per walker (needs emcee; a corner plot beside --plot when corner is installed)",
    )
    cmd.add_argument("--json", action="store_true", help="print the result as JSON instead of the text report")
    add_output(cmd, "--report", metavar="PATH", help="also write the text report to PATH")
    add_plot_option(
        cmd,
        "each step zoomed: data, fit, detrended data (when a trend is removed), values with σ, doubts and the residual",
    )
    cmd.set_defaults(func=run_rsf)


def _stiffness(text):
    if text.strip().lower() == "fit":
        return None
    try:
        k = float(text)
    except ValueError:
        raise FitError(f"--stiffness {text!r}: expected a stiffness in 1/µm (e.g. 1.6e-3) or 'fit'") from None
    if not (k > 0 and math.isfinite(k)):
        raise FitError(f"--stiffness {text!r}: the stiffness must be > 0 (1/µm)")
    return k


def _velocities(text):
    if text is None:
        return None
    try:
        v = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise FitError(f"--velocities {text!r}: expected comma-separated velocities in µm/s, e.g. 2.2,22") from None
    return v


#: what each fit reads from its record (a missing shear stress or friction is derived from
#: the other two: ``stzlab.data.meta.derive_shear_stress``)
RSF_COLUMNS = ("time", "lp_disp", "mu")


def run_rsf(args):
    from ..model.rsf import LAWS

    if args.law not in LAWS:
        raise FitError(f"unknown law {args.law!r}; use one of {', '.join(LAWS)}")
    k = _stiffness(args.stiffness)
    check_budget(args.max_nfev)
    if args.emcee is not None and args.emcee < 10:
        raise FitError(f"--emcee {args.emcee}: give at least 10 steps per walker")
    if args.trend and args.detrend not in (None, "fit"):
        raise FitError(f"--trend is --detrend fit; drop one of --trend and --detrend {args.detrend}")
    detrend = "fit" if args.trend else args.detrend
    rows = fit_range(args.rows, int, "--rows") if args.rows else None
    time = fit_range(args.time, float, "--time") if args.time else None
    if (rows or time) is None and args.velocities:
        raise FitError("--velocities applies to one window: give --rows or --time too")
    report_path = pathlib.Path(args.report) if args.report else None
    table = read_for_command(args.file, args, require=RSF_COLUMNS, command="fit rsf", defer=True)
    if args.steps:
        return _rsf_list(table, args)
    if rows is None and time is None:
        fits = _rsf_steps(table, args, k, detrend or "auto")
    else:
        fits = _rsf_window(table, args, k, detrend or "none", rows, time)
        if not isinstance(fits, list):  # several changes in one window: one fit without routes
            return _rsf_print(
                fits,
                fits.report(),
                fits.to_json(extra=("trend",) if args.trend else ()),
                args,
                report_path,
                plot=lambda path: rsf_plot(fits, path),
            )
    from ..fitting.rsf_report import step_notes, steps_report

    for f in fits:
        failed = [f"not fitted: {f.routes[0].note}"] if f.result is None else []
        notes = failed + ([f.sign_words()] if f.sign_words() else []) + ([f.k_note] if f.k_note else [])
        for line in notes + f.doubts():  # one line per plausibility doubt (fitting.rsf_plausible)
            warnings.warn(f"{args.file}: step {f.step.number}: {line}", stacklevel=1)
    doc = {"law": args.law, "steps": [f.to_json() for f in fits]}
    text = steps_report(fits, args.law)
    if rows is not None or time is not None:  # one window: lmfit's report, then the step's notes
        doc = {**doc["steps"][0], "law": args.law}
        text = "\n".join([fits[0].result.report(), *step_notes(fits[0])])
    return _rsf_print(fits, text, doc, args, report_path, plot=lambda path: rsf_steps_plot(fits, path))


def _rsf_list(table, args):
    from ..fitting.rsf_report import steps_list
    from ..fitting.steps import find_steps

    steps = find_steps(table)
    if args.json:
        json.dump({"steps": [dataclasses.asdict(s) for s in steps]}, sys.stdout, indent=2)
        print()
    else:
        print(steps_list(steps))
    return 0


def _rsf_steps(table, args, k, detrend):
    """Every step of the record fitted (``fitting.rsf_steps.fit_steps``); exit 2 without one."""
    from ..fitting.rsf_steps import fit_steps

    fits = fit_steps(
        table,
        law=args.law,
        stiffness=k,
        max_nfev=args.max_nfev,
        source=str(args.file),
        emcee_steps=args.emcee,
        detrend=detrend,
    )
    if not fits:
        raise FitError(
            f"{args.file}: no velocity step found (the load-point velocity never changes between two "
            "loading rates); give a window with --rows/--time and --velocities"
        )
    if all(f.result is None for f in fits):
        raise FitError(
            f"{args.file}: no step could be fitted: "
            + "; ".join(f"step {f.step.number}: {f.routes[0].note}" for f in fits)
        )
    return fits


def _rsf_window(table, args, k, detrend, rows, time):
    """The one window the user chose: a list of one StepFit (its routes on the window as given),
    or a FitResult when it holds several velocity changes."""
    from ..fitting import rsf as fit
    from ..fitting.rsf_misfit import slip_onsets
    from ..fitting.rsf_steps import fit_step
    from ..fitting.steps import window_step

    sub, step = window_step(table, rows=rows, time=time, velocities=_velocities(args.velocities), source=str(args.file))
    if sub is None:
        window = step
        trend = detrend == "fit"
        if k is None:  # several starts, the a-k-Dc valley has several minima (docs/rsf.md §5)
            result = fit.fit_rsf_free_k([window], law=args.law, trend=trend, max_nfev=args.max_nfev)
        else:
            result = fit.fit_rsf([window], law=args.law, stiffness=k, trend=trend, max_nfev=args.max_nfev)
        if not result.success:
            raise FitError(unconverged(f"{window.label}: the {args.law}-law fit", result.nfev, result.message))
        for doubt in result.doubts():  # converged, but not to values the window determines
            warnings.warn(f"{window.label}: {doubt}", stacklevel=1)
        return result
    f = fit_step(
        sub,
        step,
        law=args.law,
        stiffness=k,
        max_nfev=args.max_nfev,
        source=str(args.file),
        emcee_steps=args.emcee,
        detrend=detrend,
        rule=False,
        fit_rows=None,
        onsets=slip_onsets(table),  # the record's events, by the record's own thresholds
    )
    if f.result is None:
        raise FitError(f"{args.file} (window): the {args.law}-law fit {f.routes[0].note}")
    for doubt in f.result.doubts():
        warnings.warn(f"{args.file}: {doubt}", stacklevel=1)
    return [f]


def _rsf_print(fits, text, doc, args, report_path, plot):
    """Write the report and the figure (both only after every fit), then print text or JSON."""
    if report_path is not None:
        write_text(text + "\n", report_path)
    if args.plot:
        plot(args.plot)
    if args.json:
        json.dump(_finite(doc), sys.stdout, indent=2, default=float, allow_nan=False)
        print()
    else:
        print(text)
    return 0


def _finite(value):
    """``value`` with every NaN and infinity (no JSON spelling) as None, in nested dicts and lists."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
