"""stzlab.events.values: the catalogue's friction follows the stress levels of the same row.

mu_peak and mu_drop are friction at the peak and trough levels (definitions.friction_at),
so on a constant normal stress sigma, mu_peak = shear_stress_peak / sigma and mu_drop =
stress_drop / sigma exactly, in the lab catalogue (a synthetic record, a simulated one read
as a lab record) and the model's native catalogue alike. One-sided means over the window put
mu_drop below stress_drop / sigma (1.3 % here at smooth = 1 s, 21 % on the record of issue
27): the stick reloads and the slip decays inside the window.
"""

import numpy as np
import pytest

from stzlab import events
from stzlab.events import definitions
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.testing import synthetic

SIGMA = 8.0


def _check_levels(cat, sigma=SIGMA, rtol=1e-9):
    assert len(cat) >= 3
    np.testing.assert_allclose(cat["mu_peak"], cat["shear_stress_peak"] / sigma, rtol=rtol)
    np.testing.assert_allclose(cat["mu_drop"], cat["stress_drop"] / sigma, rtol=rtol)
    trough = definitions.mu_trough(cat["mu_peak"], cat["mu_drop"])
    np.testing.assert_allclose(trough, cat["shear_stress_trough"] / sigma, rtol=rtol)


@pytest.mark.parametrize("smooth", [None, 1.0, 0.05])
def test_a_synthetic_record_on_a_constant_normal_stress(smooth):
    table = synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=200.0, normal_stress=SIGMA)).table
    table = table.assign(normal_stress=SIGMA)  # the applied stress, constant
    cat = events.detect(table) if smooth is None else events.detect(table, smooth=smooth)
    _check_levels(cat)


def test_a_record_with_a_friction_column_and_no_normal_stress():
    # another shape: friction and shear stress logged, the normal stress not (sigma = 5 MPa)
    table = synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=200.0, normal_stress=5.0)).table
    table = table.assign(mu=table["shear_stress"] / 5.0).drop(columns=["normal_stress"])
    _check_levels(events.detect(table), sigma=5.0)


@pytest.fixture(scope="module")
def simulated():
    sim = simulate(
        load_params("table1-r0x10"), constant_rate(velocity=5.0, normal_stress=SIGMA, duration=80.0), dt=2e-3
    )
    assert sim.ok
    return sim


def test_a_simulated_record_lab_and_model_catalogues(simulated):
    _check_levels(events.native_catalogue(simulated), rtol=1e-6)
    lab = events.detect(simulated.table())
    _check_levels(lab, rtol=1e-6)
    native = events.native_catalogue(simulated)
    np.testing.assert_allclose(lab["mu_drop"], native["mu_drop"], rtol=2e-3)


def test_min_mu_drop_selects_by_the_catalogue_s_mu_drop():
    # the rule and the column are one value: a threshold just above the smallest mu_drop
    # removes exactly that event, one just below keeps every event
    table = synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=200.0, normal_stress=SIGMA, cv=0.3)).table.assign(
        normal_stress=SIGMA
    )
    cat = events.detect(table)
    smallest = float(cat["mu_drop"].min())
    assert len(events.detect(table, min_mu_drop=smallest * (1 - 1e-6))) == len(cat)
    kept = events.detect(table, min_mu_drop=smallest * (1 + 1e-6))
    assert len(kept) == len(cat) - 1 and float(kept["mu_drop"].min()) > smallest
