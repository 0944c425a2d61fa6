"""``stzlab reproduce``: execute the figure notebooks into HTML reports with claim tables."""

import pathlib

from ..paper import reproduce
from ._common import add_input, add_output


def register(sub):
    cmd = sub.add_parser(
        "reproduce",
        description="Execute the notebooks (notebooks/*.py, jupytext) into self-contained HTML reports with an index of "
        "claim tables and verdicts. Exit status: 0 every notebook ran (a figure whose "
        "verdict is fail is a finding in the index), 1 a notebook failed, 3 with --strict "
        "when all ran but a figure's verdict is fail.",
    )
    cmd.add_argument("--quick", action="store_true", help="short runs, fewer pressures (CI mode)")
    cmd.add_argument(
        "--strict",
        action="store_true",
        help="exit 3 when every notebook ran but a figure's verdict is fail (default: 0, a finding)",
    )
    cmd.add_argument(
        "--only",
        metavar="fig4,fig6,...",
        default=None,
        help=f"comma-separated subset of: {', '.join(reproduce.NOTEBOOKS)}",
    )
    add_output(cmd, "--out", kind="dir", metavar="DIR", default="reports", help="output directory (default: reports/)")
    cmd.add_argument(
        "--set",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        dest="overrides",
        help="override a notebook parameter in every selected notebook, e.g. preset=table1 or "
        "experiment=data/p4966.txt; repeatable",
    )
    add_input(
        cmd,
        "--notebooks",
        kind="dir",
        metavar="DIR",
        default=None,
        help="notebook directory (default: the repository's)",
    )
    cmd.set_defaults(func=run, _staged=False)  # reproduce stages and publishes its run itself


def run(args):
    only = args.only.split(",") if args.only is not None else None
    overrides = reproduce.parse_overrides(args.overrides)
    chosen, overrides = reproduce.prepare(only, overrides, args.notebooks)  # bad input fails before any work
    outcomes = reproduce.build(
        pathlib.Path(args.out), quick=args.quick, only=list(chosen), overrides=overrides, nb_dir=args.notebooks
    )
    return reproduce.exit_status(outcomes, strict=args.strict)
