"""``stzlab fit stz FILE``: fit the STZ model (``fitting.stz``) to a lab record with a shear
stress [MPa] and a load-point displacement [µm], cut to ``--time START:END`` [s]."""

import json
import math
import pathlib
import sys
import warnings

from ..errors import DataError, FitError
from ..recordmeta import record_meta, with_record_meta
from ._common import FIGURE, JSON, add_input, add_output, add_record_options, read_for_command
from ._fit_common import check_budget, fit_range, unconverged
from ._plots import add_plot_option, stz_checks_plot, stz_plot


def add_stz(models):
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
        "errors; with fewer residuals than parameters it is refused. A record whose load-point "
        "velocity changes (or, with --segment-by normal_stress, whose normal stress steps) is "
        "split into its loadings and fitted jointly by one set.",
    )
    add_input(
        cmd, "file", metavar="FILE", help="record: anything stzlab.data.read accepts, or a stzlab simulate output"
    )
    add_record_options(cmd, file=False)
    cmd.add_argument(
        "--time", metavar="START:END", help="fit this time window of the record [s], inclusive (default: all of it)"
    )
    cmd.add_argument(
        "--segment-by",
        metavar="COLUMN",
        choices=("normal_stress",),
        help="also split the record at the steps of this column (normal_stress; as stzlab events): "
        "one set fitted jointly to every plateau, each after its first median recurrence (the "
        "record is always split where its load-point velocity changes)",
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
    from ..fitting import stz_defaults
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
        default=stz_defaults.DEFAULT_MAX_NFEV,
        metavar="N",
        help=stz_defaults.budget_text(),
    )
    cmd.add_argument("--jobs", type=int, default=2, metavar="N", help="processes of the fit (default 2)")


def run_stz(args):
    from ..explore.progress import progress
    from ..fitting.stz import fit_stz
    from ..fitting.stz_segments import reference_rows
    from ..model.presets import load_params, parse_assignments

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
            say=say,
            bar=progress,
            emcee_steps=args.emcee,
            detector=detector_of(args),
            progress=progress_line(),
            segment_by=args.segment_by,
            note=lambda line: print(line, file=sys.stderr, flush=True),
        )
    except FitError as exc:  # say which record
        raise FitError(f"{args.file}: {exc}") from None
    if not result.success:
        raise FitError(unconverged(f"{args.file}: the STZ fit ({args.objective})", result.nfev, result.message))
    for doubt in result.doubts():  # converged, but not to a set that reproduces the record
        warnings.warn(f"{args.file}: {doubt}", stacklevel=1)
    if out is not None:
        from ..data.writers import write_json

        write_json(result.details.params.to_dict(), out)
    drawn = reference_rows(table, result)  # a joint fit draws its reference segment
    if args.plot:
        stz_plot(drawn, result, args.plot)
    if args.plot_checks:
        stz_checks_plot(drawn, result, args.plot_checks, detector_of(args), getattr(args, "normal_stress", None))
    if args.json:
        json.dump(result.to_json(), sys.stdout, indent=2, default=float)
        print()
    else:
        print(result.report())
    return 0


def check_stz_options(args):
    """FitError for a bad --max-nfev, --jobs or --emcee, and for bad detector options."""
    check_budget(args.max_nfev)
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
    has the stage lines and bars of :func:`say`), else nowhere."""
    if sys.stderr.isatty():
        return None
    return lambda line: print(line, file=sys.stderr, flush=True)


STZ_COLUMNS = ("time", "shear_stress", "lp_disp")


def read_stz_record(args):
    """The record of ``fit stz``: read as every reading command reads (``--format``,
    ``--columns``, ``--normal-stress``, plausibility warnings), cut to ``--time START:END``."""
    lo, hi = fit_range(args.time, float, "--time") if args.time is not None else (None, None)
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


def say(line):
    """One progress line per fit stage on stderr, only when stderr is a terminal (as the
    progress bars of stzlab.explore.progress); a log or pipe gets :func:`progress_line`."""
    if sys.stderr.isatty():
        print(line, file=sys.stderr, flush=True)
