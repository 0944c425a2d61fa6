"""Plausibility of a tidy table's physical columns, and a constant normal stress.

Readers convert names and units; they cannot know whether a column called ``NormStress``
really holds the applied normal stress in MPa. :func:`check` compares each canonical
column's median with the range a biaxial or triaxial lab record can hold and returns one
warning line per doubt (the CLI prints them on stderr): friction outside 0-5, a normal
stress <= 0 or orders of magnitude too small for the shear stress, a column whose size
suggests other units, a time step that suggests time in ms read as s (the catalogue's
counterpart: ``stzlab.events.doubts``); every doubt about the normal-stress column is one line
(:func:`normal_stress_doubt`). :func:`with_normal_stress` replaces the normal stress by a
constant given by the user (``--normal-stress MPA``), keeping the file's column under another
name. :func:`said_once` folds a command's own notes about a doubted column (the detector's)
into the doubt's line, so that each problem reaches the user once.
"""

import math

import numpy as np

from ..errors import DataError
from ..recordmeta import record_meta, with_record_meta
from ..units import LAB_LIMITS, MU_IMPLAUSIBLE, TIME_UNIT_HINT, implausible

#: canonical column -> (low, high) plausible magnitude of its median, in its unit (the
#: shared lab limits of :data:`stzlab.units.LAB_LIMITS`, and friction)
RANGES = {**{c: LAB_LIMITS[c][:2] for c in ("shear_stress", "normal_stress", "layer_thickness")}, "mu": (0.0, 5.0)}
_UNITS = {**{c: LAB_LIMITS[c][2] for c in ("shear_stress", "normal_stress", "layer_thickness")}, "mu": ""}
#: the columns ``check`` looks at (a table of these alone gives the same warnings)
COLUMNS = ("shear_stress", "normal_stress", "layer_thickness", "mu")
MU_RANGE = (0.0, 5.0)  # friction a lab record can show


def _median(table, name):
    if name not in table.columns:
        return None
    v = np.asarray(table[name], dtype=float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else None


def check(table):
    """Warning lines (possibly none) about implausible values in ``table``, one line per
    column: every doubt about the normal-stress column is one line (:func:`normal_stress_doubt`)."""
    out = [_range_doubt(table, name) for name in RANGES if name not in ("mu", "normal_stress")]
    out = [line and f"{line}: are its units right?" for line in out]
    out.insert(1, normal_stress_doubt(table))
    mu = _median(table, "mu")
    if mu is not None and not MU_RANGE[0] <= mu <= MU_RANGE[1]:
        out.append(f"friction mu has median {mu:.3g}, outside {MU_RANGE[0]:g}-{MU_RANGE[1]:g}")
    return [line for line in out if line] + time_doubts(table)


def _range_doubt(table, name):
    """'has median ... outside ...' of one column, or None."""
    med = _median(table, name)
    lo, hi = RANGES[name]
    if med is None or lo <= abs(med) <= hi:
        return None
    return f"column {name!r} has median {med:.3g} {_UNITS[name]}, outside the plausible {lo:g}-{hi:g} {_UNITS[name]}"


def normal_stress_doubt(table):
    """The one warning line about a normal-stress column that is not the applied normal
    stress in MPa (median outside the lab range, rows <= 0, shear/normal stress outside
    friction's 0-5), or None when it looks right or is absent. A fit that needs the normal
    stress refuses such a record up front (``stzlab report``)."""
    if "normal_stress" not in table.columns:
        return None
    parts = [_range_doubt(table, "normal_stress")]
    sn = np.asarray(table["normal_stress"], dtype=float)
    bad = np.flatnonzero(~(sn > 0))
    if bad.size:
        parts.append(f"column 'normal_stress' is <= 0 (or not a number) in {bad.size} row(s), first data row {bad[0]}")
    mu = derived_mu(table)
    if mu is not None and not MU_RANGE[0] <= mu <= MU_RANGE[1]:
        parts.append(
            f"friction shear_stress/normal_stress has median {mu:.3g}, outside {MU_RANGE[0]:g}-{MU_RANGE[1]:g}"
        )
    parts = [p for p in parts if p]
    if not parts:
        return None
    if len(parts) == 1 and bad.size:
        hint = ": friction cannot be derived there (give --normal-stress MPA for a constant)"
    elif len(parts) == 1 and parts[0].startswith("column"):
        hint = ": are its units right?"
    else:
        hint = (
            ": the normal-stress column does not look like the applied stress in MPa "
            "(give --normal-stress MPA or --columns normal_stress=NAME)"
        )
    text = "; ".join(parts)
    return text + hint


_MS_HINT = TIME_UNIT_HINT


def time_doubts(table):
    """A doubt (a list of at most one line) when the median time step [s] of ``table`` is
    beyond ``LAB_LIMITS["time_step"]``: a 1 Hz log whose time is in ms reads as 1000 s steps,
    a 100 Hz one as 0.1 Hz."""
    if "time" not in table.columns or len(table) < 2:
        return []
    step = np.diff(np.asarray(table["time"], dtype=float))
    step = step[np.isfinite(step)]
    if not step.size:
        return []
    median = float(np.median(step))
    if implausible("time_step", median) is None:
        return []
    low, high, unit = LAB_LIMITS["time_step"]
    return [
        (
            f"column 'time' has a median step of {median:.3g} {unit} ({1 / median:.3g} Hz), outside "
            f"the {low:g}-{high:g} {unit} a lab logger samples at: {_MS_HINT}"
        )
    ]


def derived_mu(table):
    """Median of shear_stress / normal_stress over rows with positive normal stress, or None."""
    if "shear_stress" not in table.columns or "normal_stress" not in table.columns:
        return None
    tau = np.asarray(table["shear_stress"], dtype=float)
    sn = np.asarray(table["normal_stress"], dtype=float)
    ok = (sn > 0) & np.isfinite(tau)
    return float(np.median(tau[ok] / sn[ok])) if ok.any() else None


def with_normal_stress(table, mpa):
    """``table`` with a constant ``normal_stress`` of ``mpa`` MPa; the file's own column,
    if any, is kept as ``normal_stress_file``. Raises DataError for a value that is not a
    finite number > 0."""
    value = float(mpa)
    if not (math.isfinite(value) and value > 0):
        raise DataError(f"--normal-stress {mpa!r}: must be a finite number > 0 (MPa)")
    if not math.isfinite(value * 1e6 * MU_IMPLAUSIBLE):  # in Pa, and times any friction
        raise DataError(f"--normal-stress {mpa!r}: too large to compute with (MPa)")
    why = implausible("normal_stress", value)
    if why:  # a value typed by hand: refused, not warned (the same limits as simulate's)
        raise DataError(f"--normal-stress {mpa!r}: {why}; give it in MPa (e.g. 8 for 8e6 Pa)")
    meta = record_meta(table)
    out = table.copy()
    if "normal_stress" in out.columns:
        out = out.rename(columns={"normal_stress": "normal_stress_file"})
    out["normal_stress"] = value
    derived = dict(meta.derived or {})
    notes = [f"normal_stress set to the constant {value:g} MPa (--normal-stress)"]
    if "mu" in out.columns and ("shear_stress" in derived or "shear_stress" not in out.columns):
        out["shear_stress"] = out["mu"].to_numpy(dtype=float) * value  # friction x the applied stress
        derived["shear_stress"] = "mu * normal_stress"
        notes.append(f"shear_stress = mu × {value:g} MPa (the record has friction, no shear stress)")
    elif "mu" in derived and "shear_stress" in out.columns:
        out["mu"] = out["shear_stress"].to_numpy(dtype=float) / value
    units = dict(meta.units)
    if "normal_stress" in units:
        units["normal_stress_file"] = units["normal_stress"]
    units["normal_stress"] = "MPa"
    if "shear_stress" in derived:
        units["shear_stress"] = "MPa"
    return with_record_meta(out, meta.with_warnings(*notes), derived=derived, units=units)


#: what a warning line is about: the stress columns the reader's doubts and the detector's
#: notes both speak of (a line naming none of them is said as it is)
_SUBJECTS = {"normal_stress": ("normal_stress", "normal-stress"), "shear_stress": ("column 'shear_stress'",)}
#: consequences a command's note adds to a doubt about the same column
_CONSEQUENCES = ("mu omitted",)


def _subject(line):
    return next((name for name, marks in _SUBJECTS.items() if any(m in line for m in marks)), None)


def said_once(doubts, notes):
    """The warning lines a user sees for one record: the reader's plausibility ``doubts``
    (one per column, ``data.plausible.check``) and a command's own ``notes`` about the same
    record (e.g. the detector's), each problem one line, said once. A note about a column a
    doubt already names is folded into that doubt (what the command did about it, 'mu
    omitted', is kept); repeated lines are said once."""
    lines = list(dict.fromkeys(doubts))
    covered = {_subject(d): i for i, d in enumerate(lines) if _subject(d)}
    for note in dict.fromkeys(notes):
        subject = _subject(note)
        if subject not in covered:
            if note not in lines:
                lines.append(note)
            continue
        i = covered[subject]
        for what in _CONSEQUENCES:
            if what in note and what not in lines[i]:
                lines[i] += f"; {what}"
    return lines
