"""``stzlab report RECORD --out DIR``: an executed notebook (HTML) and a JSON summary of one
lab record: provenance and sampling, its slip events, RSF fits of its velocity steps and an
STZ fit with its overlay (``stzlab.paper.record``, ``notebooks/record_report.py``).

Everything the notebook will need is checked first (the record is read, the fit's start
and parameters resolved), so bad input is one line and exit 2 before the kernel starts.
DIR/<stem>.html and DIR/<stem>.json appear together when the notebook ran to its end; a
failed run leaves DIR as it was.
"""

import os
import sys
import time
import warnings

from ..recordmeta import record_meta
from ._common import add_input, add_output, check_loading_value
from .read import add_record_arguments


def register(sub):
    cmd = sub.add_parser(
        "report",
        description="Execute the record-report notebook for RECORD: provenance and sampling, the "
        "slip events with their statistics, RSF fits of the velocity steps found and "
        "an STZ fit with its uncertainties and overlay. Writes DIR/<stem>.html and "
        "DIR/<stem>.json (catalogue summary with n_events, and the fit).",
    )
    add_input(cmd, "file", metavar="RECORD", help="lab record: anything stzlab.data.read accepts")
    add_record_arguments(cmd, file=False)
    _add_fit_options(cmd)
    cmd.add_argument("--max-steps", type=int, default=6, metavar="N", help="most velocity steps fitted (default 6)")
    add_input(
        cmd,
        "--notebooks",
        kind="dir",
        metavar="DIR",
        default=None,
        help="directory holding record_report.py (default: the repository's notebooks/)",
    )
    add_output(
        cmd,
        "--out",
        kind="dir",
        required=True,
        metavar="DIR",
        products=_products,
        help="directory for <stem>.html, <stem>.ipynb and <stem>.json (none may be, or link to, an input)",
    )
    cmd.set_defaults(func=run)


def _products(args):
    """The files ``report`` writes in --out DIR, checked against its inputs before any work."""
    from ..paper.record import notebook_name, output_names

    return (*output_names(args.file), notebook_name(args.file))


def _add_fit_options(cmd):
    """The STZ fit's options, as ``fit stz``'s (start, varied set, objective, detector settings:
    one catalogue for the report's events and its fit)."""
    from ..events import settings as event_settings
    from ..fitting import stz_defaults as defaults

    cmd.add_argument("--no-fit", action="store_true", help="skip the STZ fit")
    add_input(
        cmd,
        "--params",
        kind="preset",
        default=None,
        metavar="PRESET|FILE",
        help=f"start of the STZ fit (default {defaults.DEFAULT_START})",
    )
    cmd.add_argument(
        "--vary", default=None, metavar="NAMES", help=f"STZ parameters fitted (default: {defaults.default_vary_text()})"
    )
    cmd.add_argument(
        "--objective",
        default=None,
        choices=defaults.OBJECTIVES,
        help=f"what the STZ fit compares (default {defaults.OBJECTIVES[0]}, as fit stz)",
    )
    event_settings.add_arguments(cmd)  # the detector's options, as stzlab events


def _detector(args):
    """{field: value} of the detector options given (checked: ParameterError for a bad one)."""
    import dataclasses

    from ..events import settings as event_settings

    chosen = event_settings.from_args(args)
    default = event_settings.DetectorSettings()
    return {
        f.name: getattr(chosen, f.name)
        for f in dataclasses.fields(chosen)
        if getattr(chosen, f.name) != getattr(default, f.name)
    } or None


def _vary(text):
    from ..errors import ParameterError
    from ..fitting.stz import FITTABLE

    if text is None:
        return None
    names = [v.strip() for v in text.split(",") if v.strip()]
    bad = [v for v in names if v not in FITTABLE]
    if not names or bad:
        raise ParameterError(
            f"--vary {text!r}: {'cannot fit ' + ', '.join(bad) if bad else 'name a parameter'}; "
            f"fittable parameters are {', '.join(FITTABLE)}"
        )
    return ",".join(names)


def _params_value(params):
    """--params as the notebook needs it: a preset name as given, a file as an absolute path
    (the notebook runs in a scratch directory, where a relative path names nothing)."""
    from ..model.presets import is_preset

    return params if params is None or is_preset(params) else os.path.abspath(params)


def run(args):
    from ..errors import DataError
    from ..model.presets import load_params
    from ..paper import record

    if args.normal_stress is not None:
        check_loading_value("normal_stress", args.normal_stress, "--normal-stress")
    if args.max_steps < 0:
        raise DataError(f"--max-steps {args.max_steps}: must be a whole number >= 0")
    vary = _vary(args.vary)
    fit = not args.no_fit
    params = _params_value(args.params)
    if fit:
        load_params(params or record.FIT_START)  # a bad preset or file fails here
    table = record.read_stick_slip(args.file, args.normal_stress, args.columns, args.format)
    record.check_record(table, args.file, fit=fit)
    values = {
        "normal_stress": args.normal_stress,
        "columns": args.columns,
        "file_format": args.format,
        "fit": fit,
        "params": params,
        "vary": vary,
        "max_steps": args.max_steps,
        "detector": _detector(args),
        "objective": args.objective,
    }
    t0 = time.perf_counter()
    doc = record.build(args.file, args.out, values, nb_dir=args.notebooks)
    html, js = (os.path.join(args.out, name) for name in record.output_names(args.file))
    fitted = "STZ fit done" if doc.get("fit") else "no STZ fit"
    print(
        f"{html}, {js}: {doc['summary']['n_events']} slip event(s), "
        f"{sum(s['fit'] is not None for s in doc['velocity_steps'])} velocity step(s) fitted, {fitted} "
        f"({time.perf_counter() - t0:.1f} s)",
        file=sys.stdout,
    )
    for line in record_meta(table).plausibility:  # shown by the CLI after a successful run
        warnings.warn(f"{args.file}: {line}", stacklevel=1)
    return 0
