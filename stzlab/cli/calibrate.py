"""``stzlab calibrate TARGETS.toml``: the staged, parsimonious search for STZ parameter sets
that meet stated claims (docs/reproduction.md)."""

import dataclasses
import json
import math
import sys

from ..data.writers import write_json
from ..errors import ParameterError
from ..explore import calibrate as C
from ..explore import calibration_log as L
from ..explore import stages as S
from ..explore.progress import progress as progress_bar
from ..model.params import INGREDIENTS, STZParams
from ..model.presets import load_params, parse_assignments
from ._common import JSON, JSONL, add_input, add_output


def register(sub):
    cmd = sub.add_parser("calibrate")
    add_input(cmd, "targets", metavar="TARGETS.toml")
    add_input(
        cmd, "--params", kind="preset", default="table1", metavar="PRESET|FILE", help="base parameters (default table1)"
    )
    cmd.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", help="fixed override; repeatable")
    cmd.add_argument(
        "--vary",
        default=None,
        metavar="NAMES",
        help="comma-separated parameters to vary in one stage, instead of the staged plan "
        "(r, r0, p1 alone, in pairs, together; then Table 1's B, then its P parameters)",
    )
    cmd.add_argument(
        "--range",
        action="append",
        default=[],
        metavar="NAME=LO:HI[:log]",
        help="search range of a varied parameter (SI); repeatable",
    )
    cmd.add_argument(
        "--n-global",
        type=int,
        default=256,
        help="Sobol sample of the largest stage; smaller stages get proportionally fewer (default 256)",
    )
    cmd.add_argument(
        "--n-local", type=int, default=120, help="Nelder-Mead evaluations per start (default 120; 0 = none)"
    )
    cmd.add_argument("--starts", type=int, default=2, help="local searches per stage from its best sets (default 2)")
    cmd.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    cmd.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler: run the global stages there")
    cmd.add_argument(
        "--rtol",
        type=float,
        default=C.SOLVER["rtol"],
        help=f"solver tolerance of every run (default {C.SOLVER['rtol']:g})",
    )
    cmd.add_argument(
        "--no-screen",
        action="store_true",
        help="integrate every run, also those the linear-stability prediction calls stable",
    )
    add_input(
        cmd,
        "--start",
        kind="preset",
        action="append",
        default=[],
        metavar="PRESET|FILE",
        help="also evaluate this set (its values of the varied parameters) and prune it toward "
        "Table 1 first; repeatable",
    )
    cmd.add_argument("--seed", type=int, default=0)
    add_output(
        cmd,
        "--log",
        suffixes=JSONL,
        required=True,
        metavar="LOG.jsonl",
        help="every evaluated set is appended here; rerun with the same log to resume",
    )
    add_output(
        cmd, "--out", suffixes=JSON, metavar="BEST.json", help="best parameter set as a preset file ({symbol: value})"
    )
    cmd.set_defaults(func=run)


def parse_box(vary, ranges):
    """{name: (lo, hi, log)} of --vary with --range (default ranges: stages.BOX)."""
    names = [n.strip() for n in vary.split(",") if n.strip()]
    custom = parse_assignments(ranges)
    stray = sorted(set(custom) - set(names))
    if stray:
        raise ParameterError(f"--range {', '.join(stray)}: not in --vary")
    _check_numeric(names)
    box = {}
    for name in names:
        if name in custom:
            parts = custom[name].split(":")
            try:
                lo, hi = float(parts[0]), float(parts[1])
            except (ValueError, IndexError):
                raise ParameterError(f"--range {name}={custom[name]}: expected LO:HI or LO:HI:log") from None
            if len(parts) > 3 or (len(parts) == 3 and parts[2] != "log"):
                raise ParameterError(f"--range {name}={custom[name]}: expected LO:HI or LO:HI:log")
            box[name] = (lo, hi, len(parts) == 3)
        elif name in S.BOX:
            box[name] = S.BOX[name]
        else:
            raise ParameterError(f"--vary {name}: no default range; give --range {name}=LO:HI")
        lo, hi, log = box[name]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or (log and lo <= 0):
            raise ParameterError(f"range of {name}: need finite LO < HI (and LO > 0 on a log axis), got {lo:g}:{hi:g}")
    if not box:
        raise ParameterError("--vary: nothing to vary")
    return box


def _check_numeric(names):
    """ParameterError for a --vary name that is not a numeric STZ parameter (a switch such
    as mu0_law has no range to search; an unknown name none at all)."""
    kinds = {f.name: f.type for f in dataclasses.fields(STZParams)}
    for name in names:
        if name not in kinds:
            raise ParameterError(
                f"--vary {name}: not an STZ parameter; numeric parameters: "
                f"{', '.join(n for n, k in kinds.items() if k is float)}"
            )
        if kinds[name] is not float:
            values = " or ".join(INGREDIENTS.get(name, ()))
            raise ParameterError(
                f"--vary {name}: not numeric (a switch: {values}); a search varies "
                f"numbers only: set it with --param {name}=VALUE"
            )


def _check_counts(args):
    for flag, value, least in (
        ("--n-global", args.n_global, 1),
        ("--starts", args.starts, 0),
        ("--n-local", args.n_local, 0),
    ):
        if value < least:
            raise ParameterError(f"{flag} {value} must be >= {least}")
    if args.jobs is not None and args.jobs < 1:
        raise ParameterError(f"--jobs {args.jobs} must be >= 1")
    if args.seed < 0:
        raise ParameterError(f"--seed {args.seed} must be >= 0")
    if not (math.isfinite(args.rtol) and 1e-12 <= args.rtol <= 1e-5):
        raise ParameterError(f"--rtol {args.rtol:g} must be between 1e-12 and 1e-5")


def run(args):
    _check_counts(args)
    claims = C.load_targets(args.targets)
    base_over = parse_assignments(args.param)
    load_params(args.params, base_over)  # validate before starting work
    if args.vary is not None:
        box = parse_box(args.vary, args.range)
        plan = [("custom", 1, tuple(box))]
    else:
        if args.range:
            raise ParameterError("--range needs --vary (the staged plan uses its own ranges)")
        box, plan = S.BOX, S.default_plan()
    bars = {}

    def progress(stage, phase, total):
        bar = bars.get((stage, phase))
        if bar is None or bar.n >= bar.total:
            bar = bars[stage, phase] = progress_bar(total, f"calibrate {stage} ({phase})", unit="set")
        bar.update()
        if bar.n >= bar.total:
            bar.close()

    search = S.Search(
        claims,
        args.log,
        plan=plan,
        box=box,
        base_spec=args.params,
        base_over=base_over,
        jobs=args.jobs,
        scheduler=args.scheduler,
        seed=args.seed,
        screen=not args.no_screen,
        solver={"rtol": args.rtol},
        progress=progress,
        starts=[{n: getattr(load_params(spec), n) for n in box} for spec in args.start],
    )
    try:
        best = search.run(args.n_global, args.n_local, args.starts)
    finally:
        search.close()
    if best is None:
        raise ParameterError("no parameter set of the search was valid (check --vary/--range and --param)")
    params = load_params(args.params, {**base_over, **best.x})
    if args.out:
        fitted = [t.name for t in claims.targets if t.role == "target"]
        doc = {
            "_description": f"best set of `stzlab calibrate {args.targets}` (lowest criterion), meeting "
            f"{best.n_met} of {len(fitted)} targets ({best.n_changed} identifiable changes)",
            "_calibrated_on": fitted,
            **params.to_dict(),
        }
        write_json(doc, args.out)
    report(search, best, claims)
    return 0


def report(search, best, claims):
    recs = L.read_log(search.log)
    rate = L.rates(recs)
    n = sum(r.kind == "eval" for r in recs)
    n_fit = sum(t.role == "target" for t in claims.targets)
    print(
        f"stzlab calibrate: {n} evaluations logged in {search.log} ({rate['per_s']:.3g} per s in this log's batches); "
        f"best set (criterion {S.criterion(best.score, best.n_changed):.3g} = graded distance "
        f"{best.score:.3g} + {S.CHANGE_PENALTY:g} x {best.n_changed} identifiable changes) meets "
        f"{best.n_met} of {n_fit} targets and {best.predictions_met} of {len(claims.targets) - n_fit} "
        f"predictions ({best.distance:.3g} decades from Table 1)",
        file=sys.stderr,
    )
    roles = {t.name: t.role for t in claims.targets}
    for name, m in best.misfits.items():
        d = best.distances[name] if name in best.distances else float("nan")
        print(
            f"  {'ok ' if m == 0 else 'MISS'} [{roles.get(name, 'target')}] {name}: misfit {m:.3g}, "
            f"signed distance {d:.3g}",
            file=sys.stderr,
        )
    front = [
        {"n_met": r.n_met, "n_changed": r.n_changed, "distance": r.distance, "x": r.x, "stage": r.stage}
        for r in S.pareto(search.records)
    ]
    json.dump(
        {
            "x": best.x,
            "n_met": best.n_met,
            "n_changed": best.n_changed,
            "distance": best.distance,
            "score": best.score,
            "misfits": best.misfits,
            "pareto": front,
        },
        sys.stdout,
        indent=1,
        default=float,
    )
    print()
