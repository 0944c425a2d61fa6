"""``stzlab reduce FILE --recipe RECIPE --out reduced.csv``: apply a recorded reduction;
``stzlab reduce FILE --rfile RFILE --out reduced.csv``: run an xlook command file on it."""

from ..recordmeta import record_meta, with_record_meta
from ._common import JSON, add_input, add_output
from .read import add_input_arguments, read_for_command


def register(subparsers):
    p = subparsers.add_parser(
        "reduce",
        description="Read a data file, apply the steps of a recipe (.toml or "
        ".json) or the commands of an xlook r-file, and write the "
        "reduced table; every step and its parameters go into the "
        "output metadata. docs/io.md, docs/xlook.md.",
    )
    add_input_arguments(p)
    how = p.add_mutually_exclusive_group(required=True)
    add_input(how, "--recipe", help="recipe file (.toml or .json)")
    add_input(how, "--rfile", help="xlook command file (r-file); its 'read' line is replaced by FILE")
    add_output(
        p,
        "--steps-json",
        suffixes=JSON,
        default=None,
        help="also write the applied steps (replayable recipe) to this .json file",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="--rfile: an unknown, malformed or unsupported command is an error, not a warning",
    )
    add_output(
        p,
        "--fits",
        suffixes=JSON,
        default=None,
        help="--rfile: write the r-file's qi/qi_tool fits (in r-file order) to this .json file",
    )
    p.add_argument(
        "--xlook-iteration",
        action="store_true",
        help="--rfile: fit with xlook's own Levenberg-Marquardt iteration and stopping rule "
        "(reproduces xlook's printed numbers) instead of lmfit's converged fit",
    )
    add_output(
        p,
        "--to-recipe",
        suffixes=(".toml",),
        default=None,
        help="--rfile: write the equivalent TOML recipe (fits are not recipe steps)",
    )
    p.set_defaults(func=run)


def _check_options(args):
    from ..errors import DataError

    if not args.rfile and (args.fits or args.to_recipe or args.strict or args.xlook_iteration):
        raise DataError("--fits, --to-recipe, --strict and --xlook-iteration go with --rfile")


def run(args):
    import json

    from .. import data as io
    from ..data import reduce
    from ..data.writers import write_text

    _check_options(args)  # paths were checked by the output policy (cli._common.check_paths)
    table = read_for_command(args.file, args)
    texts = {}
    if args.rfile:
        import functools

        from ..data import xlook
        from ..fitting import xlook_fits

        fit = functools.partial(xlook_fits.fit, iteration="xlook" if args.xlook_iteration else "lmfit")
        result = xlook.run(table, args.rfile, strict=args.strict, fit=fit)
        table = result.table
        print(result.summary())
        if args.fits:
            texts[args.fits] = json.dumps(result.fits, indent=2) + "\n"
        if args.to_recipe:
            note = [
                f"Recipe equivalent to the xlook r-file {args.rfile} (stzlab reduce --to-recipe).",
                "Columns are c1, c2, ... (xlook's column numbers) until the last steps name them.",
            ]
            if result.not_replayable:
                note.append(
                    f"Not in the recipe: the fits on r-file line(s) {result.not_replayable} "
                    f"(rerun with --rfile ... --fits)."
                )
            texts[args.to_recipe] = reduce.dump_recipe(
                result.steps, comments=note, name=str(args.rfile), source=f"xlook r-file {args.rfile}"
            )
        steps = result.steps
    else:
        steps = reduce.load_recipe(args.recipe)
        table = reduce.apply(table, steps, where=str(args.recipe))
        table = with_record_meta(table, recipe=str(args.recipe))
    if args.steps_json:
        texts[args.steps_json] = json.dumps(
            {
                "source": record_meta(table).source or None,
                "sha256": record_meta(table).sha256 or None,
                "steps": steps if args.rfile else list(record_meta(table).reduction),
            },
            indent=2,
        )
    io.write(table, args.out, units_row=not args.no_units_row)
    for path, text in texts.items():
        write_text(text, path)
    print(f"wrote {args.out}: {len(table)} rows, {len(table.columns)} columns, {len(steps)} steps")
    return 0
