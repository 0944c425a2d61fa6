"""Hard cases for the integrators (issue: speed against error).

For each case the compiled radau5 (the default method) at the default tolerance and scipy's
Radau, an independent implementation, at a tight tolerance must agree on the final state and on
the number of slip events; the unphysical case must be refused by every method.
"""

import numpy as np
import pytest

from stzlab import loading as L
from stzlab.integrate import DEFAULT_METHOD, simulate
from stzlab.model.presets import load_params

V = 5.0  # load-point velocity [µm/s]
FAST = "radau5"
#: scipy Radau's tolerance for the reference: on every case its final state agrees with rtol 1e-11 to
#: 3e-11 (measured), six decades inside the 1e-5 asserted, at a third of the CPU time
REFERENCE_RTOL = 1e-9

CASES = {
    # name: (preset, overrides, loading)
    "chi_near_chihat0": ("table1", {"chi_init": 0.299}, L.constant_rate(velocity=V, normal_stress=8.0, duration=60.0)),
    "chi_above_chihat0": ("table1", {"chi_init": 0.36}, L.constant_rate(velocity=V, normal_stress=8.0, duration=60.0)),
    "q_above_q0_at_start": (
        "table1",
        {"chi_init": 1.0, "mu_init": 2.0},
        L.constant_rate(velocity=V, normal_stress=50.0, duration=20.0),
    ),
    "p_50MPa": ("table1", {}, L.constant_rate(velocity=V, normal_stress=50.0, duration=100.0)),
    "p_0.5MPa": ("table1", {}, L.constant_rate(velocity=V, normal_stress=0.5, duration=100.0)),
    "mu_init_far_above_mu0": (
        "table1",
        {"mu_init": 3.0},
        L.constant_rate(velocity=V, normal_stress=8.0, duration=30.0),
    ),
    "velocity_step_x10": (
        "table1",
        {},
        L.velocity_steps(velocities=[V, 10 * V], durations=[120.0, 30.0], normal_stress=8.0),
    ),
    "velocity_step_x100": (
        "table1",
        {},
        L.velocity_steps(velocities=[V, 100 * V], durations=[120.0, 10.0], normal_stress=8.0),
    ),
    "hold_1000s": ("table1", {}, L.slide_hold_slide(velocity=V, slide=120.0, holds=[1000.0], normal_stress=8.0)),
    "r_0": ("table1-r0x10", {"r": 0.0}, L.constant_rate(velocity=V, normal_stress=8.0, duration=60.0)),
    "r_10": ("table1-r0x10", {"r": 10.0}, L.constant_rate(velocity=V, normal_stress=8.0, duration=100.0)),
    "yield_surface_start": (
        "table1",
        {"mu_init": 0.2578},
        L.constant_rate(velocity=V, normal_stress=8.0, duration=20.0),
    ),
    "vibrated_rho": ("table1", {"rho": 0.5}, L.constant_rate(velocity=V, normal_stress=8.0, duration=60.0)),
}


@pytest.fixture(scope="module")
def references():
    return {}


def _reference(name, cache):
    if name not in cache:
        preset, over, load = CASES[name]
        cache[name] = simulate(
            load_params(preset, over), load, method="Radau", rtol=REFERENCE_RTOL, t_eval=[load.duration]
        )
    return cache[name]


@pytest.mark.parametrize("name", sorted(CASES))
def test_default_method_agrees_with_tight_scipy_radau(name, references):
    assert DEFAULT_METHOD == FAST  # the compiled method is checked against scipy's, never scipy against itself
    preset, over, load = CASES[name]
    ref = _reference(name, references)
    assert ref.ok, ref.message
    res = simulate(load_params(preset, over), load, method=FAST, t_eval=[load.duration])
    assert res.ok, res.message
    assert len(res.events) == len(ref.events)
    assert np.allclose(res.y[-1, :2], ref.y[-1, :2], rtol=1e-5, atol=1e-7)
    # at constant rate the stable preset never produces stick-slip after the initial transient
    if preset == "table1" and len(load.segments) == 1:
        assert np.all(res.events.t_onset < 0.5 * load.duration)


@pytest.mark.parametrize("method", sorted({FAST, "Radau", "BDF"}))
def test_tiny_initial_chi_refused_by_every_method(method):
    res = simulate(
        load_params("table1", {"chi_init": 0.01}),
        L.constant_rate(velocity=V, normal_stress=8.0, duration=2000.0),
        method=method,
        dt=10.0,
    )
    assert res.status == -3 and "does not yield" in res.message
    assert np.all(np.abs(res.y[:, 0]) <= 10.0 + 1e-9)


def test_bdf_trial_states_never_break_the_chihat_inversion():
    """BDF's Newton iterates wander into q >= q0 and chi <= chihat0; the inversion must not throw."""
    res = simulate(
        load_params("table1-r0x10"),
        L.constant_rate(velocity=V, normal_stress=8.0, duration=30.0),
        method="BDF",
        rtol=1e-6,
        dt=1.0,
    )
    assert res.ok and len(res.events) == 1
