"""``stzlab reduce FILE --recipe RECIPE --out reduced.csv``: apply a recorded reduction."""

from ._common import JSON, add_input, add_output
from .read import add_input_arguments


def register(subparsers):
    p = subparsers.add_parser("reduce", help="apply a reduction recipe to a data file",
                              description="Read a data file, apply the steps of a recipe "
                                          "(.toml or .json) and write the reduced table; every "
                                          "step and its parameters go into the output metadata.")
    add_input_arguments(p)
    add_input(p, "--recipe", required=True, help="recipe file (.toml or .json)")
    add_output(p, "--steps-json", suffixes=JSON, default=None,
                   help="also write the applied steps (replayable recipe) to this .json file")
    p.set_defaults(func=run)


def run(args):
    from .. import data
    from ..data import reduce
    from ..data.writers import write_json

    steps = reduce.load_recipe(args.recipe)
    table = reduce.apply(data.read(args.file, format=args.format, columns=args.columns), steps,
                         where=str(args.recipe))
    table.attrs["recipe"] = str(args.recipe)
    data.write(table, args.out, units_row=not args.no_units_row)
    if args.steps_json:
        write_json({"source": table.attrs.get("source"), "sha256": table.attrs.get("sha256"),
                    "steps": table.attrs["reduction"]}, args.steps_json)
    print(f"wrote {args.out}: {len(table)} rows, {len(table.columns)} columns, "
          f"{len(steps)} steps")
    return 0
