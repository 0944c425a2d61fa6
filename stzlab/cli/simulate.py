"""``stzlab simulate``: integrate the STZ model under a loading history, write a table."""

import math
import pathlib
import sys

from .. import data
from ..data.formats import text as text_format
from ..data.unit_names import normalise_unit
from ..errors import DataError, LoadingError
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
        help="piecewise loading: columns duration [s], velocity [µm/s], optional normal_stress [MPa] "
        "(comma, tab, semicolon or space separated; other units named in the header or a units row "
        "are converted); one row per segment (overrides --velocity/--duration)",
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
#: lines of a loading file read at most (one segment a line; a lab protocol has tens)
MAX_LOADING_LINES = 100_000


def _layout(path):
    """The header of a loading file as the data readers read a table's (``data.formats.text.layout``:
    comma, tab, semicolon or whitespace separated; units in the names, ``duration [s]``, or
    in a units row; a decimal comma), with {column: factor to its lab unit}. A unit of the
    wrong kind, or one stzlab does not know, is refused in one line."""
    try:
        lay = text_format.layout(path)
    except DataError as exc:  # it names the file
        raise LoadingError(str(exc)) from None
    names = lay["names"]
    missing = [c for c in ("duration", "velocity") if c not in names]
    if missing:
        raise LoadingError(
            f"{path}: missing column(s) {', '.join(missing)}; found {', '.join(lay['raw'])}; "
            "expected duration [s], velocity [µm/s], optional normal_stress [MPa]"
        )
    extra = [c for c in names if c not in LOADING_COLUMNS]
    if extra:
        raise LoadingError(f"{path}: unknown column(s) {', '.join(extra)}; expected duration, velocity, normal_stress")
    factors = {}
    for col in names:
        stored = lay["stored"].get(col)
        unit, factor = normalise_unit(stored) if stored else (LOADING_COLUMNS[col], 1.0)
        if unit != LOADING_COLUMNS[col]:
            raise LoadingError(
                f"{path}: column {col} has unit {stored!r}; expected a unit convertible to {LOADING_COLUMNS[col]}"
            )
        factors[col] = factor
    return lay, factors


def _loading_rows(path):
    """(line number, {column: value in its lab unit or text}) of each segment row of a loading
    file; '#' and blank lines are skipped. A row with more or fewer fields than the header is
    an error."""
    lay, factors = _layout(path)
    lines = text_format.read_head(path, MAX_LOADING_LINES)
    header = lay["names"]
    body = [
        (n, text_format.split(line, lay["sep"]))
        for n, line in enumerate(lines, start=1)
        if n > lay["skip"] and line.strip() and not line.lstrip().startswith("#")
    ]
    if not body:
        raise LoadingError(f"{path}: no segments (the table has a header but no rows)")
    for n, row in body:
        if len(row) != len(header):
            raise LoadingError(
                f"{path}: line {n} has {len(row)} fields, the header has {len(header)} ({','.join(lay['raw'])})"
            )
        cells = (c.replace(",", ".") if lay["decimal"] == "," else c for c in row)
        yield n, {col: (c, factors[col]) for col, c in zip(header, cells)}


def read_loading_file(path, default_normal_stress_mpa):
    """Loading from a table of segments: duration [s], velocity [µm/s], optional normal_stress
    [MPa], each in its lab unit or in the unit its header names (converted).

    Every problem names file, line and column, with values in lab units."""
    segs = []
    for i, (n, row) in enumerate(_loading_rows(path), start=1):
        values = {}
        for col in LOADING_COLUMNS:
            where = f"{path}: line {n} (segment {i}), {col}"
            if col not in row:
                values[col] = default_normal_stress_mpa
                continue
            text, factor = row[col]
            try:
                value = float(text) * factor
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
