"""``stzlab params``: list every model parameter with value, unit and source."""

import json
import sys

from ..explore.stages import BOX, at_box_edge
from ..model import params as P
from ._common import add_param_options, params_from_args


def register(sub):
    cmd = sub.add_parser("params")
    add_param_options(cmd)
    cmd.add_argument("--json", action="store_true", help="print {symbol: value} (SI), loadable with --params")
    cmd.add_argument("--list", action="store_true", help="list the bundled presets")
    cmd.set_defaults(func=run)


def run(args):
    if args.list:
        for name in P.presets():
            desc = json.loads((P.PRESET_DIR / f"{name}.json").read_text()).get("_description", "")
            edges = at_box_edge(P.load_params(name))
            flag = f" [AT BOX EDGE: {', '.join(f'{n} ({e})' for n, e in edges.items())}]" if edges else ""
            print(f"{name:24s} {desc}{flag}")
        return 0
    params = params_from_args(args)
    values, edges = params.to_dict(), at_box_edge(params)
    if args.json:
        json.dump(values, sys.stdout, indent=2)
        print()
        return 0
    print(f"{'symbol':10s} {'value':>12s}  {'unit':18s} {'source':28s} description")
    for name, default, unit, source, desc in P.info():
        v = values[name]
        shown = f"{v:12.6g}" if isinstance(v, float) else f"{v:>12s}"
        mark = "" if v == default else "  (changed)"
        if name in edges:
            lo, hi, _ = BOX[name]
            mark += f"  (AT THE {edges[name].upper()} EDGE of the calibration box [{lo:g}, {hi:g}])"
        print(f"{name:10s} {shown}  {unit:18s} {source:28s} {desc}{mark}")
    return 0
