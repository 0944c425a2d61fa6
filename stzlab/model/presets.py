"""Named parameter sets: the presets shipped in ``stzlab/presets/`` (JSON, lab-free SI values
of :class:`~stzlab.model.params.STZParams`), a set read from a file, and NAME=VALUE overrides."""

import json
import pathlib

from ..errors import ParameterError
from .params import STZParams, _coerce, _unknown_message, names

PRESET_DIR = pathlib.Path(__file__).resolve().parents[1] / "presets"


def presets():
    """Names of the bundled parameter presets."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.json"))


def is_preset(spec):
    """True when ``spec`` names a preset (``stzlab/presets/<spec>.json``); a preset name wins
    over a file of the same name, in :func:`load_params` and at the CLI."""
    return isinstance(spec, str) and "/" not in spec and (PRESET_DIR / f"{spec}.json").is_file()


def load_params(spec=None, overrides=None):
    """STZ parameters from a preset name or a JSON file of {symbol: value} (SI), plus overrides.

    Parameters
    ----------
    spec : str or path, optional
        A preset name (``presets()``: files in ``stzlab/presets``) or a JSON file. None
        means Table 1 as printed (the dataclass defaults). Keys starting with ``_`` in a
        JSON file are comments.
    overrides : dict, optional
        {symbol: value} (SI) applied on top.

    Returns
    -------
    STZParams
        The validated parameters.

    Raises
    ------
    ParameterError
        No such preset or file, unknown symbols (all listed at once) or invalid values.
    """
    values = {}
    if spec is not None:
        path = PRESET_DIR / f"{spec}.json"
        if not is_preset(spec):
            path = pathlib.Path(spec)
            if not path.exists():
                raise ParameterError(f"no preset or file {spec!r}; presets: {', '.join(presets())}")
        try:
            values = json.loads(path.read_text(encoding="utf-8"))
        except UnicodeDecodeError:
            raise ParameterError(
                f"{path}: not a parameter file (not UTF-8 text); expected JSON {{symbol: value}}"
            ) from None
        except json.JSONDecodeError as exc:
            raise ParameterError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
        if not isinstance(values, dict):
            raise ParameterError(f"{path}: expected a JSON object {{symbol: value}}")
        values = {k: v for k, v in values.items() if not k.startswith("_")}
    values.update(overrides or {})
    unknown = sorted(set(values) - set(names()))
    if unknown:
        raise ParameterError(_unknown_message(unknown))
    return STZParams(**{k: _coerce(k, v) for k, v in values.items()})


def parse_assignments(items, option="--param", example="r0=1.55e-3", unique=False):
    """['NAME=VALUE', ...] -> {NAME: VALUE} (values parsed later against the field type).

    option, example: how messages name the option; unique: a NAME given twice is an error
    (otherwise the last one wins)."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ParameterError(f"{option} {item!r}: expected NAME=VALUE, e.g. {option} {example}")
        if unique and name.strip() in out:
            raise ParameterError(f"{option} {name.strip()} is given twice; give all its values in one {option}")
        out[name.strip()] = value.strip()
    return out
