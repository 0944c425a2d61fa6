"""`paper-calibrated` checked along a path independent of the calibration (issue 22 §3).

The calibration scores sets with the compiled radau5 at rtol 1e-6 and the model-native event
catalogue. Here the preset is re-run with scipy's BDF (a different integrator, a different
code path) at rtol 1e-8 and its events are found by the lab detector (``stzlab.detect`` on the
simulated table, as on a lab record). It must stick-slip at 4, 6 and 8 MPa, slide steadily at
2 MPa, recur every 10-20 s and drop the layer by at most 16 µm on average over 4-8 MPa (the
paper: ≈ 12 µm). The full check is slow; the fast subset runs 60 s at 8 MPa under scipy's
Radau and 200 s at 2 MPa under the compiled solver, both catalogued by the lab detector.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

import stzlab
from stzlab.events import late
from stzlab.model.presets import load_params, presets
from stzlab.model.ranges import PARAMETER_RANGES, TABLE1_CLASS, identifiable_changes, preset_flags

PRESET = "paper-calibrated"


def lab_path(preset, normal_stress, duration=200.0, method="BDF", rtol=1e-8):
    """(late events, mean recurrence [s], mean thickness drop [µm]) of one run at 5 µm/s,
    integrated by scipy and catalogued by the lab detector."""
    sim = stzlab.simulate(
        load_params(preset),
        stzlab.constant_rate(velocity=5.0, normal_stress=normal_stress, duration=duration),
        method=method,
        rtol=rtol,
        dt=0.01,
    )
    assert sim.ok, sim.message
    ev = late(stzlab.detect(sim.table()))
    rec = float(np.diff(ev.t_onset).mean()) if len(ev) >= 2 else float("nan")
    return len(ev), rec, float(ev.thickness_drop.mean()) if len(ev) else float("nan")


def test_preset_is_a_parsimonious_reading_of_table1():
    params = load_params(PRESET)
    changes = identifiable_changes(params)
    assert len(changes) <= 4, changes
    # its one flag: p1 = 24.9 Pa lies below the documented 100 Pa floor of PARAMETER_RANGES (docs/model.md)
    flags = preset_flags(params)
    assert len(flags) == 1 and flags[0].startswith("p1 = 24.87 is outside its plausible range [100,"), flags
    lo, hi, _ = PARAMETER_RANGES["r"]
    assert lo <= params.r <= hi
    ref = load_params("table1")
    moved = {n for n in TABLE1_CLASS if getattr(params, n) != getattr(ref, n)}
    assert all(TABLE1_CLASS[n] == "B" for n in moved - {"r0"}), moved
    doc = json.loads(
        subprocess.run(
            [sys.executable, "-m", "stzlab", "params", "--params", PRESET, "--json"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    assert doc["_identifiable_changes"] == len(changes) and doc["_flags"] == flags


def test_every_calibrated_preset_says_what_it_was_calibrated_on():
    from stzlab.paper.base_rates import calibrated_on

    assert calibrated_on(PRESET), "paper-calibrated names its calibration targets (_calibrated_on)"
    assert not calibrated_on("table1") and not calibrated_on("table1-r0x10")
    assert not [p for p in presets() if p.startswith("pareto-")]


def test_fast_subset_stick_slip_at_8_mpa_under_scipy_and_steady_at_2_mpa_by_the_lab_detector():
    n8, rec8, th8 = lab_path(PRESET, 8.0, duration=60.0, method="Radau", rtol=1e-6)
    assert n8 >= 2 and 10.0 <= rec8 <= 20.0 and th8 <= 16.0
    n2, _, _ = lab_path(PRESET, 2.0, method=None)  # compiled radau5; the lab detector still finds no event
    assert n2 == 0


@pytest.mark.slow
@pytest.mark.parametrize("method", ["Radau", "BDF"])
def test_regime_recurrence_and_thickness_under_an_independent_solver_and_the_lab_detector(method):
    runs = {p: lab_path(PRESET, p, method=method) for p in (2.0, 4.0, 6.0, 8.0)}
    assert runs[2.0][0] == 0, runs
    for p in (4.0, 6.0, 8.0):
        n, rec, _ = runs[p]
        assert n >= 3 and 10.0 <= rec <= 20.0, (p, runs[p])
    assert np.mean([runs[p][2] for p in (4.0, 6.0, 8.0)]) <= 16.0, runs
