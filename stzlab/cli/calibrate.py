"""``stzlab calibrate TARGETS.toml``: search STZ parameter sets that meet stated claims."""

import json
import pathlib
import sys

from ..explore import calibrate as C
from ..errors import ParameterError
from ..data.writers import write_json
from ..model.params import load_params, parse_assignments
from ..explore.progress import progress
from ._common import JSON, JSONL, add_input, add_output


def register(sub):
    cmd = sub.add_parser("calibrate", help="global + local search of STZ parameters against a TOML target file")
    add_input(cmd, "targets", metavar="TARGETS.toml")
    add_input(cmd, "--params", kind="preset", default="table1", metavar="PRESET|FILE", help="base parameters (default table1)")
    cmd.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="fixed override; repeatable")
    cmd.add_argument("--vary", default=",".join(C.DEFAULT_BOX), metavar="NAMES",
                     help=f"comma-separated parameters to vary (default {','.join(C.DEFAULT_BOX)})")
    cmd.add_argument("--range", action="append", default=[], metavar="NAME=LO:HI[:log]",
                     help="search range of a varied parameter (SI); repeatable")
    cmd.add_argument("--n-global", type=int, default=256, help="global Sobol sample size (default 256)")
    cmd.add_argument("--n-local", type=int, default=120, help="local Nelder-Mead evaluations per start (default 120)")
    cmd.add_argument("--starts", type=int, default=2, help="local searches from the best global sets (default 2)")
    cmd.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    cmd.add_argument("--seed", type=int, default=0)
    add_output(cmd, "--log", suffixes=JSONL, required=True, metavar="LOG.jsonl",
                     help="every evaluated set is appended here; rerun with the same log to resume")
    add_output(cmd, "--out", suffixes=JSON, metavar="BEST.json", help="best parameter set as a preset file ({symbol: value})")
    cmd.set_defaults(func=run)


def parse_box(vary, ranges):
    names = [n.strip() for n in vary.split(",") if n.strip()]
    box = {}
    custom = parse_assignments(ranges)
    for name in names:
        if name in custom:
            parts = custom[name].split(":")
            try:
                lo, hi = float(parts[0]), float(parts[1])
            except (ValueError, IndexError):
                raise ParameterError(f"--range {name}={custom[name]}: expected LO:HI or LO:HI:log") from None
            box[name] = (lo, hi, len(parts) > 2 and parts[2] == "log")
        elif name in C.DEFAULT_BOX:
            box[name] = C.DEFAULT_BOX[name]
        else:
            raise ParameterError(f"--vary {name}: no default range; give --range {name}=LO:HI")
        lo, hi, log = box[name]
        if not lo < hi or (log and lo <= 0):
            raise ParameterError(f"range of {name}: need LO < HI (and LO > 0 on a log axis), got {lo}:{hi}")
    if not box:
        raise ParameterError("--vary: nothing to vary")
    return box


def run(args):
    claims = C.load_targets(args.targets)
    box = parse_box(args.vary, args.range)
    base_over = parse_assignments(args.param)
    load_params(args.params, base_over)  # validate before starting work
    for flag, value in (("--n-global", args.n_global), ("--starts", args.starts)):
        if value < 1:
            raise ParameterError(f"{flag} {value} must be >= 1")
    if args.seed < 0:
        raise ParameterError(f"--seed {args.seed} must be >= 0")
    log = pathlib.Path(args.log)
    resumed = len([r for r in C.read_log(log) if r.get("stage") == "global" and r["index"] < args.n_global])
    with progress(args.n_global, "calibrate (global)", initial=resumed) as bar:
        best = C.search(claims, log, box=box, base_spec=args.params, base_over=base_over, n_global=args.n_global,
                        n_local=args.n_local, n_starts=args.starts, jobs=args.jobs, seed=args.seed,
                        progress=lambda done, total: bar.update(min(done, total) - bar.n))
    params = C._to_params(best["x"], box, args.params, base_over)
    if args.out:
        doc = {"_description": f"best set of `stzlab calibrate {args.targets}` (score {best['score']:.4g})", **params.to_dict()}
        write_json(doc, args.out)
    n = len(C.read_log(log))
    print(f"stzlab calibrate: {n} evaluations logged in {log}; best score {best['score']:.4g} "
          f"({'all targets met' if best['passed'] else 'not all targets met'})", file=sys.stderr)
    for name, m in best["misfits"].items():
        print(f"  {'ok ' if m == 0 else 'MISS'} {name}: misfit {m:.3g}", file=sys.stderr)
    json.dump({"x": best["x"], "score": best["score"], "misfits": best["misfits"]}, sys.stdout, indent=1, default=float)
    print()
    return 0
