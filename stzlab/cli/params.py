"""``stzlab params``: list every model parameter with value, unit, Table 1 class and source.

The table and ``--json`` also say how many identifiable directions the set changes from
Table 1 (``model.ranges.identifiable_changes``: r, G0, G1 count in G/(1+r)) and flag what a
referee would not accept (``model.ranges.preset_flags``: an E or P parameter changed other
than r0, a value outside PARAMETER_RANGES, r moved together with G0 or G1). The JSON stays
loadable with ``--params``: the extra keys start with ``_`` (comments to the loader).
"""

import json
import sys

from ..explore.stages import at_box_edge
from ..model import params as P
from ..model import presets as PS
from ..model import ranges as R
from ._common import add_param_options, params_from_args


def register(sub):
    cmd = sub.add_parser("params")
    add_param_options(cmd)
    cmd.add_argument(
        "--json",
        action="store_true",
        help="print {symbol: value} (SI), loadable with --params, with _class, _identifiable_changes, "
        "_changes and _flags",
    )
    cmd.add_argument("--list", action="store_true", help="list the bundled presets, with their flags")
    cmd.set_defaults(func=run)


def _summary(params):
    """(identifiable changes [(direction, text)], flags [text]) of a parameter set."""
    flags = R.preset_flags(params)
    edges = at_box_edge(params)
    flags += [
        f"{n} = {getattr(params, n):.4g} at the {e} edge of its range [{R.PARAMETER_RANGES[n][0]:g}, "
        f"{R.PARAMETER_RANGES[n][1]:g}]: pinned by the range"
        for n, e in edges.items()
    ]
    return R.identifiable_changes(params), flags


def run(args):
    if args.list:
        for name in PS.presets():
            desc = json.loads((PS.PRESET_DIR / f"{name}.json").read_text()).get("_description", "")
            changes, flags = _summary(PS.load_params(name))
            flag = f" [FLAGGED: {'; '.join(flags)}]" if flags else ""
            print(f"{name:24s} ({len(changes)} identifiable changes) {desc}{flag}")
        return 0
    params = params_from_args(args)
    values, edges = params.to_dict(), at_box_edge(params)
    changes, flags = _summary(params)
    if args.json:
        doc = {
            **values,
            "_class": {n: R.table1_class(n) for n in values},
            "_identifiable_changes": len(changes),
            "_changes": [text for _, text in changes],
            "_flags": flags,
        }
        json.dump(doc, sys.stdout, indent=2, ensure_ascii=False)
        print()
        return 0
    print(f"{'symbol':10s} {'value':>12s}  {'unit':18s} {'class':10s} {'source':28s} description")
    for name, default, unit, source, desc in P.info():
        v = values[name]
        shown = f"{v:12.6g}" if isinstance(v, float) else f"{v:>12s}"
        mark = "" if v == default else "  (changed)"
        if name in edges:
            lo, hi, _ = R.PARAMETER_RANGES[name]
            mark += f"  (AT THE {edges[name].upper()} EDGE of its plausible range [{lo:g}, {hi:g}])"
        print(f"{name:10s} {shown}  {unit:18s} {R.table1_class(name):10s} {source:28s} {desc}{mark}")
    print(
        "class: Table 1's Nature column (B bounded by measurements, E set by the apparatus, P not freely "
        "adjusted); 'not given': not in Table 1"
    )
    print(f"identifiable changes from Table 1: {len(changes)}" + "".join(f"\n  {t}" for _, t in changes))
    for f in flags:
        print(f"FLAG: {f}")
    return 0
