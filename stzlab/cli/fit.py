"""``stzlab fit MODEL``: fit a friction model to a reduced lab table.

``stzlab fit rsf FILE``: rate-and-state spring-slider fits of every velocity step of FILE
(columns time [s], lp_disp [µm], mu; ``fitting.rsf_steps``), or of the step(s) in one
window (``--rows/--time``); ``--steps`` lists the steps found. Further models (``stzlab fit stz``)
are siblings: add a parser to ``_MODELS``.
"""

import dataclasses
import json
import math
import pathlib
import sys
import warnings

from ..data.writers import write_text
from ..errors import DataError, FitError
from ..recordmeta import record_meta, with_record_meta
from ._common import FIGURE, JSON, add_input, add_output, add_record_options, read_for_command
from ._plots import add_plot_option, rsf_plot, rsf_steps_plot, stz_checks_plot, stz_plot


def register(sub):
    cmd = sub.add_parser("fit")
    models = cmd.add_subparsers(dest="model", metavar="MODEL")
    for add in _MODELS:
        add(models)
    cmd.set_defaults(func=_no_model)


def _no_model(args):
    raise FitError(
        "choose the model to fit: stzlab fit rsf FILE (every velocity step) or stzlab fit stz FILE "
        "(see stzlab fit rsf --help)"
    )


def _add_rsf(models):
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
    add_plot_option(cmd, "each step zoomed: data, fit, detrended data, values with σ and the residual")
    cmd.set_defaults(func=run_rsf)


def _add_stz(models):
    from ..events import settings as event_settings
    from ..fitting import stz_defaults as defaults

    cmd = models.add_parser(
        "stz",
        help="STZ parameters from a stick-slip stress record",
        description="Fit chosen STZ parameters to a stick-slip record (time [s], shear_stress "
        "[MPa], lp_disp [µm], normal_stress [MPa]): by default the record's late "
        "cycles stacked on their slip onsets (the mean stress-time course of a "
        "cycle, stick and slip) and its catalogue statistics; then the best set is "
        "run at ±15 % of the velocity and ±2 MPa of the normal stress, and its "
        "slips are compared with the record's (docs/rsf.md §6). A fit with fewer "
        f"than {defaults.RESIDUALS_PER_PARAMETER} residuals per parameter gives no standard "
        "errors; with fewer residuals than parameters it is refused.",
    )
    add_input(
        cmd, "file", metavar="FILE", help="record: anything stzlab.data.read accepts, or a stzlab simulate output"
    )
    add_record_options(cmd, file=False)
    cmd.add_argument(
        "--time", metavar="START:END", help="fit this time window of the record [s], inclusive (default: all of it)"
    )
    cmd.add_argument(
        "--vary",
        metavar="NAMES",
        help=f"comma-separated parameters, e.g. mu2,B,p1,r (default: {defaults.default_vary_text()})",
    )
    add_input(
        cmd,
        "--params",
        kind="preset",
        default=defaults.DEFAULT_START,
        metavar="PRESET|FILE",
        help=f"start / fixed values (default {defaults.DEFAULT_START})",
    )
    cmd.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="override; repeatable")
    add_stz_fit_options(cmd)
    event_settings.add_arguments(cmd)  # the detector's options, as stzlab events: one catalogue
    cmd.add_argument(
        "--emcee",
        type=int,
        default=None,
        metavar="STEPS",
        help="also sample the posterior with lmfit's emcee method, STEPS per walker (needs emcee; "
        "4 walkers per parameter, 30 %% burnt)",
    )
    cmd.add_argument(
        "--json", action="store_true", help="print the result as JSON (docs/rsf.md §6) instead of the text report"
    )
    add_output(cmd, "--out", suffixes=JSON, metavar="BEST.json", help="write the best parameter set as a preset file")
    add_plot_option(cmd, "the record and the fitted model aligned, with per-event statistics")
    add_output(
        cmd,
        "--plot-checks",
        suffixes=FIGURE,
        metavar="FIG.png",
        help="also draw the stacked cycles of record and model and the out-of-sample runs into this figure",
    )
    cmd.set_defaults(func=run_stz)


def add_stz_fit_options(cmd):
    """--objective, --max-nfev and --jobs of an STZ fit (``fit stz`` and ``report``)."""
    from ..fitting.stz_defaults import OBJECTIVES

    cmd.add_argument(
        "--objective",
        default=OBJECTIVES[0],
        choices=OBJECTIVES,
        help=f"what is fitted (default {OBJECTIVES[0]}: stacked cycles and catalogue statistics; events: "
        "the statistics alone; pointwise: the stress at the record's times)",
    )
    cmd.add_argument(
        "--max-nfev",
        type=int,
        default=200,
        metavar="N",
        help="least-squares budget per start (a fit that does not converge within it is an error, exit 2)",
    )
    cmd.add_argument("--jobs", type=int, default=2, metavar="N", help="processes of the fit (default 2)")


_MODELS = (_add_rsf, _add_stz)


def run_stz(args):
    from ..explore.progress import progress
    from ..fitting.stz import fit_stz
    from ..model.params import load_params, parse_assignments

    check_stz_options(args)
    base = load_params(args.params, parse_assignments(args.param))
    vary = None
    if args.vary is not None:
        vary = [v.strip() for v in args.vary.split(",") if v.strip()]
        if not vary:
            raise FitError("--vary: name at least one parameter (or leave --vary out for the default set)")
    out = pathlib.Path(args.out) if args.out else None
    table = read_stz_record(args)
    given = getattr(args, "normal_stress", None) is not None
    missing = [c for c in ("time", "shear_stress", "lp_disp") + (() if given else ("normal_stress",)) if c not in table]
    if missing:
        raise DataError(f"{args.file}: missing column(s) {', '.join(missing)} needed for an STZ fit")
    try:
        result = fit_stz(
            table,
            base,
            vary,
            normal_stress=getattr(args, "normal_stress", None),
            objective=args.objective,
            max_nfev=args.max_nfev,
            jobs=args.jobs,
            say=_say,
            bar=progress,
            emcee_steps=args.emcee,
            detector=detector_of(args),
            progress=progress_line(),
        )
    except FitError as exc:  # say which record
        raise FitError(f"{args.file}: {exc}") from None
    if not result.success:
        raise FitError(_unconverged(f"{args.file}: the STZ fit ({args.objective})", result.nfev, result.message))
    for doubt in result.doubts():  # converged, but not to a set that reproduces the record
        warnings.warn(f"{args.file}: {doubt}", stacklevel=1)
    if out is not None:
        from ..data.writers import write_json

        write_json(result.details.params.to_dict(), out)
    if args.plot:
        stz_plot(table, result, args.plot)
    if args.plot_checks:
        stz_checks_plot(table, result, args.plot_checks, detector_of(args), getattr(args, "normal_stress", None))
    if args.json:
        json.dump(result.to_json(), sys.stdout, indent=2, default=float)
        print()
    else:
        print(result.report())
    return 0


def check_stz_options(args):
    """FitError for a bad --max-nfev, --jobs or --emcee, and for bad detector options."""
    _check_budget(args.max_nfev)
    if args.jobs < 1:
        raise FitError(f"--jobs {args.jobs}: need at least 1 process")
    if getattr(args, "emcee", None) is not None and args.emcee < 10:
        raise FitError(f"--emcee {args.emcee}: give at least 10 steps per walker")
    detector_of(args)


def detector_of(args):
    """The DetectorSettings of the detector options (as ``stzlab events``); ParameterError
    naming a bad setting."""
    from ..events import settings as event_settings

    return event_settings.from_args(args)


def progress_line():
    """Where a long fit's progress lines go: stderr when it is not a terminal (a terminal
    has the stage lines and bars of :func:`_say`), else nowhere."""
    if sys.stderr.isatty():
        return None
    return lambda line: print(line, file=sys.stderr, flush=True)


def _say(line):
    """One progress line per fit stage on stderr, only when stderr is a terminal (as the
    progress bars of stzlab.explore.progress); a log or pipe gets :func:`progress_line`."""
    if sys.stderr.isatty():
        print(line, file=sys.stderr, flush=True)


def _check_budget(max_nfev):
    if max_nfev is not None and max_nfev < 1:
        raise FitError(f"--max-nfev {max_nfev}: the evaluation budget must be >= 1")


def _unconverged(what, nfev, message):
    """The one message (exit 2, nothing written) of a fit that did not converge, for every model."""
    return f"{what} did not converge after {nfev} evaluations ({message}); raise --max-nfev or start closer"


def _range(text, kind, option):
    start, sep, end = (text or "").partition(":")
    if not sep:
        raise FitError(f"{option} {text!r}: expected START:END, e.g. {option} 1000:5000")
    try:
        lo, hi = (None if not s.strip() else kind(s) for s in (start, end))
    except ValueError:
        raise FitError(f"{option} {text!r}: START and END must be {'integers' if kind is int else 'numbers'}") from None
    if any(v is not None and not math.isfinite(v) for v in (lo, hi)):
        raise FitError(f"{option} {text!r}: START and END must be finite")
    if lo is not None and hi is not None and not lo < hi:
        raise FitError(f"{option} {text}: the range is {'empty' if lo == hi else 'reversed'}; give START < END")
    return lo, hi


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
STZ_COLUMNS = ("time", "shear_stress", "lp_disp")


def read_stz_record(args):
    """The record of ``fit stz``: read as every reading command reads (``--format``,
    ``--columns``, ``--normal-stress``, plausibility warnings), cut to ``--time START:END``."""
    lo, hi = _range(args.time, float, "--time") if args.time is not None else (None, None)
    table = read_for_command(args.file, args, require=STZ_COLUMNS, command="fit stz", defer=True)
    if args.time is None:
        return table
    t = table["time"].to_numpy(dtype=float)
    keep = (t >= (-math.inf if lo is None else lo)) & (t <= (math.inf if hi is None else hi))
    if keep.sum() < 10:
        raise FitError(
            f"{args.file}: --time {args.time} keeps {int(keep.sum())} rows of {len(t)} "
            f"(time {t[0]:g}..{t[-1]:g} s); a fit needs at least 10"
        )
    return with_record_meta(table[keep].reset_index(drop=True), record_meta(table))


def run_rsf(args):
    from ..model.rsf import LAWS

    if args.law not in LAWS:
        raise FitError(f"unknown law {args.law!r}; use one of {', '.join(LAWS)}")
    k = _stiffness(args.stiffness)
    _check_budget(args.max_nfev)
    if args.emcee is not None and args.emcee < 10:
        raise FitError(f"--emcee {args.emcee}: give at least 10 steps per walker")
    if args.trend and args.detrend not in (None, "fit"):
        raise FitError(f"--trend is --detrend fit; drop one of --trend and --detrend {args.detrend}")
    detrend = "fit" if args.trend else args.detrend
    rows = _range(args.rows, int, "--rows") if args.rows else None
    time = _range(args.time, float, "--time") if args.time else None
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
        for line in failed + ([f.sign_words()] if f.sign_words() else []) + ([f.k_note] if f.k_note else []):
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
            raise FitError(_unconverged(f"{window.label}: the {args.law}-law fit", result.nfev, result.message))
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
