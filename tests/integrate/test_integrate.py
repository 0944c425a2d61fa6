"""The integrate package's contracts: the compiled dispatch against every ModelSpec, and every
registered backend returning the same segment (SegmentResult) for the same problem."""

import numpy as np
import pytest

from stzlab import loading as L
from stzlab.errors import ParameterError
from stzlab.integrate import METHODS, MODELS, simulate
from stzlab.integrate.backends import backend
from stzlab.integrate.contract import SegmentResult
from stzlab.integrate.radau import dispatch

V, P = 5e-6, 8e6  # load-point velocity [m/s] and normal stress [Pa] (SI, as spec.pack takes them)


def _states(kind, spec):
    """th and states visited by a run of the model through its nonlinear regime (STZ: stick-slip,
    RSF: a velocity step), integrated by scipy (pure-Python kernels)."""
    if spec.name == "stz":
        from stzlab.model.presets import load_params

        params, load = load_params("table1-r0x10"), L.constant_rate(velocity=5.0, normal_stress=8.0, duration=40.0)
    else:
        params, load = kind(), L.velocity_steps(velocities=[5.0, 50.0], durations=[20.0, 20.0], normal_stress=8.0)
    res = simulate(params, load, method="Radau", rtol=1e-6, dt=0.5)
    assert res.ok, res.message
    seg = load.segments[-1]
    return spec.pack(params, seg.normal_stress_si, seg.velocity_si), res.y


@pytest.mark.parametrize("kind", list(MODELS), ids=lambda k: k.__name__)
def test_compiled_dispatch_matches_every_model_spec(kind):
    """rhs, jac, event and guard reached through the model id equal the spec's Python kernels."""
    spec = MODELS[kind]
    assert spec.model_id in dispatch.KERNELS
    th, states = _states(kind, spec)
    n = spec.n_state
    assert np.ptp(states[:, 0]) > 1e-3  # the states are not all alike
    for y in states:
        f_py, f_c = np.empty(n), np.empty(n)
        J_py, J_c = np.empty((n, n)), np.empty((n, n))
        spec.rhs(0.0, y, th, f_py)
        dispatch.rhs(spec.model_id, 0.0, y, th, f_c)
        spec.jac(0.0, y, th, J_py)
        dispatch.jac(spec.model_id, 0.0, y, th, J_c)
        np.testing.assert_allclose(f_c, f_py, rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(J_c, J_py, rtol=1e-12, atol=1e-300)
        assert dispatch.event(spec.model_id, 0.0, y, th) == pytest.approx(spec.event(0.0, y, th), rel=1e-12, abs=1e-300)
        assert dispatch.guard(spec.model_id, 0.0, y, th) == spec.guard(0.0, y, th)


def test_unknown_model_id_gives_nan_and_trips_the_guard():
    y, th, out = np.ones(3), np.ones(3), np.zeros(3)
    unused = max(dispatch.KERNELS) + 1
    dispatch.rhs(unused, 0.0, y, th, out)
    assert np.all(np.isnan(out))
    assert np.isnan(dispatch.event(unused, 0.0, y, th)) and dispatch.guard(unused, 0.0, y, th) == 1


@pytest.fixture(scope="module")
def stick_slip_segment():
    from stzlab.integrate import model_spec
    from stzlab.model.presets import load_params

    params = load_params("table1-r0x10")
    spec = model_spec(params)
    th = spec.pack(params, P, V)
    y0 = np.asarray(
        spec.initial_state(params, L.constant_rate(velocity=5.0, normal_stress=8.0, duration=1.0)), dtype=float
    )
    return spec, th, y0


@pytest.mark.parametrize("method", sorted(set(METHODS) - {"LSODA"}))
def test_every_backend_returns_the_same_segment(method, stick_slip_segment):
    """One stick-slip segment (0-30 s, one slip event) through each backend against the compiled
    one at a tight tolerance: same crossings (time, direction, peak, state), same end state."""
    spec, th, y0 = stick_slip_segment
    t_out = np.linspace(0.0, 30.0, 7)
    ref = backend("radau5")(spec, th, 0.0, 30.0, y0, 1e-10, t_out, 10**6)
    res = backend(method)(spec, th, 0.0, 30.0, y0, 1e-8, t_out, 10**6)
    assert isinstance(res, SegmentResult) and res.status == 0 and res.message == "success"
    np.testing.assert_array_equal(res.t, t_out)
    assert res.y.shape == (7, spec.n_state) and res.crossing_states.shape == (len(res.crossings), spec.n_state)
    assert len(ref.crossings) == 2 and list(ref.crossings[:, 1]) == [1.0, -1.0]  # one slip: up, then down
    np.testing.assert_array_equal(res.crossings[:, 1], ref.crossings[:, 1])
    np.testing.assert_allclose(res.crossings[:, 0], ref.crossings[:, 0], atol=1e-4)
    np.testing.assert_allclose(res.crossing_states[:, :2], ref.crossing_states[:, :2], rtol=1e-4, atol=1e-6)
    assert np.isnan(res.peaks[0]) and res.peaks[1] == pytest.approx(ref.peaks[1], rel=0.05)
    assert ref.peaks[1] > 100 * spec.imposed(th)  # a fast slip
    np.testing.assert_allclose(res.y_last[:2], ref.y_last[:2], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(res.y[-1], res.y_last, rtol=1e-12)


def test_unknown_method_names_the_registered_ones():
    with pytest.raises(ParameterError, match="radau5, Radau, BDF, LSODA"):
        backend("Euler")
