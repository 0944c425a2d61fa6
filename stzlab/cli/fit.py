"""``stzlab fit MODEL``: fit a friction model to a reduced lab table.

``stzlab fit rsf FILE``: rate-and-state spring-slider fit of the velocity step(s) in a
window of FILE (columns time [s], lp_disp [µm], mu). Further models (``stzlab fit stz``)
are siblings: add a parser to ``_MODELS``.
"""

import json
import math
import pathlib
import sys
import warnings

from ..errors import DataError, FitError
from ..data.writers import write_text
from ._common import JSON, add_input, add_output, add_record_options, read_for_command
from ._plots import add_plot_option, rsf_plot, stz_plot


def register(sub):
    cmd = sub.add_parser("fit")
    models = cmd.add_subparsers(dest="model", metavar="MODEL")
    for add in _MODELS:
        add(models)
    cmd.set_defaults(func=_no_model)


def _no_model(args):
    raise FitError("choose the model to fit: stzlab fit rsf FILE --stiffness K|fit --rows START:END "
                   "(see stzlab fit rsf --help)")


def _add_rsf(models):
    cmd = models.add_parser("rsf", help="rate-and-state friction (aging, slip or PRZ law)",
                            description="Fit a, b, Dc (and k) of a rate-and-state spring-slider to the velocity "
                                        "step(s) in a window of a reduced table (time [s], lp_disp [µm], mu).")
    add_input(cmd, "file", metavar="FILE", help="reduced table (CSV/Parquet) with columns time, lp_disp, mu")
    add_record_options(cmd, file=False)
    cmd.add_argument("--law", default="aging", help="state evolution law: aging, slip or prz (default aging)")
    cmd.add_argument("--stiffness", required=True, metavar="K|fit",
                     help="machine stiffness k [1/µm] held fixed, or 'fit' to fit it")
    window = cmd.add_mutually_exclusive_group(required=True)
    window.add_argument("--rows", metavar="START:END", help="rows of FILE counted from 0, END exclusive")
    window.add_argument("--time", metavar="START:END", help="time window [s], inclusive")
    cmd.add_argument("--velocities", metavar="V1,V2,...",
                     help="load-point velocities [µm/s] of the pieces (default: detected from lp_disp)")
    cmd.add_argument("--trend", action="store_true", help="also fit a linear trend in lp_disp [1/µm]")
    cmd.add_argument("--max-nfev", type=int, default=None, metavar="N",
                     help="model evaluation budget (a fit that does not converge within it is an error, exit 2)")
    cmd.add_argument("--json", action="store_true", help="print the result as JSON instead of the text report")
    add_output(cmd, "--report", metavar="PATH", help="also write the text report to PATH")
    add_plot_option(cmd, "data, fit and residual of the window vs load-point displacement")
    cmd.set_defaults(func=run_rsf)


def _add_stz(models):
    cmd = models.add_parser("stz", help="STZ parameters from a stick-slip stress record",
                            description="Fit chosen STZ parameters to a stick-slip record (time [s], shear_stress "
                                        "[MPa], lp_disp [µm], normal_stress [MPa]) by event statistics (recurrence, "
                                        "peak and trough friction, thickness drop) and/or pointwise after aligning "
                                        "the first event.")
    add_input(cmd, "file", metavar="FILE", help="record: anything stzlab.data.read accepts, or a stzlab simulate output")
    add_record_options(cmd, file=False)
    cmd.add_argument("--time", metavar="START:END", help="fit this time window of the record [s], inclusive "
                                                         "(default: all of it)")
    cmd.add_argument("--vary", metavar="NAMES",
                     help="comma-separated parameters, e.g. mu2,B,p1,r (default: mu1,mu2,G0,r0, plus B when the "
                          "record has a thickness column: Table 1's B class plus r0; r stays fixed)")
    add_input(cmd, "--params", kind="preset", default="table1", metavar="PRESET|FILE", help="start / fixed values (default table1)")
    cmd.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="override; repeatable")
    cmd.add_argument("--objective", default="events", choices=("events", "pointwise", "both"))
    cmd.add_argument("--max-nfev", type=int, default=200, metavar="N",
                     help="model evaluation budget per stage (a fit that does not converge within it is an error, exit 2)")
    cmd.add_argument("--jobs", type=int, default=2, metavar="N", help="processes of the global stage (default 2)")
    cmd.add_argument("--emcee", type=int, default=None, metavar="STEPS",
                     help="also sample the posterior with lmfit's emcee method, STEPS per walker (needs emcee; "
                          "events objective; 4 walkers per parameter, 30 %% burnt)")
    cmd.add_argument("--json", action="store_true", help="print the result as JSON (docs/rsf.md §6) instead of the text report")
    add_output(cmd, "--out", suffixes=JSON, metavar="BEST.json", help="write the best parameter set as a preset file")
    add_plot_option(cmd, "the record and the fitted model aligned, with per-event statistics")
    cmd.set_defaults(func=run_stz)


_MODELS = (_add_rsf, _add_stz)


def run_stz(args):
    from ..fitting.stz import fit_stz
    from ..explore.progress import progress
    from ..model.params import load_params, parse_assignments

    _check_budget(args.max_nfev)
    if args.jobs < 1:
        raise FitError(f"--jobs {args.jobs}: need at least 1 process")
    if args.emcee is not None and args.emcee < 10:
        raise FitError(f"--emcee {args.emcee}: give at least 10 steps per walker")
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
        result = fit_stz(table, base, vary, normal_stress=getattr(args, "normal_stress", None),
                         objective=args.objective, max_nfev=args.max_nfev, jobs=args.jobs, say=_say, bar=progress,
                         emcee_steps=args.emcee)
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
    if args.json:
        json.dump(result.to_json(), sys.stdout, indent=2, default=float)
        print()
    else:
        print(result.report())
    return 0


def _say(line):
    """One progress line per fit stage on stderr, only when stderr is a terminal (as the
    progress bars of stzlab.explore.progress): a log or pipe keeps one line per error."""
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
        raise FitError(f"{args.file}: --time {args.time} keeps {int(keep.sum())} rows of {len(t)} "
                       f"(time {t[0]:g}..{t[-1]:g} s); a fit needs at least 10")
    attrs = dict(table.attrs)
    table = table[keep].reset_index(drop=True)
    table.attrs.update(attrs)
    return table


def run_rsf(args):
    from ..fitting import rsf as fit
    from ..model.rsf import LAWS

    if args.law not in LAWS:
        raise FitError(f"unknown law {args.law!r}; use one of {', '.join(LAWS)}")
    k = _stiffness(args.stiffness)
    _check_budget(args.max_nfev)
    rows = _range(args.rows, int, "--rows") if args.rows else None
    time = _range(args.time, float, "--time") if args.time else None
    report_path = pathlib.Path(args.report) if args.report else None
    table = read_for_command(args.file, args, require=RSF_COLUMNS, command="fit rsf", defer=True)
    window = fit.window_from_table(table, rows=rows, time=time, velocities=_velocities(args.velocities),
                                   source=str(args.file))
    if k is None:  # two starts, the a-k-Dc valley has several minima (docs/rsf.md §5)
        result = fit.fit_rsf_free_k([window], law=args.law, trend=args.trend, max_nfev=args.max_nfev)
    else:
        result = fit.fit_rsf([window], law=args.law, stiffness=k, trend=args.trend, max_nfev=args.max_nfev)
    if not result.success:
        raise FitError(_unconverged(f"{window.label}: the {args.law}-law fit", result.nfev, result.message))
    for doubt in result.doubts():  # converged, but not to values the window determines
        warnings.warn(f"{window.label}: {doubt}", stacklevel=1)
    text = result.report()
    if report_path is not None:
        write_text(text + "\n", report_path)
    if args.plot:
        rsf_plot(result, args.plot)
    if args.json:
        json.dump(result.to_json(extra=("trend",) if args.trend else ()), sys.stdout, indent=2)
        print()
    else:
        print(text)
    return 0
