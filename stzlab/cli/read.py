"""``stzlab read FILE --out tidy.csv|.parquet``: any supported file -> a tidy table."""

from ._common import TABLE, add_input, add_output


def add_input_arguments(p, out=True):
    """Arguments every data-file command shares: FILE, --format, --columns (and --out,
    --no-units-row for commands that write a table)."""
    add_input(p, "file", metavar="FILE", help="data file (look binary, xlook ASCII, CSV/TSV, Parquet)")
    if out:
        add_output(p, "--out", suffixes=TABLE, required=True, help="output .csv or .parquet (never the input)")
    p.add_argument("--format", choices=["look", "xlook_ascii", "text", "generic", "parquet"], default=None,
                   help="reader to use (default: detected from the content)")
    p.add_argument("--columns", default=None,
                   help="column map for a generic CSV, e.g. time=t_s,shear_stress=tau_MPa")
    if out:
        p.add_argument("--no-units-row", action="store_true",
                       help="CSV: write only the names row (no second row of units)")


def register(subparsers):
    p = subparsers.add_parser("read", help="convert a data file to a tidy CSV or Parquet table",
                              description="Read a lab or stzlab data file and write it as a tidy "
                                          "table with canonical column names (CSV with a units "
                                          "row, or Parquet with all metadata).")
    add_input_arguments(p)
    p.set_defaults(func=run)


def run(args):
    from .. import data

    table = data.read(args.file, format=args.format, columns=args.columns)
    data.write(table, args.out, units_row=not args.no_units_row)
    print(f"wrote {args.out}: {len(table)} rows, {len(table.columns)} columns")
    return 0
