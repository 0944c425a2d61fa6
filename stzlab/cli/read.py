"""``stzlab read FILE --out tidy.csv|.parquet``: any supported file -> a tidy table."""

import pathlib
import sys

from ._common import TABLE, add_input, add_output


def add_record_arguments(p, file=True):
    """--format, --columns ROLE=NAME,... and --normal-stress MPA (and FILE): what every
    command reading a record accepts."""
    if file:
        add_input(p, "file", metavar="FILE", help="data file (look binary, xlook ASCII, CSV/TSV, Parquet)")
    p.add_argument("--format", choices=["look", "xlook_ascii", "text", "generic", "parquet"], default=None,
                   help="reader to use (default: detected from the content)")
    p.add_argument("--columns", default=None, metavar="ROLE=NAME,...",
                   help="which column holds which role, e.g. time=t_s,shear_stress=Shr2 "
                        "(other columns keep their aliases)")
    p.add_argument("--normal-stress", type=float, default=None, metavar="MPA",
                   help="constant normal stress [MPa] for records whose normal-stress column is "
                        "absent or not the applied stress (the recorded column is kept under "
                        "another name, docs/io.md)")


def read_record(path, args, require=("time",), command=None):
    """Table from ``path`` with the record options of ``args`` applied; every plausibility
    warning (``stzlab.data.plausible``) goes to stderr as one line prefixed by the command."""
    from .. import data
    from ..data import plausible

    table = data.read(path, format=getattr(args, "format", None),
                    columns=getattr(args, "columns", None), require=require)
    if getattr(args, "normal_stress", None) is not None:
        table = plausible.with_normal_stress(table, args.normal_stress)
    table.attrs["plausibility"] = _plausibility(table, path, command or getattr(args, "command", None))
    return table


def _plausibility(table, path, command):
    """Plausibility warnings of ``table`` (``stzlab.data.plausible``), each printed to stderr
    as one line prefixed by the command; returns them (they go into the output's attrs)."""
    from ..data import plausible

    doubts = plausible.check(table)
    for line in doubts:
        print(f"stzlab {command or 'stzlab'}: warning: {path}: {line}", file=sys.stderr)
    return doubts


def _streams(args):
    """True when ``stzlab read`` can stream: a look binary to Parquet, no column map or
    constant normal stress (which change the whole table)."""
    from .. import data
    from ..data.writers import FORMATS

    if args.columns is not None or args.normal_stress is not None:
        return False
    if FORMATS.get(pathlib.Path(args.out).suffix.lower()) != "parquet":
        return False
    return (args.format or data.format_of(args.file)) == "look"


def add_input_arguments(p, out=True):
    """Arguments every data-file command shares: FILE, --format, --columns, --normal-stress
    (and --out, --no-units-row for commands that write a table)."""
    add_input(p, "file", metavar="FILE", help="data file (look binary, xlook ASCII, CSV/TSV, Parquet)")
    if out:
        add_output(p, "--out", suffixes=TABLE, required=True, help="output .csv or .parquet (never the input)")
    add_record_arguments(p, file=False)
    if out:
        p.add_argument("--no-units-row", action="store_true",
                       help="CSV: write only the names row (no second row of units)")


def register(subparsers):
    p = subparsers.add_parser("read",
                              description="Read a lab or stzlab data file and write it as a tidy "
                                          "table with canonical column names (CSV with a units "
                                          "row, or Parquet with all metadata).")
    add_input_arguments(p)
    p.set_defaults(func=run)


def run(args):
    from .. import data

    if _streams(args):  # chunk by chunk, memory ~ one chunk (stzlab.data.convert)
        from ..data import convert, plausible

        rows, ncols = convert.look_to_parquet(
            args.file, args.out, keep=plausible.COLUMNS,
            annotate=lambda kept: {"plausibility": _plausibility(kept, args.file, "read")})
    else:
        table = read_record(args.file, args)
        data.write(table, args.out, units_row=not args.no_units_row)
        rows, ncols = len(table), len(table.columns)
    print(f"wrote {args.out}: {rows} rows, {ncols} columns")
    return 0
