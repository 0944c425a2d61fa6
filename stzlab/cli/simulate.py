"""``stzlab simulate``: integrate the STZ model under a loading history, write a table."""

import math
import pathlib
import sys

import pandas as pd

from .. import data
from ..errors import LoadingError
from ..loading import Loading, constant_rate, lab_segment
from ..solve import DEFAULT_RTOL, simulate
from ._common import add_param_options, params_from_args


def register(sub):
    cmd = sub.add_parser("simulate", help="simulate the STZ model (CSV/Parquet table out)")
    cmd.add_argument("--normal-stress", type=float, default=8.0, metavar="MPA", help="normal stress [MPa] (default 8)")
    cmd.add_argument("--velocity", type=float, default=5.0, metavar="UM_S", help="load-point velocity [µm/s] (default 5)")
    cmd.add_argument("--duration", type=float, default=100.0, metavar="S", help="duration [s] (default 100)")
    cmd.add_argument("--loading", metavar="FILE.csv", help="piecewise loading: columns duration [s], velocity [µm/s], "
                     "optional normal_stress [MPa]; one row per segment (overrides --velocity/--duration)")
    add_param_options(cmd)
    cmd.add_argument("--dt", type=float, default=0.01, metavar="S", help="output interval [s] (default 0.01; 0 = solver steps)")
    cmd.add_argument("--rtol", type=float, default=DEFAULT_RTOL, help=f"relative tolerance (default {DEFAULT_RTOL:g})")
    cmd.add_argument("--method", default=None, help="integrator: radau5 (compiled, default), Radau, BDF, LSODA (scipy)")
    cmd.add_argument("--out", metavar="FILE", help="output .csv or .parquet (default: CSV on stdout)")
    cmd.set_defaults(func=run)


def read_loading_file(path, default_normal_stress_mpa):
    """Loading from a CSV of segments: duration [s], velocity [µm/s], optional normal_stress [MPa]."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise LoadingError(f"{path}: loading file not found")
    try:
        df = pd.read_csv(path, skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise LoadingError(f"{path}: not a readable CSV table ({' '.join(str(exc).split())})") from None
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in ("duration", "velocity") if c not in df.columns]
    if missing:
        raise LoadingError(f"{path}: missing column(s) {', '.join(missing)}; found {', '.join(df.columns)}; "
                           "expected duration [s], velocity [µm/s], optional normal_stress [MPa]")
    extra = [c for c in df.columns if c not in ("duration", "velocity", "normal_stress")]
    if extra:
        raise LoadingError(f"{path}: unknown column(s) {', '.join(extra)}; expected duration, velocity, normal_stress")
    if df.empty:
        raise LoadingError(f"{path}: no segments (the table has a header but no rows)")
    if "normal_stress" not in df.columns:
        df["normal_stress"] = default_normal_stress_mpa
    segs = []
    for i, row in df.iterrows():
        vals = {}
        for col in ("duration", "velocity", "normal_stress"):
            v = pd.to_numeric(row[col], errors="coerce")
            if not math.isfinite(v):
                raise LoadingError(f"{path}: row {i + 1}, column {col}: {row[col]!r} is not a finite number")
            vals[col] = float(v)
        segs.append(lab_segment(vals["duration"], vals["velocity"], vals["normal_stress"]))
    try:
        return Loading(tuple(segs))
    except LoadingError as exc:
        raise LoadingError(f"{path}: {exc}") from None


def run(args):
    for name, value, ok in (("--normal-stress", args.normal_stress, args.normal_stress > 0),
                            ("--velocity", args.velocity, args.velocity >= 0),
                            ("--duration", args.duration, args.duration > 0)):
        if not (ok and math.isfinite(value)):
            unit = {"--normal-stress": "MPa normal stress must be > 0", "--velocity": "µm/s must be >= 0",
                    "--duration": "s must be > 0"}[name]
            raise LoadingError(f"{name} {value:g} {unit}")
    params = params_from_args(args)
    if args.loading:
        loading = read_loading_file(args.loading, args.normal_stress)
    else:
        loading = constant_rate(velocity=args.velocity, normal_stress=args.normal_stress, duration=args.duration)
    out = pathlib.Path(args.out) if args.out else None
    if out is not None:
        data.writers.check_destination(out)
    res = simulate(params, loading, method=args.method, rtol=args.rtol, dt=args.dt or None)
    res.raise_for_status()
    table = res.table()
    n_ev = len(res.events)
    if out is None:
        table.to_csv(sys.stdout, index=False, float_format="%.10g")
    else:
        data.write(table, out)
    print(f"stzlab simulate: {len(table)} rows, {n_ev} slip event(s), {res.stats['nsteps']} steps, "
          f"{res.wall_time:.2f} s ({res.method}, rtol={res.rtol:g})" + (f" -> {out}" if out else ""), file=sys.stderr)
    return 0
