"""``stzlab simulate``: integrate the STZ model under a loading history, write a table."""

import csv
import math
import pathlib
import sys

from .. import data
from ..errors import LoadingError
from ..integrate import DEFAULT_METHOD, DEFAULT_RTOL, METHODS, simulate
from ..integrate.simulation import output_times
from ..loading import Loading, constant_rate, lab_segment
from ..units import implausible
from ._common import TABLE, add_input, add_output, add_param_options, check_loading_value, params_from_args


def register(sub):
    cmd = sub.add_parser("simulate")
    cmd.add_argument("--normal-stress", type=float, default=8.0, metavar="MPA", help="normal stress [MPa] (default 8)")
    cmd.add_argument(
        "--velocity", type=float, default=5.0, metavar="UM_S", help="load-point velocity [µm/s] (default 5)"
    )
    cmd.add_argument(
        "--duration",
        type=float,
        default=100.0,
        metavar="S",
        help="duration [s] (default 100); velocity x duration at most 1e5 µm, a lab apparatus' travel",
    )
    add_input(
        cmd,
        "--loading",
        metavar="FILE.csv",
        help="piecewise loading: columns duration [s], velocity [µm/s], "
        "optional normal_stress [MPa]; one row per segment (overrides --velocity/--duration)",
    )
    add_param_options(cmd)
    cmd.add_argument(
        "--dt", type=float, default=0.01, metavar="S", help="output interval [s] (default 0.01; 0 = solver steps)"
    )
    cmd.add_argument("--rtol", type=float, default=DEFAULT_RTOL, help=f"relative tolerance (default {DEFAULT_RTOL:g})")
    cmd.add_argument(
        "--method",
        default=None,
        help=f"integrator: {', '.join(METHODS)} (default {DEFAULT_METHOD}, compiled; the others scipy's)",
    )
    add_output(cmd, "--out", suffixes=TABLE, metavar="FILE", help="output .csv or .parquet (default: CSV on stdout)")
    cmd.set_defaults(func=run)


#: columns of a loading file and their lab units
LOADING_COLUMNS = {"duration": "s", "velocity": "µm/s", "normal_stress": "MPa"}


def _loading_rows(path):
    """(line number, {column: text}) of each segment row of a loading CSV; '#' and blank lines
    are skipped. A row with more or fewer fields than the header is an error."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as handle:  # a BOM is not part of the header
            lines = [
                (n, row)
                for n, row in enumerate(csv.reader(handle, skipinitialspace=True), start=1)
                if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")
            ]
    except UnicodeDecodeError:
        raise LoadingError(f"{path}: not a UTF-8 text file; expected a CSV table of segments") from None
    except csv.Error as exc:
        raise LoadingError(f"{path}: not a readable CSV table ({exc})") from None
    if not lines:
        raise LoadingError(f"{path}: empty file; expected a header row duration,velocity[,normal_stress]")
    (_, header), body = lines[0], lines[1:]
    header = [h.strip() for h in header]
    missing = [c for c in ("duration", "velocity") if c not in header]
    if missing:
        raise LoadingError(
            f"{path}: missing column(s) {', '.join(missing)}; found {', '.join(header)}; "
            "expected duration [s], velocity [µm/s], optional normal_stress [MPa]"
        )
    extra = [c for c in header if c not in LOADING_COLUMNS]
    if extra:
        raise LoadingError(f"{path}: unknown column(s) {', '.join(extra)}; expected duration, velocity, normal_stress")
    if not body:
        raise LoadingError(f"{path}: no segments (the table has a header but no rows)")
    for n, row in body:
        if len(row) != len(header):
            raise LoadingError(
                f"{path}: line {n} has {len(row)} fields, the header has {len(header)} ({','.join(header)})"
            )
        yield n, dict(zip(header, (c.strip() for c in row)))


def read_loading_file(path, default_normal_stress_mpa):
    """Loading from a CSV of segments: duration [s], velocity [µm/s], optional normal_stress [MPa].

    Every problem names file, line and column, with values in the file's units."""
    segs = []
    for i, (n, row) in enumerate(_loading_rows(path), start=1):
        values = {}
        for col in LOADING_COLUMNS:
            text = row.get(col, None)
            where = f"{path}: line {n} (segment {i}), {col}"
            if text is None:
                values[col] = default_normal_stress_mpa
                continue
            try:
                value = float(text)
            except ValueError:
                raise LoadingError(f"{where}: {text!r} is not a number") from None
            values[col] = check_loading_value(col, value, where)
        segs.append(lab_segment(values["duration"], values["velocity"], values["normal_stress"]))
    return Loading(tuple(segs))


def check_travel(loading, where):
    """Refuse (LoadingError, one line) a run whose load-point travel exceeds a lab apparatus'
    (``units.LAB_LIMITS["travel"]``, 10 cm): its compute time grows with the number of slip
    events, i.e. with the travel, and such a run would compute for minutes to hours with no
    output; the Python API (``stzlab.integrate.simulate``) has no such limit."""
    travel = float(loading.lp_disp_at(loading.duration))
    why = implausible("travel", travel)
    if why:
        raise LoadingError(f"{where}: a load-point travel of {why}; shorten the run or lower the velocity")


def run(args):
    for name in ("normal_stress", "velocity", "duration"):
        check_loading_value(name, getattr(args, name), "--" + name.replace("_", "-"))
    if not (math.isfinite(args.dt) and args.dt >= 0):
        raise LoadingError(f"--dt {args.dt:g} s: the output interval must be >= 0 (0 = every solver step)")
    params = params_from_args(args)
    if args.loading:
        loading = read_loading_file(args.loading, args.normal_stress)
    else:
        loading = constant_rate(velocity=args.velocity, normal_stress=args.normal_stress, duration=args.duration)
    out = pathlib.Path(args.out) if args.out else None
    t_eval = output_times(loading, args.dt or None)  # an output too big for memory is refused first
    check_travel(
        loading,
        f"--loading {args.loading} ({loading.duration:g} s)"
        if args.loading
        else f"--duration {args.duration:g} s at --velocity {args.velocity:g} µm/s",
    )
    res = simulate(params, loading, method=args.method, rtol=args.rtol, t_eval=t_eval)
    res.raise_for_status()
    table = res.table()
    n_ev = len(res.events)
    if out is None:
        table.to_csv(sys.stdout, index=False, float_format="%.10g")
    else:
        data.write(table, out)
    print(
        f"stzlab simulate: {len(table)} rows, {n_ev} slip event(s), {res.stats['nsteps']} steps, "
        f"{res.wall_time:.2f} s ({res.method}, rtol={res.rtol:g})" + (f" -> {out}" if out else ""),
        file=sys.stderr,
    )
    return 0
