"""``stzlab reduce FILE --recipe RECIPE --out reduced.csv``: apply a recorded reduction;
``stzlab reduce FILE --rfile RFILE --out reduced.csv``: run an xlook command file on it."""

from .read import add_input_arguments, check_output, read_record


def register(subparsers):
    p = subparsers.add_parser("reduce", help="apply a reduction recipe or an xlook r-file to a data file",
                              description="Read a data file, apply the steps of a recipe (.toml or "
                                          ".json) or the commands of an xlook r-file, and write the "
                                          "reduced table; every step and its parameters go into the "
                                          "output metadata. docs/io.md, docs/xlook.md.")
    add_input_arguments(p)
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--recipe", help="recipe file (.toml or .json)")
    how.add_argument("--rfile", help="xlook command file (r-file); its 'read' line is replaced by FILE")
    p.add_argument("--steps-json", default=None,
                   help="also write the applied steps (replayable recipe) to this .json file")
    p.add_argument("--strict", action="store_true",
                   help="--rfile: an unknown, malformed or unsupported command is an error, not a warning")
    p.add_argument("--fits", default=None,
                   help="--rfile: write the r-file's qi/qi_tool fits (in r-file order) to this .json file")
    p.add_argument("--xlook-iteration", action="store_true",
                   help="--rfile: fit with xlook's own Levenberg-Marquardt iteration and stopping rule "
                        "(reproduces xlook's printed numbers) instead of lmfit's converged fit")
    p.add_argument("--to-recipe", default=None,
                   help="--rfile: write the equivalent TOML recipe (fits are not recipe steps)")
    p.set_defaults(func=run)


def _outputs(args):
    from ..errors import DataError

    outs = [o for o in (args.out, args.steps_json, args.fits, args.to_recipe) if o]
    if not args.rfile and (args.fits or args.to_recipe or args.strict or args.xlook_iteration):
        raise DataError("--fits, --to-recipe, --strict and --xlook-iteration go with --rfile")
    if args.to_recipe and not args.to_recipe.lower().endswith(".toml"):
        raise DataError(f"{args.to_recipe}: --to-recipe writes TOML; give a .toml path")
    inputs = [args.file, args.recipe or args.rfile]
    for i, o in enumerate(outs):
        check_output(o, inputs)
        if o in outs[:i]:
            raise DataError(f"{o}: given for two outputs; choose different paths")
    return outs


def _check_dir(path):
    import pathlib

    from ..errors import DataError

    path = pathlib.Path(path)
    if not path.parent.exists() or path.is_dir():
        raise DataError(f"{path}: output directory {path.parent} does not exist or the path is a "
                        f"directory")


def _write_text(path, text):
    from ..data.writers import atomic_output

    with atomic_output(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write(text)


def run(args):
    import json

    from .. import data as io
    from ..data import reduce

    outs = _outputs(args)
    io.writers.check_destination(args.out)  # fail before reading a big file
    for o in outs[1:]:
        _check_dir(o)
    table = read_record(args.file, args)
    texts = {}
    if args.rfile:
        from ..data import xlook
        from ..fitting import xlook_fits

        import functools

        fit = functools.partial(xlook_fits.fit, iteration="xlook" if args.xlook_iteration else "lmfit")
        result = xlook.run(table, args.rfile, strict=args.strict, fit=fit)
        table = result.table
        print(result.summary())
        if args.fits:
            texts[args.fits] = json.dumps(result.fits, indent=2) + "\n"
        if args.to_recipe:
            note = [f"Recipe equivalent to the xlook r-file {args.rfile} (stzlab reduce --to-recipe).",
                    "Columns are c1, c2, ... (xlook's column numbers) until the last steps name them."]
            if result.not_replayable:
                note.append(f"Not in the recipe: the fits on r-file line(s) {result.not_replayable} "
                            f"(rerun with --rfile ... --fits).")
            texts[args.to_recipe] = reduce.dump_recipe(result.steps, comments=note,
                                                       name=str(args.rfile),
                                                       source=f"xlook r-file {args.rfile}")
        steps = result.steps
    else:
        steps = reduce.load_recipe(args.recipe)
        table = reduce.apply(table, steps, where=str(args.recipe))
        table.attrs["recipe"] = str(args.recipe)
    if args.steps_json:
        texts[args.steps_json] = json.dumps({"source": table.attrs.get("source"),
                                             "sha256": table.attrs.get("sha256"),
                                             "steps": steps if args.rfile
                                             else table.attrs["reduction"]}, indent=2)
    io.write(table, args.out, units_row=not args.no_units_row)
    for path, text in texts.items():
        _write_text(path, text)
    print(f"wrote {args.out}: {len(table)} rows, {len(table.columns)} columns, {len(steps)} steps")
    return 0
