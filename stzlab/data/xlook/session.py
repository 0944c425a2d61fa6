"""Run an xlook command file ("r-file", e.g. p655_r) unchanged on a data table.

xlook numbers columns from 1 (a look file's columns in file order), rows from 0, and reads
``-1`` as the last row. :func:`run` keeps the table under keys ``c1``, ``c2``, ... while
the r-file runs, applies every command as a recipe step (:mod:`stzlab.data.reduce`, steps in
:mod:`stzlab.data.reduce.xlook_steps`), and at the end gives the columns xlook's names and units
plus stzlab's canonical names (time, lp_disp, shear_stress, normal_stress, layer_thickness,
mu) where a column means one of them. ``qi``/``qi_tool`` fits are handed to the ``fit``
callable (the CLI passes :func:`stzlab.fitting.xlook_fits.fit`; data never imports fitting),
which returns a fit result: ``to_json()`` (the entry kept in ``fits``), ``success``,
``message`` and ``details.friction`` (the model friction over the request's rows, or None).

The file must start with ``begin`` (xlook refuses it otherwise); a line starting with
``end`` stops the run, lines starting with ``#`` are comments; ``read`` is replaced by the
table given. A command xlook does not know, a malformed one or one stzlab cannot run is a
warning naming the line, and the run goes on (as xlook does); ``strict=True`` makes it an
error. docs/xlook.md lists the commands and conventions.
"""

import pathlib
from dataclasses import dataclass, field

import numpy as np

from ...errors import DataError, ParameterError
from ...recordmeta import record_meta, with_record_meta
from ...units import COLUMNS
from .. import reduce
from ..columns import ALIASES, squash
from ..reduce import xlook_steps
from ..unit_names import normalise_unit
from . import commands as cmds
from .dispatch import handler

#: columns an r-file may address (xlook: 1 .. max_col-1; look32 files hold 32)
MAX_COLUMN = 32
#: canonical names an xlook column is also given (issue 14)
CANONICAL = ("time", "lp_disp", "shear_stress", "normal_stress", "layer_thickness", "mu")


@dataclass
class Command:
    line: int
    text: str
    name: str
    args: list


@dataclass
class XlookRun:
    """Outcome of :func:`run`: the table, the replayable steps (recipe), what ran, what was
    skipped and why, warnings (``line N: `text`: why``), fit results in r-file order and the
    lines whose effect a recipe cannot replay (fits). ``steps`` replay the table without
    the fits' model columns."""

    table: object
    steps: list
    ran: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    fits: list = field(default_factory=list)
    not_replayable: list = field(default_factory=list)

    def summary(self):
        """Text for the terminal: commands run, skipped (with reasons), warnings."""
        lines = [f"{len(self.ran)} command(s) run: " + ", ".join(sorted({n for _, n in self.ran}))]
        if self.skipped:
            lines.append(f"{len(self.skipped)} skipped:")
            lines += [f"  line {ln}: {text}  ({why})" for ln, text, why in self.skipped]
        if self.warnings:
            lines.append(f"{len(self.warnings)} warning(s):")
            lines += [f"  {w}" for w in self.warnings]
        return "\n".join(lines)


def parse(path):
    """Commands of an r-file: list of Command from the line after ``begin`` up to the first
    line starting with ``end`` (text after it is not run). Comment and blank lines dropped."""
    path = pathlib.Path(path)
    try:
        text = path.read_text(encoding="latin-1")
    except OSError as exc:
        raise DataError(f"{path}: cannot read r-file: {exc.strerror or exc}") from None
    lines = text.splitlines()
    words = text.split()
    if not words or not words[0].startswith("begin"):
        raise DataError(
            f"{path}: an xlook command file must begin with 'begin' (xlook refuses "
            f"it otherwise); first word is {words[0] if words else 'missing'!r}"
        )
    first = next(i for i, ln in enumerate(lines) if ln.strip())
    out = []
    for number, raw in enumerate(lines[first + 1 :], start=first + 2):
        if raw.startswith("end"):
            break
        body = raw.strip()
        if not body or body.startswith("#"):
            continue
        tokens = body.replace(",", " ").split()
        out.append(Command(number, body, tokens[0], tokens[1:]))
    return out


class Session:
    """State of one run: the table (keys c1..), names and units by column number."""

    def __init__(self, table, names, strict, fit, commands):
        self.table, self.names, self.strict, self.fit_hook = table, names, strict, fit
        self.commands, self.position = commands, 0
        self.result = XlookRun(table=None, steps=[])
        self.stopped = False
        self.fit_keys = set()  # columns holding a fit's model: not in the recipe

    # --- columns and rows (xlook's checks)
    @property
    def n(self):
        return len(self.table)

    @staticmethod
    def key(col):
        return f"c{col}"

    def defined(self, col):
        return self.key(col) in self.table.columns

    def col_in(self, col):
        if not 1 <= col <= MAX_COLUMN:
            raise cmds.Problem(f"column {col} is outside xlook's columns 1..{MAX_COLUMN}")
        if not self.defined(col):
            raise cmds.Problem(
                f"column {col} is empty (missing column; xlook would read whatever its memory holds there)"
            )
        return self.key(col)

    def col_out(self, col):
        if not 1 <= col <= MAX_COLUMN:
            raise cmds.Problem(f"output column {col} is outside xlook's columns 1..{MAX_COLUMN}")

    def rows(self, first, last, col):
        """xlook's check_row: last = -1 (or = rows) means the last row."""
        self.col_in(col)
        if last == -1 or last == self.n:
            last = self.n - 1
        if last >= self.n:
            raise cmds.Problem(f"row out of range: last row {last} > the {self.n} rows' last ({self.n - 1})")
        if first < 0:
            raise cmds.Problem(f"row out of range: first row {first} < 0")
        if last < first:
            raise cmds.Problem(f"last row {last} comes before first row {first}")
        return first, last

    def values(self, col):
        return self.table[self.key(col)].to_numpy(dtype=np.float64)

    # --- effects
    def apply(self, c, spec, out=None, name=None, unit=None, drop=False):
        func, params = reduce.check_step(spec, where=f"line {c.line}")
        try:
            self.table = func(self.table, **params)
        except (DataError, ParameterError) as exc:
            raise cmds.Problem(str(exc)) from None
        self.result.steps.append(spec)
        used = {v for v in spec.values() if isinstance(v, str)} | set(spec.get("drop", ()))
        if used & self.fit_keys:
            self.result.not_replayable.append(c.line)
        if drop:
            self.names.pop(out, None)
        elif out is not None:
            self.label(out, name, unit)

    def label(self, col, name, unit):
        self.names[col] = (name, unit)

    def fit(self, c, request):
        if self.fit_hook is None:
            return self.skip(c, "fits need stzlab.fitting (the CLI provides it)")
        outcome = self.fit_hook(self.table, request)
        self.result.fits.append(outcome.to_json())
        self.result.not_replayable.append(c.line)
        if outcome.details.friction is not None:
            key = self.key(request.out)
            col = xlook_steps.target(self.table, key)
            col[request.first : request.last + 1] = outcome.details.friction
            self.table = self.table.copy(deep=False)
            self.table[key] = col
            self.fit_keys.add(key)
            states = "1" if request.states == 1 else "2"
            self.label(request.out, f"mod_mu{states}_{'r' if request.law == 'slip' else 'd'}", ".")
        if not outcome.success:
            self.warn(c, f"fit failed: {outcome.message}")

    def next_line(self, c):
        """The next command line, consumed (xlook reads a prompt's answer from the file)."""
        if self.position < len(self.commands):
            nxt = self.commands[self.position]
            self.position += 1
            return nxt.text
        return None

    def skip(self, c, why):
        self.result.skipped.append((c.line, c.text, why))

    def warn(self, c, why, strict=True):
        """A warning naming the line; an error with --strict unless ``strict`` is False
        (for what xlook does too, such as dividing by zero)."""
        message = f"line {c.line}: `{c.text}`: {why}"
        if self.strict and strict:
            raise DataError(f"r-file {message} (--strict)")
        self.result.warnings.append(message)

    def stop(self, c):
        self.stopped = True
        self.skip(c, "quit: the run stops here")


def _file_columns(table):
    """(table column, xlook name, unit) of the data file's columns in file order."""
    meta = record_meta(table)
    header = (meta.header or {}).get("columns")
    cols = [c for c in table.columns if c not in ("rec",)]
    if meta.time_convention and cols and cols[0] == "time":
        cols = cols[1:]  # the reader's time from sample periods: not a file column
    units = meta.units
    if header and len(header) == len(cols):
        return [(c, h["name"], h["units"]) for c, h in zip(cols, header)]
    return [(c, c, units.get(c, "")) for c in cols]


def run(table, rfile, strict=False, fit=None):
    """Run the r-file ``rfile`` on ``table`` (as read by :func:`stzlab.data.read`)."""
    commands = parse(rfile)
    columns = _file_columns(table)
    if len(columns) > MAX_COLUMN:
        raise DataError(f"{rfile}: the data has {len(columns)} columns; xlook holds {MAX_COLUMN}")
    first = {
        "step": "relabel",
        "names": {c: f"c{i}" for i, (c, _, _) in enumerate(columns, 1)},
        "drop": [c for c in table.columns if c not in {c for c, _, _ in columns}],
    }
    s = Session(
        reduce.apply(table, [first], where=str(rfile)),
        {i: (name, unit) for i, (_, name, unit) in enumerate(columns, 1)},
        strict,
        fit,
        commands,
    )
    s.result.steps.append(first)
    while s.position < len(commands) and not s.stopped:
        c = commands[s.position]
        s.position += 1
        func, matched = handler(c.name)
        if func is None:
            s.warn(c, "unknown command (xlook ignores it silently)")
            continue
        skipped = len(s.result.skipped)
        try:
            func(s, c)
        except cmds.Problem as exc:
            s.warn(c, str(exc))
            continue
        if len(s.result.skipped) == skipped:
            s.result.ran.append((c.line, matched))
    final = _final_steps(s)
    out = reduce.apply(s.table, final, where=str(rfile))
    record = tuple(record_meta(table).reduction) + tuple(s.result.steps) + tuple(final)
    s.result.steps.extend(_final_steps(s, exclude=s.fit_keys) if s.fit_keys else final)
    out = with_record_meta(out, reduction=record, rfile=str(rfile))
    s.result.table = out
    return s.result


def _final_steps(s, exclude=()):
    """Steps that give c1.. xlook's names and units and add canonical copies."""
    names, units, taken = {}, {}, set()
    for col in sorted(s.names):
        key = s.key(col)
        if key not in s.table.columns or key in exclude:
            continue
        name, unit = s.names[col]
        label = name if name not in taken and name != "" else f"{name}_col{col}"
        names[key], units[label] = label, unit
        taken.add(label)
    steps = [{"step": "relabel", "names": names, "units": units}]
    for label, unit in units.items():
        canonical = ALIASES.get(squash(label))
        if canonical in CANONICAL and canonical not in taken and normalise_unit(unit) == (COLUMNS[canonical], 1.0):
            steps.append({"step": "copy", "column": label, "to": canonical, "unit": COLUMNS[canonical]})
            taken.add(canonical)
        elif canonical == "mu" and label != "mu" and "mu" not in taken:
            steps.append({"step": "copy", "column": label, "to": "mu", "unit": ""})
            taken.add("mu")
    return steps
