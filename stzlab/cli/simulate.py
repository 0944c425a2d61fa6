"""``stzlab simulate``: integrate the STZ model under a loading history, write a table."""

import math
import pathlib
import sys

from .. import io, units
from ..errors import LoadingError
from ..loading import Loading, Segment, constant_rate
from ..solve import DEFAULT_RTOL, simulate
from ._common import TABLE, add_input, add_output, add_param_options, check_loading_value, params_from_args


def register(sub):
    cmd = sub.add_parser("simulate", help="simulate the STZ model (CSV/Parquet table out)")
    cmd.add_argument("--normal-stress", type=float, default=8.0, metavar="MPA", help="normal stress [MPa] (default 8)")
    cmd.add_argument("--velocity", type=float, default=5.0, metavar="UM_S", help="load-point velocity [µm/s] (default 5)")
    cmd.add_argument("--duration", type=float, default=100.0, metavar="S", help="duration [s] (default 100)")
    add_input(cmd, "--loading", metavar="FILE.csv", help="piecewise loading: columns duration [s], velocity [µm/s], "
                     "optional normal_stress [MPa]; one row per segment (overrides --velocity/--duration)")
    add_param_options(cmd)
    cmd.add_argument("--dt", type=float, default=0.01, metavar="S", help="output interval [s] (default 0.01; 0 = solver steps)")
    cmd.add_argument("--rtol", type=float, default=DEFAULT_RTOL, help=f"relative tolerance (default {DEFAULT_RTOL:g})")
    cmd.add_argument("--method", default=None, help="integrator: radau5 (compiled, default), Radau, BDF, LSODA (scipy)")
    add_output(cmd, "--out", suffixes=TABLE, metavar="FILE", help="output .csv or .parquet (default: CSV on stdout)")
    cmd.set_defaults(func=run)


def read_loading_file(path, default_normal_stress_mpa):
    """Loading from a CSV of segments: duration [s], velocity [µm/s], optional normal_stress [MPa].

    Read by the reduced-table reader (``stzlab.io.read``), so a ragged row, a non-numeric,
    empty, NaN or infinite cell is an error naming file, line and column; each value is then
    checked in the units of the file."""
    from ..io import read

    df = read(path, format="text", require=())
    missing = [c for c in ("duration", "velocity") if c not in df.columns]
    if missing:
        raise LoadingError(f"{path}: missing column(s) {', '.join(missing)}; found {', '.join(df.columns)}; "
                           "expected duration [s], velocity [µm/s], optional normal_stress [MPa]")
    extra = [c for c in df.columns if c not in ("duration", "velocity", "normal_stress")]
    if extra:
        raise LoadingError(f"{path}: unknown column(s) {', '.join(extra)}; expected duration, velocity, normal_stress")
    if "normal_stress" not in df.columns:
        df["normal_stress"] = default_normal_stress_mpa
    segs = []
    for i, row in enumerate(df[["duration", "velocity", "normal_stress"]].itertuples(index=False)):
        d, v, p = (check_loading_value(col, float(val), f"{path}: segment {i + 1} (data row {i}), {col}")
                   for col, val in zip(("duration", "velocity", "normal_stress"), row))
        segs.append(Segment(d, units.um_per_s_to_m_per_s(v), units.mpa_to_pa(p)))
    return Loading(tuple(segs))


def run(args):
    for name in ("normal_stress", "velocity", "duration"):
        check_loading_value(name, getattr(args, name), "--" + name.replace("_", "-"))
    if not (math.isfinite(args.dt) and args.dt >= 0):
        raise LoadingError(f"--dt {args.dt:g} s: the output interval must be >= 0 (0 = every solver step)")
    params = params_from_args(args)
    if args.loading:
        loading = read_loading_file(args.loading, args.normal_stress)
    else:
        loading = constant_rate(units.um_per_s_to_m_per_s(args.velocity), units.mpa_to_pa(args.normal_stress),
                                args.duration)
    out = pathlib.Path(args.out) if args.out else None
    res = simulate(params, loading, method=args.method, rtol=args.rtol, dt=args.dt or None)
    res.raise_for_status()
    table = res.table()
    n_ev = len(res.events)
    if out is None:
        table.to_csv(sys.stdout, index=False, float_format="%.10g")
    else:
        io.write(table, out)
    print(f"stzlab simulate: {len(table)} rows, {n_ev} slip event(s), {res.stats['nsteps']} steps, "
          f"{res.wall_time:.2f} s ({res.method}, rtol={res.rtol:g})" + (f" -> {out}" if out else ""), file=sys.stderr)
    return 0
