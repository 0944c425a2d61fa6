"""One simulation through every path that reports event statistics gives the same numbers.

The paths (the paper's scenes, calibration targets, sweep classification) take their late
events and statistics from ``stzlab.events.stats`` over the model-native catalogue; the STZ
fit compares a record with the model by the lab detector on both sides (issue 23), and the
lab detector run on the simulated table agrees with the native catalogue to the table's
resolution.
"""

import math

import pytest

from stzlab import events
from stzlab.explore import calibrate, sweep
from stzlab.fitting import stz as fit_stz
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.paper import protocols
from stzlab.paper.measures import late_stats

P_MPA, V_UM, DURATION = 8.0, 5.0, 150.0


@pytest.fixture(scope="module")
def run():
    return protocols.stick_slip("table1-r0x10", [P_MPA], DURATION, velocity=V_UM, dt=0.05)[P_MPA]


def test_every_path_reports_the_same_late_event_statistics(run, tmp_path):
    ref = events.late_statistics(events.native_catalogue(run.sim))
    assert ref["n_late"] >= 4 and math.isfinite(ref["thickness_drop"])

    scene = late_stats(run)
    claims = calibrate.Claims((P_MPA,), V_UM, DURATION, (), "")
    cal = calibrate.run_quantities(run.params, P_MPA, claims, solver={"rtol": run.sim.rtol})  # the same solver
    point = sweep.grid({"normal_stress": [P_MPA]}, preset="table1-r0x10", duration=DURATION, velocity=V_UM)[0]
    row = sweep.run_point(point)
    record = fit_stz.record_of(run.sim.table())  # the fit's model side: the detector on the model's table
    model = fit_stz.model_statistics(run.params, record, rtol=run.sim.rtol)

    for key in ("n_late", "recurrence", "stress_drop", "thickness_drop", "mu_peak"):
        assert scene[key] == pytest.approx(ref[key], rel=1e-6), key
    assert cal.n_events == ref["n_late"]
    for key in ("recurrence", "stress_drop", "thickness_drop"):
        assert cal.value(key) == pytest.approx(ref[key], rel=1e-6), key
    assert row["n_late"] == ref["n_late"] and row["recurrence"] == pytest.approx(ref["recurrence"], rel=1e-6)
    assert row["recurrence_cv"] == pytest.approx(ref["recurrence_cv"], rel=1e-6, abs=1e-12)
    assert row["stress_drop"] == pytest.approx(ref["stress_drop"], rel=1e-6)
    # the fit's model side to the 0.05 s table's resolution (the record's sampling)
    assert model["recurrence"] == pytest.approx(ref["recurrence"], rel=2e-3)
    assert model["mu_drop"] == pytest.approx(ref["mu_drop"], rel=0.05)
    assert model["mu_trough"] == pytest.approx(ref["mu_trough"], abs=0.01)


def test_native_catalogue_agrees_with_the_lab_detector_on_the_table():
    """The lab detector on a finely sampled simulated table measures the native events."""
    params = load_params("table1-r0x10")
    sim = simulate(params, constant_rate(velocity=5.0, normal_stress=8.0, duration=80.0), dt=2e-3)
    native = events.late_statistics(events.native_catalogue(sim))
    detected = events.late_statistics(events.detect(sim.table()))
    assert detected["n_late"] == native["n_late"] >= 2
    assert detected["recurrence"] == pytest.approx(native["recurrence"], rel=1e-3)
    assert detected["stress_drop"] == pytest.approx(native["stress_drop"], rel=0.01)
    # thickness from window means of the sampled layer thickness vs h1 x the chi difference (eq 18)
    assert detected["thickness_drop"] == pytest.approx(native["thickness_drop"], rel=0.01)
