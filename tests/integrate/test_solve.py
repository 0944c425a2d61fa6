"""Solver: analytic limits, steady state, conservation, restarts, failure reporting."""

import numpy as np
import pytest

from stzlab import loading as L
from stzlab.errors import ParameterError, SolverError
from stzlab.integrate import DEFAULT_RTOL, simulate
from stzlab.model import steady, stz
from stzlab.model.presets import load_params

V = 5e-6  # 5 µm/s, the paper's load-point rate
V_UM = 5.0  # the same in µm/s, as the loading constructors take it


def test_elastic_loading_below_yield_is_linear_in_time():
    """Below the yield surface gdot_pl = 0: mu = mu_init + (G/p)/(1+r) v/h t (eq (6)), chi fixed."""
    p = load_params(None, {"r": 2.0})
    res = simulate(p, L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=4.0), dt=0.5)
    assert res.ok
    Gp = p.G0 - p.G1 * p.chi_init
    expected = p.mu_init + Gp / (1 + p.r) * V / p.h * res.t
    assert np.allclose(res.y[:, 0], expected, rtol=1e-9, atol=1e-12)
    assert np.all(res.y[:, 1] == p.chi_init) and np.all(res.gdot_pl == 0)


@pytest.mark.parametrize("pressure", [2e6, 8e6])
def test_late_time_state_matches_algebraic_steady_state(pressure):
    p = load_params("table1")
    res = simulate(p, L.constant_rate(velocity=V_UM, normal_stress=pressure / 1e6, duration=600.0), dt=50.0, rtol=1e-10)
    assert res.ok and len(res.events) == 0
    ((mu_ss, chi_ss),) = steady.steady_states(stz.pack(p, pressure, V))
    assert res.y[-1, 0] == pytest.approx(mu_ss, abs=1e-8)
    assert res.y[-1, 1] == pytest.approx(chi_ss, abs=1e-8)


def test_constant_G_conserves_the_elastic_budget():
    """With G constant, eq (6) integrates exactly: mu - mu_init = G0/(1+r) (v t - s_pl)/h."""
    p = load_params("table1-r0x10", {"G_law": "constant", "G0": 5.0})
    res = simulate(p, L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=60.0), dt=0.05)
    assert res.ok
    budget = p.mu_init + p.G0 / (1 + p.r) * (res.lp_disp_si - res.y[:, 2]) / p.h
    assert np.max(np.abs(res.y[:, 0] - budget)) < 1e-6


def test_plastic_slip_is_the_integral_of_the_plastic_rate():
    p = load_params("table1")
    res = simulate(
        p, L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=40.0), rtol=1e-10
    )  # adaptive output: solver steps
    assert res.ok
    integral = np.concatenate([[0], np.cumsum(np.diff(res.t) * 0.5 * (res.gdot_pl[1:] + res.gdot_pl[:-1]))]) * p.h
    assert res.y[-1, 2] == pytest.approx(integral[-1], rel=1e-4)


def test_stick_slip_preset_events_and_convergence():
    """r0 x10 at 8 MPa: periodic stick-slip; recurrence stable to 1e-6 between the default
    rtol and a 100x tighter one."""
    p = load_params("table1-r0x10")
    load = L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=75.0)
    coarse = simulate(p, load, dt=0.1)
    fine = simulate(p, load, rtol=DEFAULT_RTOL / 100, dt=0.1)
    assert coarse.ok and fine.ok
    ev_c, ev_f = coarse.events, fine.events
    assert len(ev_c) == len(ev_f) == 3
    rec_c, rec_f = np.diff(ev_c.t_onset), np.diff(ev_f.t_onset)
    assert np.all(np.abs(rec_c / rec_f - 1) < 1e-6)
    assert 15 < rec_f.mean() < 30
    assert np.all(ev_f.peak_rate_ratio > 100)  # fast slip, not creep


def test_velocity_step_and_hold_restart_cleanly():
    p = load_params("table1")
    load = L.from_table(
        durations=[150.0, 20.0, 10.0, 20.0], velocities=[V_UM, 10 * V_UM, 0.0, V_UM], normal_stresses=[8.0] * 4
    )
    res = simulate(p, load, dt=0.5)
    assert res.ok
    hold = (res.t > 170) & (res.t <= 180)
    assert np.ptp(res.lp_disp[hold]) == 0  # load point does not move during the hold
    assert res.lp_disp[-1] == pytest.approx(150 * 5 + 20 * 50 + 20 * 5)  # µm
    mu = res.y[:, 0]
    # friction relaxes during the hold (v = 0)
    assert mu[np.searchsorted(res.t, 180.0)] < mu[np.searchsorted(res.t, 170.0)]
    # direct effect: right after the up-step mu first rises elastically (mu' = G/p/(1+r)(10 gdot - gdot_pl) > 0)
    fine = simulate(p, load, t_eval=np.linspace(150.0, 150.002, 201))
    assert fine.y[:, 0].max() > fine.y[0, 0] + 1e-7
    assert fine.y[1, 0] > fine.y[0, 0]


def test_normal_stress_step_keeps_shear_stress_continuous():
    p = load_params("table1")
    res = simulate(
        p,
        L.normal_stress_steps(normal_stresses=[8.0, 6.0], durations=[100.0, 5.0], velocity=V_UM),
        t_eval=[100.0, 100.0 + 1e-12],
    )
    # mu jumps by p_old/p_new across the step (docs/model.md §4)
    assert res.ok
    full = simulate(p, L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=100.0), t_eval=[100.0])
    assert res.y[1, 0] == pytest.approx(full.y[0, 0] * 8 / 6, rel=1e-6)


def test_tiny_initial_compactivity_is_refused_not_integrated_to_nonsense():
    """chi_init = 0.01: e^{-1/chi} ~ 4e-44, the layer never yields and mu would grow without
    bound; the solver must stop with a failure status and a clear message."""
    p = load_params("table1", {"chi_init": 0.01})
    res = simulate(p, L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=1000.0), dt=1.0)
    assert not res.ok and res.status == -3
    assert "does not yield" in res.message
    assert np.all(np.abs(res.y[:, 0]) <= 10.0 + 1e-9)
    with pytest.raises(SolverError, match="does not yield"):
        res.raise_for_status()


def test_result_is_immutable():
    res = simulate(load_params(), L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=1.0), dt=0.5)
    with pytest.raises(ValueError):
        res.y[0, 0] = 1.0
    with pytest.raises(AttributeError):
        res.status = 1


def test_bad_solver_arguments():
    with pytest.raises(ParameterError, match="unknown method"):
        simulate(load_params(), L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=1.0), method="Euler")
    with pytest.raises(ParameterError, match="rtol"):
        simulate(load_params(), L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=1.0), rtol=0.5)
    with pytest.raises(ParameterError, match="dt"):
        simulate(load_params(), L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=1.0), dt=-1.0)


def test_a_velocity_step_is_not_a_slip_event():
    """At a step 5 -> 50 µm/s the imposed rate jumps above gdot_pl and the relaxation back
    crosses it; pairs spanning a segment boundary are not events (docs/model.md §8)."""
    from stzlab.integrate.crossings import pair_crossings

    p = load_params("table1")
    res = simulate(
        p,
        L.velocity_steps(velocities=[V_UM, 10 * V_UM, V_UM], durations=[150.0, 2.0, 20.0], normal_stress=8.0),
        t_eval=[170.0],
    )
    assert res.ok
    # up-crossing just after the step up, down-crossing just after the step down
    assert res.crossings[0, 0] == pytest.approx(150.0, abs=1e-3) and res.crossings[1, 0] == pytest.approx(
        152.0, abs=1e-3
    )
    assert len(pair_crossings(res.crossings, res.crossing_peaks, res.crossing_states, res.spec.state_names)) == 1
    assert len(res.events) == 0


def test_scipy_work_budget_is_a_reported_failure():
    res = simulate(
        load_params("table1-r0x10"),
        L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=50.0),
        method="LSODA",
        max_steps=20,
    )
    assert not res.ok and res.status == -1 and "budget" in res.message
    with pytest.raises(SolverError, match="budget"):
        res.raise_for_status()


def test_loose_tolerance_warns():
    with pytest.warns(UserWarning, match="event counts"):
        simulate(load_params("table1"), L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=1.0), rtol=1e-4)


def test_boundary_rows_belong_to_the_new_segment_and_times_never_repeat():
    """At a normal-stress step the output row at the step time is the state after it (so
    shear_stress = mu p is continuous), and adaptive output has no repeated times."""
    p = load_params("table1")
    load = L.normal_stress_steps(normal_stresses=[8.0, 6.0], durations=[100.0, 5.0], velocity=V_UM)
    res = simulate(p, load, t_eval=[99.0, 100.0, 101.0])
    tb = res.table()
    before = simulate(p, L.constant_rate(velocity=V_UM, normal_stress=8.0, duration=100.0), t_eval=[100.0]).table()
    assert tb.normal_stress.iloc[1] == 6.0
    assert tb.shear_stress.iloc[1] == pytest.approx(before.shear_stress.iloc[0], rel=1e-9)
    adaptive = simulate(
        p, L.velocity_steps(velocities=[V_UM, 10 * V_UM, V_UM], durations=[50.0, 5.0, 5.0], normal_stress=8.0)
    )
    assert np.all(np.diff(adaptive.t) > 0)
