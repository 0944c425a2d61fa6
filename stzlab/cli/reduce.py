"""``stzlab reduce FILE --recipe RECIPE --out reduced.csv``: apply a recorded reduction."""

from .read import add_input_arguments, check_output, read_record


def register(subparsers):
    p = subparsers.add_parser("reduce", help="apply a reduction recipe to a data file",
                              description="Read a data file, apply the steps of a recipe "
                                          "(.toml or .json) and write the reduced table; every "
                                          "step and its parameters go into the output metadata.")
    add_input_arguments(p)
    p.add_argument("--recipe", required=True, help="recipe file (.toml or .json)")
    p.add_argument("--steps-json", default=None,
                   help="also write the applied steps (replayable recipe) to this .json file")
    p.set_defaults(func=run)


def run(args):
    import json

    from .. import data
    from ..data import reduce
    from ..data.writers import atomic_output

    check_output(args.out, [args.file, args.recipe])
    data.writers.check_destination(args.out)  # fail before reading a big file
    steps = reduce.load_recipe(args.recipe)
    table = reduce.apply(read_record(args.file, args), steps,
                         where=str(args.recipe))
    table.attrs["recipe"] = str(args.recipe)
    data.write(table, args.out, units_row=not args.no_units_row)
    if args.steps_json:
        check_output(args.steps_json, [args.file, args.recipe, args.out])
        with atomic_output(args.steps_json) as tmp:
            with open(tmp, "w", encoding="utf-8") as handle:
                json.dump({"source": table.attrs.get("source"), "sha256": table.attrs.get("sha256"),
                           "steps": table.attrs["reduction"]}, handle, indent=2)
    print(f"wrote {args.out}: {len(table)} rows, {len(table.columns)} columns, "
          f"{len(steps)} steps")
    return 0
