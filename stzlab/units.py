"""Units: named converters between SI (used inside stzlab) and lab units (at the edges),
and the glossary of canonical column names with their units.

Inside the model everything is SI: Pa, m, s. Tables that users see carry lab units
(MPa, µm, µm/s), converted only by the functions below.
"""

MPA = 1.0e6  # Pa per MPa
MICRON = 1.0e-6  # m per µm


def mpa_to_pa(x):
    """Stress in MPa -> Pa."""
    return x * MPA


def pa_to_mpa(x):
    """Stress in Pa -> MPa."""
    return x / MPA


def um_to_m(x):
    """Length in µm -> m."""
    return x * MICRON


def m_to_um(x):
    """Length in m -> µm."""
    return x / MICRON


def um_per_s_to_m_per_s(x):
    """Velocity in µm/s -> m/s."""
    return x * MICRON


def m_per_s_to_um_per_s(x):
    """Velocity in m/s -> µm/s."""
    return x / MICRON


#: Canonical column names of every stzlab table and their units ("" = dimensionless).
COLUMNS = {
    "time": "s",
    "mu": "",
    "chi": "",
    "gdot_pl": "1/s",
    "shear_stress": "MPa",
    "normal_stress": "MPa",
    "lp_disp": "µm",
    "layer_thickness": "µm",
    "slip": "µm",
    "theta": "s",
    "theta2": "s",
    "slip_rate": "µm/s",
    "nor_disp": "µm",
    "ec_disp": "µm",
    "rec": "",
    "sample_period": "1e-4 s",
}

#: One-line description of each canonical column.
DESCRIPTIONS = {
    "time": "time since the start of the record",
    "mu": "friction coefficient, shear stress / normal stress",
    "chi": "compactivity (STZ effective temperature)",
    "gdot_pl": "plastic shear rate of the shear zone",
    "shear_stress": "shear stress on the layer",
    "normal_stress": "normal stress on the layer",
    "lp_disp": "load-point displacement",
    "layer_thickness": "thickness of the gouge layer",
    "slip": "plastic slip across the shear zone (integrated state)",
    "theta": "rate-and-state state variable",
    "theta2": "second rate-and-state state variable",
    "slip_rate": "slip rate of the slider",
    "nor_disp": "normal (horizontal) displacement",
    "ec_disp": "elastically corrected load-point displacement",
    "rec": "record (row) number of the original file",
    "sample_period": "sample period of a raw look record, in ticks of 1e-4 s (docs/io.md)",
}


def unit_of(column):
    """Unit string of a canonical column, or None for a non-canonical name."""
    return COLUMNS.get(column)


#: Plausible magnitudes of lab quantities in lab units, (low, high, unit): what a biaxial or
#: triaxial friction experiment can hold. A value outside is almost surely in other units
#: (Pa given as MPa, m/s as µm/s) or a wrong column. One table for every edge: the
#: ``Loading`` constructors, ``simulate``, ``detect`` and the readers' warnings
#: (``data.plausible``). Velocity is the load-point velocity of a sliding (non-hold) segment.
#: what a doubt about a record's time scale advises (data.plausible, events.doubts)
TIME_UNIT_HINT = "is time in ms? (give its unit: a units row, or a name such as Time [ms])"

LAB_LIMITS = {
    "shear_stress": (1e-3, 2e3, "MPa"),
    "normal_stress": (1e-2, 2e3, "MPa"),
    "layer_thickness": (1.0, 1e5, "µm"),
    "velocity": (1e-4, 1e7, "µm/s"),
    # load-point travel of a whole run (``stzlab simulate``: velocity x duration summed over
    # segments): a biaxial or triaxial apparatus drives a few cm; 10 cm at 5 µm/s is 2e4 s and
    # some 30 s of compute with Table 1's events, 50 m (1e7 s) would be hours of silence
    "travel": (0.0, 1e5, "µm"),
    # time: a record's median time step (a lab logger samples at 1 Hz or faster), the median
    # recurrence of its stick-slip events, and the longest record without any event; a time
    # column in ms read as s lands beyond them (1 kHz -> a 1 s step, 10 s cycles -> 1e4 s)
    "time_step": (1e-9, 1.0, "s"),
    "recurrence": (1e-4, 1e3, "s"),
    "event_free_span": (0.0, 5e4, "s"),
}


#: a median shear over normal stress above this is no friction: the normal-stress column is not
#: a stress (a displacement, a voltage; the detector's rule, events.plan); data.plausible keeps a
#: typed --normal-stress small enough that any such ratio times it stays finite
MU_IMPLAUSIBLE = 50.0

#: largest magnitude a table cell may hold: no lab quantity comes near it in any unit, and
#: beyond it squares (variances, least squares) overflow to inf
HUGE = 1e150


def implausible(name, value):
    """Why ``value`` of quantity ``name`` (a key of LAB_LIMITS, lab units) is not a lab value,
    or None when it is plausible (the magnitude is compared, the sign is not)."""
    low, high, unit = LAB_LIMITS[name]
    if low <= abs(value) <= high:
        return None
    return f"{value:.3g} {unit} is outside the plausible {low:g}-{high:g} {unit} of a lab experiment"


#: a time step longer than this many times both of its neighbours is a gap in the record (a
#: logger dropout), not a sampling rate: the one rule of ``stzlab info`` (data.meta) and the
#: event catalogue (events.values); a slower segment's steps are each other's neighbours
GAP_FACTOR = 5.0


def gap_steps(step):
    """Boolean mask over ``step`` (a record's time steps t[i+1] - t[i] [s], numpy array): True
    where the step exceeds GAP_FACTOR times the longer of its neighbouring steps (the one
    neighbour at either end), so a lone long step among regular ones is a gap while a run
    of long steps (a slower sampling segment) is not."""
    import numpy as np

    step = np.asarray(step, dtype=np.float64)
    if step.size < 2:
        return np.zeros(step.size, dtype=bool)
    prev = np.concatenate((step[1:2], step[:-1]))
    after = np.concatenate((step[1:], step[-2:-1]))
    return step > GAP_FACTOR * np.maximum(prev, after)
