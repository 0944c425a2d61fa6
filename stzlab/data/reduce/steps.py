"""Reduction of raw lab tables: small composable steps and recorded recipes.

Every step is a pure function ``step(table, **params) -> new table`` that never changes
its input. ``apply`` runs a list of steps ({"step": name, **params}) and appends each to
``attrs["reduction"]``, so the reduction can be replayed from the output's metadata::

    reduced = apply(stzlab.data.read(raw), load_recipe("data/p655/p655_recipe.toml"))
    again = apply(stzlab.data.read(raw), record_meta(reduced).reduction)   # same table

Rows are 0-based positions in the table as it is when the step runs; a row range
``start, stop`` includes both ends and ``stop = -1`` means the last row (the xlook
convention). Units: stresses MPa, displacements and thickness µm, stiffness MPa/µm.
"""

import inspect
import json
import math
import pathlib
import tomllib

import numpy as np

from ...errors import DataError, ParameterError
from ...recordmeta import record_meta, with_record_meta
from ...units import COLUMNS
from . import xlook_steps as _xlook_steps  # steps with xlook's semantics: docs/xlook.md
from .helpers import _column, _finite_made, _row, _row_at_time, _span, _units, _with


# ------------------------------------------------------------------------------- steps
def gain(table, column, gain, to=None, unit=None, offset=0.0):
    """Raw counts -> engineering units: ``to = column * gain + offset``.

    ``gain`` [unit per count] from the lab's calibration sheet; ``to`` (default: same name)
    replaces ``column`` in place; ``unit`` defaults to the canonical unit of ``to``.
    """
    x = _column(table, column, "gain")
    to = to or column
    if to != column and to in table.columns:
        raise ParameterError(
            f"gain: to={to!r} is already a column of the table; give a new name (or rename or drop {to!r} first)"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        y = x * float(gain) + float(offset)
    _finite_made("gain", x, y, f"{column} * {gain:g} + {offset:g}")
    return _with(table, to, y, unit if unit is not None else COLUMNS.get(to, ""), replace=column)


def zero(table, column, row=None, time=None, window=0, before=None):
    """Subtract the value at ``row`` (or the row nearest ``time`` [s]) from ``column``.

    ``window`` averages rows row-window..row+window for the zero value. ``before='zero'``
    also sets the rows before ``row`` to 0 (noise before a load is applied).
    """
    if (row is None) == (time is None):
        raise ParameterError("zero: give exactly one of row= or time=")
    x = _column(table, column, "zero")
    i = _row(table, row, "zero") if row is not None else _row_at_time(table, time, "zero")
    w = int(window)
    y = x - x[max(0, i - w) : i + w + 1].mean()
    if before == "zero":
        y[:i] = 0.0
    elif before is not None:
        raise ParameterError(f"zero: before={before!r}; use 'zero' or leave it out")
    return _with(table, column, y, None)


def set_rows(table, column, start, stop, value=0.0):
    """Set ``column`` to ``value`` over rows start..stop (e.g. mu before sliding starts)."""
    x = _column(table, column, "set_rows")
    first, last = _span(table, start, stop, "set_rows")
    x[first : last + 1] = float(value)
    return _with(table, column, x, None)


def remove_offset(table, column, start, stop, hold=True):
    """Remove a transducer reset between rows ``start`` and ``stop``.

    Everything from ``stop`` on is shifted by x[start] - x[stop] so the record is
    continuous; with ``hold`` the rows in between are set to x[start].
    """
    x = _column(table, column, "remove_offset")
    first, last = _span(table, start, stop, "remove_offset")
    jump = x[last] - x[first]
    if hold:
        x[first:last] = x[first]
    x[last:] -= jump
    return _with(table, column, x, None)


def remove_spike(table, column, start, stop):
    """Replace rows strictly between ``start`` and ``stop`` by a straight line (in time,
    or in row number without a time column) joining the values at ``start`` and ``stop``.
    Values outside the spike are left as they are."""
    x = _column(table, column, "remove_spike")
    first, last = _span(table, start, stop, "remove_spike")
    axis = (
        table["time"].to_numpy(dtype=np.float64) if "time" in table.columns else np.arange(len(table), dtype=np.float64)
    )
    inside = slice(first + 1, last)
    x[inside] = np.interp(axis[inside], axis[[first, last]], x[[first, last]])
    return _with(table, column, x, None)


def elastic_correction(table, column, load, stiffness, to=None, unit=None, start=None, stop=None):
    """Remove apparatus elastic distortion from a displacement: ``to = column - load / k``.

    ``stiffness`` k in load unit per displacement unit (MPa/µm for stress and µm); a
    constant part of ``load`` only shifts the result, which a later zeroing removes.
    With ``start`` (and ``stop``, default the last row) it is xlook's ``ec`` exactly: over
    rows start..stop only, ``to = column - (load - load[start]) / k`` (so to[start] =
    column[start]); other rows keep the values ``to`` had (0 in a new column).
    """
    k = float(stiffness)
    if not np.isfinite(k) or k == 0:
        raise ParameterError(f"elastic_correction: stiffness must be finite and non-zero, got {stiffness!r}")
    x = _column(table, column, "elastic_correction")
    f = _column(table, load, "elastic_correction")
    to = to or column
    unit = unit if unit is not None else _units(table).get(column)
    if start is None:
        return _with(table, to, x - f / k, unit)
    first, last = _span(table, start, -1 if stop is None else stop, "elastic_correction")
    out = _xlook_steps.target(table, to)
    out[first : last + 1] = x[first : last + 1] - (f[first : last + 1] - f[first]) / k
    return _with(table, to, out, unit)


def layer_thickness(table, column="nor_disp", initial=4000.0, row=0, factor=-0.5, to="layer_thickness"):
    """Layer thickness [µm] from the normal (horizontal) displacement of double-direct shear.

    ``to = initial + factor * (column - column[row])``: the horizontal DCDT spans two
    layers, so each gets half (``factor`` = -0.5), and the sign makes compaction (a positive
    DCDT change) a thinner layer. ``initial`` [µm] is the thickness at ``row``.
    """
    x = _column(table, column, "layer_thickness")
    i = _row(table, row, "layer_thickness")
    return _with(table, to, float(initial) + float(factor) * (x - x[i]), "µm")


def friction(table, shear="shear_stress", normal="normal_stress", to="mu", min_normal=1.0e-3, fill=0.0):
    """Friction ``mu = shear / normal``, set to ``fill`` where normal < ``min_normal`` [MPa]
    (no load on the sample: the ratio means nothing and would divide by ~0)."""
    tau = _column(table, shear, "friction")
    sigma = _column(table, normal, "friction")
    loaded = sigma >= float(min_normal)
    mu = np.full(tau.shape, float(fill))
    np.divide(tau, sigma, out=mu, where=loaded)
    return _with(table, to, mu, "")


def detrend(table, column, start=0, stop=-1, against="time", to=None):
    """Subtract the least-squares line through ``column`` vs ``against`` over rows
    start..stop from the whole column (the paper's Fig. 6 thickness is detrended)."""
    y = _column(table, column, "detrend")
    x = _column(table, against, "detrend")
    first, last = _span(table, start, stop, "detrend")
    if last - first < 1:
        raise ParameterError("detrend: the fit range needs at least two rows")
    slope, intercept = np.polyfit(x[first : last + 1], y[first : last + 1], 1)
    return _with(table, to or column, y - (slope * x + intercept), _units(table).get(column))


def delete_rows(table, start, stop=None):
    """Drop rows start..stop (stop defaults to start); later rows move up."""
    first, last = _span(table, start, start if stop is None else stop, "delete_rows")
    keep = np.ones(len(table), dtype=bool)
    keep[first : last + 1] = False
    if not keep.any():
        raise ParameterError(f"delete_rows: rows {first}..{last} are every row of the table; nothing would be left")
    return with_record_meta(table.loc[keep].reset_index(drop=True), record_meta(table))


def rename(table, columns):
    """Rename columns ({old: new}); units follow."""
    for old in columns:
        _column(table, old, "rename")
    result = [columns.get(c, c) for c in table.columns]
    dup = sorted({c for c in result if result.count(c) > 1})
    if dup:
        raise ParameterError(
            f"rename: the table would have two columns named {dup}; rename or drop the existing one first"
        )
    out = table.rename(columns=columns)
    units = _units(table)
    return with_record_meta(out, record_meta(table), units={columns.get(c, c): units.get(c, "") for c in table.columns})


STEPS = {
    f.__name__: f
    for f in (
        gain,
        zero,
        set_rows,
        remove_offset,
        remove_spike,
        elastic_correction,
        layer_thickness,
        friction,
        detrend,
        delete_rows,
        rename,
    )
}


# ----------------------------------------------------------------------------- recipes
def check_step(spec, where="recipe"):
    """Validate one step spec ({"step": name, **params}); returns (function, params)."""
    if not isinstance(spec, dict) or "step" not in spec:
        raise ParameterError(f"{where}: each step needs a 'step' key naming one of {sorted(STEPS)}; got {spec!r}")
    name = spec["step"]
    if name not in STEPS:
        raise ParameterError(f"{where}: unknown step {name!r}; known steps: {sorted(STEPS)}")
    func = STEPS[name]
    params = {k: v for k, v in spec.items() if k != "step"}
    signature = inspect.signature(func)
    accepted = [p for p in signature.parameters if p != "table"]
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise ParameterError(f"{where}: step {name!r} has unknown parameter(s) {unknown}; accepted: {accepted}")
    missing = [
        p
        for p, v in signature.parameters.items()
        if p != "table" and v.default is inspect.Parameter.empty and p not in params
    ]
    if missing:
        raise ParameterError(f"{where}: step {name!r} is missing parameter(s) {missing}")
    for key in sorted(NUMBERS & set(params)):
        value = params[key]
        if value is not None and not (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        ):
            raise ParameterError(f"{where}: step {name!r}: {key} = {value!r} must be a finite number")
    return func, params


#: step parameters that take a number (gains, offsets, stiffnesses [MPa/µm], thicknesses [µm], times [s])
NUMBERS = {"gain", "offset", "stiffness", "initial", "factor", "value", "window", "time", "min_normal", "fill"}


def load_recipe(path):
    """Steps of a recipe file (.toml, .json, or .yaml with PyYAML): a list of
    {"step": name, **params}.

    The file holds ``[[steps]]`` tables (TOML) or a ``steps`` list (JSON, YAML); other
    top-level keys (name, description, source) document the recipe and are not used.
    Every step is validated before anything runs.
    """
    path = pathlib.Path(path)
    try:
        if path.suffix.lower() == ".toml":
            with open(path, "rb") as handle:
                content = tomllib.load(handle)
        elif path.suffix.lower() == ".json":
            content = json.loads(path.read_text(encoding="utf-8"))
        elif path.suffix.lower() in (".yaml", ".yml"):
            content = _load_yaml(path)
        else:
            raise ParameterError(f"{path}: recipe must be .toml, .json or .yaml, not {path.suffix!r}")
    except (ValueError, UnicodeDecodeError) as exc:  # TOMLDecodeError, JSONDecodeError
        if isinstance(exc, ParameterError):
            raise
        raise ParameterError(f"{path}: cannot parse recipe: {' '.join(str(exc).split())}") from None
    steps = content.get("steps") if isinstance(content, dict) else None
    if not isinstance(steps, list) or not steps:
        raise ParameterError(f"{path}: recipe has no steps; expected [[steps]] tables with a 'step' key")
    for i, spec in enumerate(steps, start=1):
        check_step(spec, where=f"{path}: step {i}")
    return steps


def _load_yaml(path):
    try:
        import yaml
    except ImportError:
        raise ParameterError(f"{path}: YAML recipes need PyYAML (not installed); use .toml or .json") from None
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ParameterError(f"{path}: cannot parse recipe: {' '.join(str(exc).split())}") from None


def apply(table, steps, where="recipe"):
    """Run ``steps`` (list of {"step": name, **params}) on ``table``; the result's
    ``record_meta(out).reduction`` is the input's plus one record per step."""
    checked = [check_step(s, where=f"{where}: step {i}") for i, s in enumerate(steps, start=1)]
    record = list(record_meta(table).reduction)
    out = table
    for i, ((func, params), spec) in enumerate(zip(checked, steps), start=1):
        try:
            out = func(out, **params)
        except (DataError, ParameterError) as exc:
            raise type(exc)(f"{where}: step {i}: {exc}") from None
        record.append({"step": spec["step"], **params})
    out = out.copy(deep=False)
    return with_record_meta(out, reduction=tuple(record))


def _plain(v):
    """``v`` with numpy scalars and tuples made the Python values tomli-w writes."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    return v


def dump_recipe(steps, comments=(), **meta):
    """TOML text of a recipe (a ``steps`` array of tables, written by tomli-w) that
    :func:`load_recipe` reads back; ``meta`` (name, description, source) become top-level
    keys, ``comments`` lines on top. Keys whose value is None are left out."""
    import tomli_w

    for spec in steps:
        check_step(spec)
    doc = {k: _plain(v) for k, v in meta.items() if v is not None}
    doc["steps"] = [{k: _plain(v) for k, v in spec.items() if v is not None} for spec in steps]
    try:
        body = tomli_w.dumps(doc)
    except TypeError as exc:
        raise ParameterError(f"recipe value cannot be written as TOML: {exc}") from None
    return "".join(f"# {c}\n" for c in comments) + body


STEPS.update(_xlook_steps.STEPS)

__all__ = sorted(set(STEPS) - set(_xlook_steps.STEPS)) + ["STEPS", "apply", "check_step", "dump_recipe", "load_recipe"]
