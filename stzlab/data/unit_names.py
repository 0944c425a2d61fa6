"""Unit spellings stzlab knows in lab files: synonyms of the canonical lab units (MPa, µm,
µm/s, s) with the factor to them, applied on reading (US customary psi, ksi, in, mil too), and units that are recognised but
kept as written (bits, N, kN ...), so a header name can be told from a name with a unit.
"""

#: one pound-force per square inch [MPa] (NIST SP 811, Appendix B.8)
PSI_MPA = 6894.757293168e-6
#: one inch [µm] (exact by definition, NIST SP 811)
INCH_UM = 25400.0

#: stored unit spelling (squashed, µ kept) -> (unit, factor to that unit)
_UNIT_SYNONYMS = {
    "": ("", 1.0),
    ".": ("", 1.0),
    "-": ("", 1.0),
    "none": ("", 1.0),
    "dimensionless": ("", 1.0),
    "s": ("s", 1.0),
    "sec": ("s", 1.0),
    "secs": ("s", 1.0),
    "second": ("s", 1.0),
    "seconds": ("s", 1.0),
    "ms": ("s", 1e-3),
    "msec": ("s", 1e-3),
    "µm": ("µm", 1.0),
    "μm": ("µm", 1.0),
    "um": ("µm", 1.0),
    "micron": ("µm", 1.0),
    "microns": ("µm", 1.0),
    "mic": ("µm", 1.0),
    "mm": ("µm", 1e3),
    "m": ("µm", 1e6),
    "mpa": ("MPa", 1.0),
    "kpa": ("MPa", 1e-3),
    "pa": ("MPa", 1e-6),
    "µm/s": ("µm/s", 1.0),
    "um/s": ("µm/s", 1.0),
    "micron/s": ("µm/s", 1.0),
    "1/s": ("1/s", 1.0),
    "min": ("s", 60.0),
    "us": ("s", 1e-6),
    "µs": ("s", 1e-6),
    "gpa": ("MPa", 1e3),
    "nm": ("µm", 1e-3),
    "cm": ("µm", 1e4),
    "μm/s": ("µm/s", 1.0),
    "microns/s": ("µm/s", 1.0),
    "mm/s": ("µm/s", 1e3),
    "m/s": ("µm/s", 1e6),
    "unitless": ("", 1.0),
    "nondimensional": ("", 1.0),
    # US customary (NIST SP 811: 1 psi = 6894.757293168 Pa, 1 in = 25.4 mm exactly)
    "psi": ("MPa", PSI_MPA),
    "ksi": ("MPa", 1e3 * PSI_MPA),
    "in": ("µm", INCH_UM),
    "inch": ("µm", INCH_UM),
    "inches": ("µm", INCH_UM),
    "mil": ("µm", 1e-3 * INCH_UM),
    "mils": ("µm", 1e-3 * INCH_UM),
    "in/s": ("µm/s", INCH_UM),
    "mil/s": ("µm/s", 1e-3 * INCH_UM),
}
#: units a header may name that stzlab does not convert (kept as written)
_OTHER_UNITS = {
    "n",
    "kn",
    "mn",
    "v",
    "mv",
    "bits",
    "bit",
    "counts",
    "%",
    "°c",
    "degc",
    "k",
    "hz",
    "khz",
    "g",
    "kg",
    "bar",
    "mpa/s",
    "kn/s",
    "n/s",
    "mpa/µm",
    "mpa/um",
    "1/µm",
    "1/um",
}


def is_unit(text):
    """True when ``text`` is a unit spelling stzlab knows (converted or kept as written)."""
    key = str(text).strip().lower().replace(" ", "")
    return key in _UNIT_SYNONYMS or key in _OTHER_UNITS


def normalise_unit(unit):
    """(unit, factor) for a stored unit string; unknown spellings come back unchanged."""
    text = str(unit).strip()
    return _UNIT_SYNONYMS.get(text.lower().replace(" ", ""), (text, 1.0))
