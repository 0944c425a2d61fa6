"""Options shared by several sub-commands, and every command's paths declared to the output policy.

A sub-command adds its file arguments with ``add_input`` / ``add_output`` instead of
``add_argument``. Each such argument carries a :class:`PathSpec`; ``check_paths(args)``
(called by ``stzlab.cli.main`` before the command runs) checks every input and output
against the policy of ``stzlab.data.writers``, and ``path_specs(parser)`` lets the contract
test enumerate them.
"""

import math
import os
import sys
from dataclasses import dataclass

from ..data import check_input_file, writers
from ..errors import DataError, LoadingError
from ..model.presets import is_preset, load_params, parse_assignments, presets
from ..recordmeta import record_meta
from ..units import LAB_LIMITS, implausible

#: what each writer can produce
TABLE = writers.TABLE_SUFFIXES
JSON = (".json",)
JSONL = (".jsonl",)
FIGURE = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg")


@dataclass(frozen=True)
class PathSpec:
    """One path argument: role 'in' or 'out'; kind 'file', 'dir' or 'preset' (a preset name
    or a file); suffixes the writer can produce (outputs; None = any); label for messages;
    products (an output directory): ``products(args)`` names the files the command writes in
    it, each checked like an output file (neither an input nor linked to one)."""

    role: str
    kind: str = "file"
    suffixes: tuple = None
    label: str = ""
    products: object = None


def _add(parser, flags, spec, kw):
    action = parser.add_argument(*flags, **kw)
    label = action.option_strings[0] if action.option_strings else (action.metavar or action.dest.upper())
    spec = PathSpec(spec.role, spec.kind, spec.suffixes, label, spec.products)
    action.path_spec = spec
    known = parser.get_default("_paths") or ()
    parser.set_defaults(_paths=known + ((action.dest, spec),))
    return action


def add_input(parser, *flags, kind="file", **kw):
    """``add_argument`` for a file (or directory, or preset-or-file) the command reads."""
    return _add(parser, flags, PathSpec("in", kind), kw)


def add_output(parser, *flags, suffixes=None, kind="file", products=None, **kw):
    """``add_argument`` for a file (or directory) the command writes; for a directory,
    ``products(args)`` gives the names of the files written in it (see PathSpec)."""
    return _add(parser, flags, PathSpec("out", kind, suffixes, products=products), kw)


def path_specs(parser):
    """[(action, PathSpec)] of one (sub-)parser's path arguments."""
    return [(a, a.path_spec) for a in parser._actions if hasattr(a, "path_spec")]


def _values(args):
    for dest, spec in getattr(args, "_paths", ()):
        value = getattr(args, dest, None)
        for v in value if isinstance(value, list) else ([] if value is None else [value]):
            yield spec, os.fspath(v)
            if spec.kind == "dir" and spec.products is not None:
                for name in spec.products(args):  # each file written in the directory, as a file output
                    yield PathSpec("out", "product", None, spec.label), os.path.join(os.fspath(v), name)


def _check_input(spec, path):
    if spec.kind == "preset" and is_preset(path):
        return False  # a preset name, not a path
    where = f"{spec.label} {path}" if spec.label.startswith("-") else path
    if spec.kind == "dir":
        if os.path.exists(path) and not os.path.isdir(path):
            raise DataError(f"{where}: is a file, expected a directory")
        if not os.path.isdir(path):
            raise DataError(f"{where}: no such directory")
        return True
    if not os.path.exists(path) and spec.kind == "preset":
        raise DataError(f"{where}: no preset or file of that name; presets: {', '.join(presets())}")
    check_input_file(path, where)
    if not os.access(path, os.R_OK):
        raise DataError(f"{where}: not readable")
    return True


def _check_dir_output(spec, path):
    """An output directory: an existing directory, or one the command creates inside an
    existing, writable parent (never a chain of missing directories, as for file outputs)."""
    where = f"{spec.label} {path}"
    probe = os.path.realpath(path)
    if os.path.exists(probe) and not os.path.isdir(probe):
        raise DataError(f"{where}: is a file, expected a directory")
    if not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if not os.path.isdir(parent):
            raise DataError(f"{where}: the directory {parent} does not exist; create it first")
        probe = parent
    if not os.access(probe, os.W_OK | os.X_OK):
        raise DataError(f"{where}: directory {probe} is not writable")


def check_paths(args):
    """Apply the output policy to every declared path of the parsed command ``args``.

    Inputs must be readable files (directories where declared); outputs must pass
    ``writers.check_output`` and be neither an input nor another output (links count).
    Raises DataError naming the option, before the command does any work."""
    inputs, outputs = [], []
    for spec, path in _values(args):
        if spec.role == "in":
            if _check_input(spec, path):
                inputs.append((spec, path))
        else:
            outputs.append((spec, path))
    for n, (spec, path) in enumerate(outputs):
        where = f"{spec.label} {path}"
        if spec.kind == "dir":
            _check_dir_output(spec, path)
            continue
        for other, given in inputs + outputs[:n]:
            if other.kind != "dir" and writers.same_file(path, given):
                what = "the input" if other.role == "in" else "the output"
                raise DataError(
                    f"{_written(spec, path)} is the same file as {what} {other.label} {given}; choose another name"
                )
        if spec.kind != "product" or os.path.isdir(os.path.dirname(path) or "."):
            writers.check_output(path, spec.suffixes, label=where)


def _written(spec, path):
    """How a refused output is named: '--out x.csv:', or for a file written in an output
    directory '--out DIR: writes DIR/x.html, which'."""
    if spec.kind == "product":
        return f"{spec.label} {os.path.dirname(path) or '.'}: writes {path}, which"
    return f"{spec.label} {path}:"


def add_param_options(parser):
    """--params PRESET|FILE and repeatable --param NAME=VALUE."""
    add_input(
        parser,
        "--params",
        kind="preset",
        metavar="PRESET|FILE",
        default=None,
        help="parameter preset name (see `stzlab params --list`) or JSON file {symbol: value} (SI)",
    )
    parser.add_argument(
        "--param",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="override one parameter (paper symbol, Table 1 SI units); repeatable",
    )


def params_from_args(args):
    """STZParams from --params and --param."""
    return load_params(args.params, parse_assignments(args.param))


#: loading quantities at the CLI: lab unit, lower bound, whether the bound is allowed
LOADING_LIMITS = {"normal_stress": ("MPa", 0.0, False), "velocity": ("µm/s", 0.0, True), "duration": ("s", 0.0, False)}


def check_loading_value(name, value, where):
    """Raise LoadingError unless ``value`` (lab units, see LOADING_LIMITS) is a finite,
    physical value whose SI form is finite too; the message names ``where`` and the unit."""
    unit, low, inclusive = LOADING_LIMITS[name]
    rule = f"must be {'>=' if inclusive else '>'} {low:g} {unit}"
    if not (isinstance(value, (int, float)) and math.isfinite(value)):
        raise LoadingError(f"{where}{_sep(where)}{_shown(value)}: must be a finite number of {unit}")
    if not (value >= low if inclusive else value > low):
        raise LoadingError(f"{where}{_sep(where)}{_shown(value)} {unit}: {rule}")
    if not math.isfinite(value * 1e6):  # MPa -> Pa; µm/s * s stays finite in µm
        raise LoadingError(f"{where}{_sep(where)}{_shown(value)} {unit}: too large to compute with")
    why = implausible(name, value) if name in LAB_LIMITS and value > 0 else None
    if why:  # the same lab limits as the Loading constructors and the readers
        raise LoadingError(f"{where}{_sep(where)}{why}; give it in {unit}")
    return float(value)


def _shown(value):
    return f"{value:g}" if isinstance(value, (int, float)) else repr(value)


def _sep(where):
    return "" if where.endswith("=") else " "


#: the readers a reading command can be told to use (--format)
READERS = ("look", "xlook_ascii", "text", "generic", "parquet")


def add_record_options(p, file=True):
    """--format, --columns ROLE=NAME,... and --normal-stress MPA (and FILE): what every
    command reading a record accepts (``read``, ``info``, ``reduce``, ``events``, ``fit``)."""
    if file:
        add_input(p, "file", metavar="FILE", help="data file (look binary, xlook ASCII, CSV/TSV, Parquet)")
    p.add_argument("--format", choices=READERS, default=None, help="reader to use (default: detected from the content)")
    p.add_argument(
        "--columns",
        default=None,
        metavar="ROLE=NAME[:UNIT],...",
        help="which column holds which role, e.g. time=t_s,shear_stress=Shr2:kPa or "
        "lp_disp='Displ(microns)'; a unit after the last ':' overrides the one its name or "
        "units row gives (other columns keep their aliases; docs/io.md)",
    )
    p.add_argument(
        "--normal-stress",
        type=float,
        default=None,
        metavar="MPA",
        help="constant normal stress [MPa] for records whose normal-stress column is "
        "absent or not the applied stress (the recorded column is kept under "
        "another name, docs/io.md)",
    )


def read_for_command(path, args, require=("time",), command=None, defer=False, format=None, quiet=False):
    """Table from ``path`` with the record options of ``args`` (--format, --columns,
    --normal-stress) applied; every plausibility warning (``stzlab.data.plausible``) goes to
    stderr as one line prefixed by the command, at once or, with ``defer``, as a Python
    warning that ``stzlab.cli.main`` prints only when the command succeeds (a command that
    can still fail after reading, such as a fit, then reports only its error). A required
    shear stress that only a constant --normal-stress can give (a friction-only record) is
    formed from it. ``format``: a ``Format`` the command has already resolved (else --format,
    else detected), so the file is sniffed once. ``quiet``: not said here
    (``attrs["plausibility"]`` holds them)."""
    from .. import data

    fmt = format if format is not None else getattr(args, "format", None)
    table = data.read_record(
        path,
        format=fmt,
        columns=getattr(args, "columns", None),
        require=require,
        normal_stress=getattr(args, "normal_stress", None),
    )
    if quiet:  # the caller says them (with its own notes: ``said_once``)
        return table
    if defer:
        import warnings

        for line in record_meta(table).plausibility:
            warnings.warn(f"{path}: {line}", UserWarning, stacklevel=2)
    else:
        _print_doubts(list(record_meta(table).plausibility), path, command or getattr(args, "command", None))
    return table


def plausibility(table, path, command):
    """Plausibility warnings of ``table`` (``stzlab.data.plausible``), each printed to stderr
    as one line prefixed by the command; returns them (they go into the output's attrs)."""
    from ..data import plausible

    return _print_doubts(plausible.check(table), path, command)


def _print_doubts(doubts, path, command):
    for line in doubts:
        print(f"stzlab {command or 'stzlab'}: warning: {path}: {line}", file=sys.stderr)
    return doubts
