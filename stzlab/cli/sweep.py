"""``stzlab sweep``: a grid of STZ runs, classified, on all cores (or a Dask cluster)."""

import sys

from .. import data
from ..errors import ParameterError
from ..explore import sweep
from ..integrate import DEFAULT_METHOD, DEFAULT_RTOL, METHODS
from ..model.presets import parse_assignments
from ._common import FIGURE, LOADING_LIMITS, TABLE, add_output, add_param_options, check_loading_value


def register(sub):
    cmd = sub.add_parser("sweep")
    cmd.add_argument(
        "--axis",
        action="append",
        default=[],
        metavar="NAME=V1,V2,...",
        help="grid axis: normal_stress [MPa], velocity [µm/s] or a parameter symbol (SI); repeatable, once per name (a name given twice is an error)",
    )
    add_param_options(cmd)
    cmd.add_argument("--normal-stress", type=float, default=8.0, metavar="MPA", help="normal stress when not an axis")
    cmd.add_argument("--velocity", type=float, default=5.0, metavar="UM_S", help="velocity when not an axis")
    cmd.add_argument("--duration", type=float, default=200.0, metavar="S", help="duration of each run [s]")
    cmd.add_argument("--method", default=None, help=f"integrator: {', '.join(METHODS)} (default {DEFAULT_METHOD})")
    cmd.add_argument("--rtol", type=float, default=DEFAULT_RTOL)
    cmd.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    cmd.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler address (run on a cluster)")
    add_output(cmd, "--out", suffixes=TABLE, required=True, metavar="FILE.csv", help="results table (.csv or .parquet)")
    add_output(cmd, "--map", suffixes=FIGURE, metavar="FILE.png", help="regime map figure (first two axes)")
    cmd.set_defaults(func=run)


def parse_axes(items):
    """{name: [values]} from repeated --axis NAME=V1,V2 (a name given twice is an error);
    loading axes are checked in their lab units."""
    axes = {}
    for name, text in parse_assignments(items, "--axis", "normal_stress=2,4,6,8", unique=True).items():
        try:
            values = [float(v) for v in text.split(",") if v.strip()]
        except ValueError:
            raise ParameterError(f"--axis {name}={text}: values must be comma-separated numbers") from None
        if not values:
            raise ParameterError(f"--axis {name}: no values")
        if name in LOADING_LIMITS:
            values = [check_loading_value(name, v, f"--axis {name}=") for v in values]
        axes[name] = values
    return axes


def run(args):
    axes = parse_axes(args.axis)
    for name in ("normal_stress", "velocity", "duration"):
        check_loading_value(name, getattr(args, name), "--" + name.replace("_", "-"))
    if args.jobs is not None and args.jobs < 1:
        raise ParameterError(f"--jobs {args.jobs} must be >= 1")
    out = args.out
    points = sweep.grid(
        axes,
        preset=args.params,
        overrides=parse_assignments(args.param),
        duration=args.duration,
        normal_stress=args.normal_stress,
        velocity=args.velocity,
        method=args.method,
        rtol=args.rtol,
    )
    table = sweep.run(points, jobs=args.jobs, scheduler=args.scheduler)
    data.write(table, out)
    if args.map:
        from .. import plot

        names = list(axes)
        x, y = (names + ["normal_stress", "velocity"])[:2] if len(names) < 2 else names[:2]
        if x == y:
            y = "velocity" if x != "velocity" else "normal_stress"
        ax = plot.regime_map(table, x, y, log_y=(y == "velocity"))
        plot.save(ax, args.map)
    counts = table.regime.value_counts().to_dict()
    print(
        f"stzlab sweep: {len(table)} points {counts} -> {out}" + (f", {args.map}" if args.map else ""), file=sys.stderr
    )
    return 0
