"""``stzlab read FILE --out tidy.csv|.parquet``: any supported file -> a tidy table."""

import pathlib

from ._common import TABLE, add_input, add_output, add_record_options, plausibility, read_for_command  # noqa: F401

#: the shared reading options (``_common.add_record_options``), under its former name here
add_record_arguments = add_record_options


def _streams(args, fmt):
    """True when ``stzlab read`` can stream: a look binary (``fmt``, the resolved Format) to
    Parquet, no column map or constant normal stress (which change the whole table)."""
    from ..data.writers import FORMATS

    if args.columns is not None or args.normal_stress is not None:
        return False
    if FORMATS.get(pathlib.Path(args.out).suffix.lower()) != "parquet":
        return False
    return fmt.name == "look"


def add_input_arguments(p, out=True):
    """Arguments every data-file command shares: FILE, --format, --columns, --normal-stress
    (and --out, --no-units-row for commands that write a table)."""
    add_input(p, "file", metavar="FILE", help="data file (look binary, xlook ASCII, CSV/TSV, Parquet)")
    if out:
        add_output(p, "--out", suffixes=TABLE, required=True, help="output .csv or .parquet (never the input)")
    add_record_options(p, file=False)
    if out:
        p.add_argument(
            "--no-units-row", action="store_true", help="CSV: write only the names row (no second row of units)"
        )


def register(subparsers):
    p = subparsers.add_parser(
        "read",
        description="Read a lab or stzlab data file and write it as a tidy "
        "table with canonical column names (CSV with a units "
        "row, or Parquet with all metadata).",
    )
    add_input_arguments(p)
    p.set_defaults(func=run)


def run(args):
    from .. import data

    fmt = data.resolve(args.file, args.format, args.columns)[1]  # sniffed once, passed on
    if _streams(args, fmt):  # chunk by chunk, memory ~ one chunk (stzlab.data.convert)
        from ..data import convert, plausible

        rows, ncols = convert.look_to_parquet(
            args.file,
            args.out,
            keep=plausible.COLUMNS,
            annotate=lambda kept: {"plausibility": plausibility(kept, args.file, "read")},
        )
    else:
        table = read_for_command(args.file, args, format=fmt)
        data.write(table, args.out, units_row=not args.no_units_row)
        rows, ncols = len(table), len(table.columns)
    print(f"wrote {args.out}: {rows} rows, {ncols} columns")
    return 0
