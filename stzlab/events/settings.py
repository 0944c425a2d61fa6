"""The detector's settings, defined once: :class:`DetectorSettings` (what a user sets, with
units, defaults and checks) and :class:`Settings` (the effective values for one record).

``detect`` and ``detect_store`` take a DetectorSettings or its fields as keywords; the
``stzlab events`` options are generated from its fields (:func:`add_arguments`,
:func:`from_args`); the catalogue's ``attrs["settings"]`` and its JSON ``"settings"`` are
the effective :class:`Settings` (``JSON_KEYS``). Every setting is in physical units (s,
MPa, MPa/s), never in samples; how the None defaults are derived: docs/events.md §Defaults.
"""

import dataclasses
import math

import numpy as np

from ..errors import ParameterError
from . import definitions, scan

#: Defaults that are not derived from the record (docs/events.md §Defaults).
SAMPLES_PER_WINDOW = 10  # per-event values of other columns: means over 10 finest intervals
RATE_SPREADS = 3.0  # default min_rate: at least 3 x the spread of the stick stress rate


def _setting(default, unit, help, metavar=None, zero=False, cli=True):
    """A field of DetectorSettings: its default, unit ('' = dimensionless), the option's
    help and metavar (None: no command-line option), and whether 0 is allowed."""
    meta = {"unit": unit, "help": help, "metavar": metavar, "zero": zero, "cli": cli}
    return dataclasses.field(default=default, metadata=meta)


@dataclasses.dataclass(frozen=True)
class DetectorSettings:
    """What the user sets; None = derived from the record (docs/events.md §Defaults).

    Thresholds only select among candidates found independently of them, so loosening
    min_drop, min_mu_drop, min_rate, min_duration, glitch_fraction or min_separation never
    removes an event (docs/events.md §Monotone thresholds). Bad values raise
    ParameterError naming the setting and the allowed range.
    """

    min_drop: float | None = _setting(
        None,
        "MPa",
        "smallest stress drop [MPa] (default: max(10 x the record's noise, 1 %% of its stress range))",
        "MPA",
    )
    min_mu_drop: float | None = _setting(
        None, "", "smallest friction drop [-] (needs mu or normal_stress; default unused)", "MU"
    )
    min_rate: float | None = _setting(
        None,
        "MPa/s",
        "the stress must fall faster than this [MPa/s] (default: "
        "the larger of the stick loading rate and 3 x the spread of the stick stress rate)",
        "MPA_PER_S",
    )
    min_duration: float = _setting(0.0, "s", "shortest event [s] (default 0)", "S", zero=True)
    max_duration: float = _setting(
        scan.MAX_DURATION, "s", f"longest event [s] (default {scan.MAX_DURATION:g}: slower falls are relaxations)", "S"
    )
    min_separation: float = _setting(
        0.0, "s", "drops closer than this (end to next onset) are one event [s] (default 0)", "S", zero=True
    )
    smooth: float | None = _setting(
        None,
        "s",
        "averaging window [s] of the per-event values of other columns "
        "(default 10 finest sampling intervals; the detection does not use it)",
        "S",
    )
    glitch_window: float = _setting(
        scan.GLITCH_WINDOW, "s", f"longest instrument glitch rejected [s] (default {scan.GLITCH_WINDOW:g})", "S"
    )
    glitch_fraction: float = _setting(
        scan.GLITCH_FRACTION,
        "",
        f"a fast rise next to a drop of at least "
        f"this fraction of the drop marks a glitch (default "
        f"{scan.GLITCH_FRACTION:g}; larger rejects fewer)",
        "FRACTION",
    )
    slope_window: tuple = _setting(
        definitions.STICK_WINDOW,
        "",
        "part of the stick interval (fractions) over which loading_slope is fitted",
        cli=False,
    )
    stiffness: float | None = _setting(
        None, "MPa/µm", "apparatus stiffness [MPa/µm] for elastically corrected slip from lp_disp", "MPA_PER_UM"
    )

    def __post_init__(self):
        for f in dataclasses.fields(DetectorSettings):
            if f.name not in ("slope_window", "glitch_fraction"):
                _check_positive(f.name, getattr(self, f.name), f.metadata["unit"], allow_zero=f.metadata["zero"])
        fraction = self.glitch_fraction
        if not (isinstance(fraction, (int, float)) and math.isfinite(fraction) and fraction > 0):
            raise ParameterError(f"glitch_fraction = {fraction!r}: must be a finite number > 0")
        try:
            lo, hi = (float(x) for x in self.slope_window)
        except (TypeError, ValueError):
            lo = hi = math.nan
        if not 0 <= lo < hi <= 1:
            raise ParameterError(
                f"slope_window = {self.slope_window!r}: need 0 <= start < end <= 1 (fractions of the stick interval)"
            )

    @classmethod
    def of(cls, settings=None, **options):
        """``settings`` (a DetectorSettings, a {field: value} mapping, or None for the
        defaults) with ``options`` (field names) replacing its values; TypeError for a name
        that is no setting."""
        if settings is None or isinstance(settings, dict):
            return cls(**{**(settings or {}), **options})
        return dataclasses.replace(settings, **options) if options else settings

    def resolve(self, base):
        """The effective :class:`Settings` from the record defaults ``base`` (scan.Defaults):
        smooth = 10 finest intervals; min_drop = max(10 sigma, 1 % of the stress range);
        min_rate = max(stick loading rate, 3 x the spread of the stick stress rate)."""
        lo, hi = (float(x) for x in self.slope_window)
        min_rate = self.min_rate
        if min_rate is None:
            min_rate = max(base.loading_rate, RATE_SPREADS * base.rate_spread)
        return Settings(
            smooth=SAMPLES_PER_WINDOW * base.fine_interval if self.smooth is None else float(self.smooth),
            min_drop=(
                max(scan.DROP_SIGMAS * base.noise, scan.DROP_FRACTION * base.stress_level)
                if self.min_drop is None
                else float(self.min_drop)
            ),
            min_mu_drop=None if self.min_mu_drop is None else float(self.min_mu_drop),
            min_rate=float(min_rate),
            min_duration=float(self.min_duration or 0.0),
            max_duration=float(self.max_duration),
            min_separation=float(self.min_separation or 0.0),
            glitch_window=float(self.glitch_window),
            glitch_fraction=float(self.glitch_fraction),
            slope_window=(lo, hi),
            stiffness=None if self.stiffness is None else float(self.stiffness),
            noise=base.noise,
            loading_rate=base.loading_rate,
            fine_interval=base.fine_interval,
            reach=base.reach + float(self.glitch_window) - scan.GLITCH_WINDOW,
        )

    def threshold_notes(self, cfg):
        """The warning when the automatic min_rate of the effective settings ``cfg`` exceeds
        the stick loading rate: a slip slower than that (a slow-slip event) is not counted."""
        if self.min_rate is not None or not cfg.min_rate > cfg.loading_rate * (1 + 1e-9):
            return []
        return [
            f"the automatic min_rate {cfg.min_rate:.3g} MPa/s ({RATE_SPREADS:g} x the spread of the stick "
            f"stress rate) exceeds the stick loading rate {cfg.loading_rate:.3g} MPa/s: drops falling slower "
            f"than min_rate are not slip events here (set --min-rate MPA_PER_S to count them)"
        ]


DetectorSettings.__doc__ += (
    "\n    Attributes\n    ----------\n    (value as given by default: meaning; from the fields' metadata)\n"
    + "".join(
        f"    {f.name} = {f.default!r}: {f.metadata['help'].replace('%%', '%')}\n"
        for f in dataclasses.fields(DetectorSettings)
    )
)


def _record(unit, help, json=True):
    return dataclasses.field(default=math.nan, metadata={"unit": unit, "help": help, "json": json})


@dataclasses.dataclass(frozen=True)
class Settings(DetectorSettings):
    """Effective detector settings for one record: every :class:`DetectorSettings` field
    resolved (only min_mu_drop and stiffness may stay None), plus what the record gave."""

    noise: float = _record("MPa", "per-sample noise sigma")
    loading_rate: float = _record("MPa/s", "stick-phase stress rate")
    fine_interval: float = _record("s", "finest sampling interval")
    reach: float = _record(
        "s", "farthest any decision about an event looks: the overlap a chunked run needs", json=False
    )

    def __post_init__(self):
        pass  # derived values are not user input (a flat record's min_drop may be 0)


#: the effective settings a catalogue's JSON shows (lab units)
JSON_KEYS = tuple(f.name for f in dataclasses.fields(Settings) if f.metadata.get("json", True))


def _check_positive(name, value, unit, allow_zero=False):
    """ParameterError unless ``value`` (the setting ``name`` in ``unit``) is None or a
    finite number > 0 (>= 0 with ``allow_zero``)."""
    if value is None:
        return
    if not isinstance(value, (int, float, np.integer, np.floating)) or isinstance(value, bool):
        raise ParameterError(f"{name} = {value!r}: must be a number, not {type(value).__name__}")
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        want = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} = {value!r}: must be a finite number {want}" + (f" [{unit}]" if unit else ""))


def add_arguments(parser):
    """One ``--min-drop MPA``-style option per DetectorSettings field with a metavar
    (default None: the setting's own default applies)."""
    for f in dataclasses.fields(DetectorSettings):
        if f.metadata["cli"]:
            parser.add_argument(
                "--" + f.name.replace("_", "-"),
                type=float,
                default=None,
                metavar=f.metadata["metavar"],
                help=f.metadata["help"],
            )


def from_args(args):
    """The DetectorSettings of parsed command-line ``args`` (options not given: defaults)."""
    given = {
        f.name: getattr(args, f.name)
        for f in dataclasses.fields(DetectorSettings)
        if f.metadata["cli"] and getattr(args, f.name, None) is not None
    }
    return DetectorSettings(**given)
