"""lmfit fits of the rate-and-state spring-slider: synthetic recovery, uncertainties, errors."""

import json

import lmfit
import numpy as np
import pandas as pd
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from stzlab import loading as L
from stzlab.data.writers import write_json
from stzlab.errors import FitError
from stzlab.events.signal import binned_scatter
from stzlab.fitting import rsf as fit
from stzlab.fitting import steps
from stzlab.integrate import simulate
from stzlab.model.rsf import RSFParams

TRUE = dict(a=0.007, b=0.010, Dc=12.0, k=2e-3)  # lab units: Dc µm, k 1/µm
V1, V2 = 2.0, 20.0  # µm/s
NOISE = 2e-4


def synthetic(
    law="aging",
    n=601,
    noise=NOISE,
    seed=0,
    mu0=0.62,
    t_step=5.0,
    duration=30.0,
    t_shift=100.0,
    velocities=(V1, V2),
    durations=None,
    trend=0.0,
    **true,
):
    """Data of the RSF model with known parameters plus Gaussian noise, as a reduced table."""
    tv = dict(TRUE, **true)
    p = RSFParams(a=tv["a"], b=tv["b"], Dc=tv["Dc"] * 1e-6, k=tv["k"] * 1e6, mu0=mu0, v0=velocities[0] * 1e-6, law=law)
    durations = durations or (t_step, duration - t_step)
    load = L.velocity_steps(velocities=velocities, durations=list(durations), normal_stress=1.0)
    t = np.linspace(0, load.duration, n)
    sim = simulate(p, load, method="Radau", rtol=1e-11, t_eval=t)
    assert sim.ok
    lp = sim.lp_disp
    mu = sim.y[:, 0] + trend * lp + np.random.default_rng(seed).normal(0, noise, n)
    return pd.DataFrame({"time": t + t_shift, "lp_disp": lp + 50.0, "mu": mu})


def _within(res, names, true, n_sigma=2.0):
    for name in names:
        err = res.stderr[name]
        assert err is not None and err > 0, name
        assert abs(res.values[name] - true[name]) < n_sigma * err, (name, res.values[name], true[name], err)


@pytest.mark.parametrize("law, stiffness", [("aging", 2e-3), ("slip", None)])
def test_synthetic_recovery_within_two_standard_errors(law, stiffness):
    df = synthetic(law)
    w = steps.window_from_table(df, rows=(0, len(df)))
    res = fit.fit_rsf([w], law=law, stiffness=stiffness)
    assert res.success and not res.why_no_uncertainties
    names = ["a", "b", "Dc"] + (["k"] if stiffness is None else [])
    _within(res, names, TRUE)
    assert abs(res.values["mu0"] - 0.62) < 2 * res.stderr["mu0"]
    # residuals at the noise level: redchi ~ sigma^2
    assert res.redchi == pytest.approx(NOISE**2, rel=0.15)
    # a - b: lmfit propagates the covariance through the expression; a and b are strongly
    # correlated, so its stderr is far below either's and the truth is within 2 of them
    cov = res.lmfit.covar
    i, j = (res.lmfit.var_names.index(n) for n in ("a", "b"))
    propagated = np.sqrt(cov[i, i] + cov[j, j] - 2 * cov[i, j])
    assert res.stderr["a_minus_b"] == pytest.approx(propagated, rel=1e-6)
    assert res.stderr["a_minus_b"] < 0.5 * min(res.stderr["a"], res.stderr["b"])
    assert abs(res.values["a_minus_b"] - (TRUE["a"] - TRUE["b"])) < 2 * res.stderr["a_minus_b"]


def test_standard_errors_shrink_like_one_over_sqrt_n():
    """Four times the points over the same window -> stderr halves (same noise per point)."""
    errs = []
    for n in (301, 1201):
        w = steps.window_from_table(synthetic("aging", n=n, seed=3), rows=(0, n))
        res = fit.fit_rsf([w], law="aging", stiffness=2e-3)
        assert res.success
        errs.append(np.array([res.stderr[k] for k in ("a", "b", "Dc")]))
    ratio = errs[0] / errs[1]
    assert np.all((ratio > 1.7) & (ratio < 2.3)), ratio


def test_multi_window_fit_shares_a_b_dc_with_per_window_mu0_and_trend():
    up = synthetic("aging", seed=1, mu0=0.62, trend=2e-5)
    down = synthetic("aging", seed=2, mu0=0.65, velocities=(20.0, 2.0), durations=(2.0, 40.0), n=801, trend=-1e-5)
    wins = [steps.window_from_table(up, rows=(0, len(up))), steps.window_from_table(down, rows=(0, len(down)))]
    assert wins[1].velocities == pytest.approx((20.0, 2.0), rel=1e-6)
    res = fit.fit_rsf(wins, law="aging", stiffness=2e-3, trend=True)
    assert res.success
    _within(res, ["a", "b", "Dc"], TRUE)
    # trends are fitted per window, in lp_disp measured from the window start
    _within(
        res,
        ["mu0_0", "mu0_1", "trend_0", "trend_1"],
        {"mu0_0": 0.62, "mu0_1": 0.65, "trend_0": 2e-5, "trend_1": -1e-5},
        3.0,
    )
    assert {"mu0_0", "mu0_1", "trend_0", "trend_1"} <= set(res.values)


def test_detect_velocity_changes_with_a_hold_and_noise():
    t = np.linspace(0, 30, 3001)
    v = np.where(t < 10, 3.0, np.where(t < 18, 0.0, 30.0))
    lp = np.concatenate([[0], np.cumsum(np.diff(t) * v[1:])])
    lp += np.random.default_rng(0).normal(0, 0.01, t.size)
    vel, changes = steps.detect_velocity_changes(t, lp)
    assert vel == pytest.approx((3.0, 0.0, 30.0), abs=0.01)
    assert changes == pytest.approx((10.0, 18.0), abs=0.02)
    # a constant velocity is not split
    vel, changes = steps.detect_velocity_changes(t, 5.0 * t + np.random.default_rng(1).normal(0, 0.01, t.size))
    assert len(vel) == 1 and changes == ()


def test_parameter_at_a_bound_explains_missing_uncertainty():
    df = synthetic("aging", n=201)
    w = steps.window_from_table(df, rows=(0, len(df)))
    pars = fit.make_parameters([w], stiffness=2e-3)
    pars["Dc"].set(value=4.0, max=5.0)  # true Dc = 12 µm is outside
    res = fit.fit_rsf([w], law="aging", params=pars)
    assert res.values["Dc"] == pytest.approx(5.0, rel=1e-5)
    assert res.stderr["Dc"] is None and res.stderr["a"] is None
    assert "Dc at its bound max=5" in res.why_no_uncertainties


def test_singular_covariance_names_the_degenerate_parameters():
    """mu0 = m1 + m2: only the sum is constrained, the covariance is singular."""
    df = synthetic("aging", n=201)
    w = steps.window_from_table(df, rows=(0, len(df)))
    pars = fit.make_parameters([w], stiffness=2e-3)
    pars.add("m1", value=0.3)
    pars.add("m2", value=0.3)
    pars["mu0"].set(expr="m1 + m2")
    res = fit.fit_rsf([w], law="aging", params=pars)
    assert res.stderr["a"] is None
    assert res.why_no_uncertainties.startswith("singular covariance")
    assert "m1" in res.why_no_uncertainties and "m2" in res.why_no_uncertainties


def test_reports_text_and_json(tmp_path):
    df = synthetic("aging", n=201)
    w = steps.window_from_table(df, time=(None, None))
    res = fit.fit_rsf([w], law="aging", stiffness=2e-3)
    text = res.report()
    assert "[[Variables]]" in text and "[[Correlations]]" in text and "law = aging" in text
    out = write_json(res.to_json(), tmp_path / "r.json")
    doc = json.loads(out.read_text())
    assert set(doc) == {"law", "params", "chisqr", "redchi", "success", "doubts"}
    assert doc["doubts"] == []  # the synthetic truth is a lab gouge's (fitting.rsf_plausible)
    assert set(doc["params"]) == {"mu0", "a", "b", "Dc", "k"}
    assert doc["params"]["k"] == {"value": 2e-3, "stderr": None}
    assert doc["params"]["Dc"]["value"] == pytest.approx(res.values["Dc"])
    curves = res.curves()[0]
    assert np.allclose(curves["residual"], curves["mu"] - curves["mu_model"])
    assert np.std(curves["residual"]) == pytest.approx(NOISE, rel=0.2)


def test_bad_input_messages():
    df = synthetic("aging", n=201)
    with pytest.raises(FitError, match=r"no velocity change in the window \(load-point velocity constant at 2 µm/s\)"):
        steps.window_from_table(df, rows=(0, 30))
    with pytest.raises(FitError, match=r"missing column\(s\) lp_disp"):
        steps.window_from_table(df.drop(columns="lp_disp"), rows=(0, 100))
    with pytest.raises(FitError, match=r"rows 0:999 outside the table \(rows 0:201\)"):
        steps.window_from_table(df, rows=(0, 999))
    with pytest.raises(FitError, match=r"no rows with time in 0:1 s"):
        steps.window_from_table(df, time=(0, 1))
    with pytest.raises(FitError, match=r"--velocities needs at least two values"):
        steps.window_from_table(df, rows=(0, 201), velocities=[2.0])
    w = steps.window_from_table(df, rows=(0, 201))
    with pytest.raises(FitError, match=r"unknown law 'dieterich'; use one of aging, slip, prz"):
        fit.fit_rsf([w], law="dieterich")
    with pytest.raises(FitError, match=r"stiffness -1 /µm must be a positive number"):
        fit.fit_rsf([w], stiffness=-1)
    res = fit.fit_rsf([w], law="aging", stiffness=2e-3, max_nfev=2)
    assert not res.success


def test_given_velocities_override_detection():
    df = synthetic("aging", n=201)
    w = steps.window_from_table(df, rows=(0, 201), velocities=[2.2, 22.0])
    assert w.velocities == (2.2, 22.0)
    assert w.change_times[0] == pytest.approx(105.0, abs=0.2)
    assert isinstance(fit.make_parameters([w]), lmfit.Parameters)


def test_locate_velocity_steps_and_catalogue_on_a_synthetic_record():
    """Steps 2 -> 20 -> 2 -> 20 µm/s: both 2 -> 20 steps are found at the right times and fitted (the
    second 2 µm/s stretch is long enough to be steady again: the model starts from steady state)."""
    df = synthetic("aging", n=3801, velocities=(2.0, 20.0, 2.0, 20.0), durations=(15.0, 10.0, 60.0, 10.0), noise=1e-4)
    found = steps.locate_velocity_steps(df, 2.0, 20.0, pre=10.0)
    assert [s["t_step"] for s in found] == pytest.approx([115.0, 185.0], abs=1.0)
    assert steps.locate_velocity_steps(df, 20.0, 200.0) == []
    res = fit.fit_step_catalogue(
        df, [(2.0, 20.0)], laws=("aging",), stiffnesses=(2e-3,), post_slip=150.0, pre=10.0, trend=False
    )
    assert len(res) == 2
    assert res[0][0]["noise"] == pytest.approx(1e-4, rel=0.15)  # steady before the first step
    for info, r in res:
        assert info["velocities"] == pytest.approx((2.0, 20.0), rel=1e-3)
        _within(r, ["a", "b", "Dc"], TRUE, 3.0)


def test_binned_scatter_of_white_noise_in_time_bins():
    t = np.linspace(0, 100, 20001)
    mu = 0.6 + 1e-3 * t / 100 + np.random.default_rng(5).normal(0, 3e-4, t.size)
    # 1 s bins of 200 points: sqrt(1 - 1/200) sigma, the slow trend is removed by the bin means
    assert binned_scatter(t, mu) == pytest.approx(3e-4, rel=0.03)


def test_two_state_variables_are_recovered():
    truth = dict(a=0.007, b=0.006, Dc=8.0, b2=0.004, Dc2=80.0)
    p = RSFParams(a=0.007, b=0.006, Dc=8e-6, k=2e3, mu0=0.62, v0=2e-6, law="aging", b2=0.004, Dc2=80e-6)
    t = np.linspace(0, 45, 901)
    sim = simulate(
        p,
        L.velocity_steps(velocities=[2.0, 20.0], durations=[5.0, 40.0], normal_stress=1.0),
        method="Radau",
        rtol=1e-11,
        t_eval=t,
    )
    mu = sim.y[:, 0] + np.random.default_rng(0).normal(0, NOISE, t.size)
    w = steps.window_from_table(pd.DataFrame({"time": t, "lp_disp": sim.lp_disp, "mu": mu}), rows=(0, 901))
    res = fit.fit_rsf([w], law="aging", stiffness=2e-3, two_states=True, guess=dict(b2=0.002, Dc2=40.0))
    assert res.success and not res.why_no_uncertainties
    _within(res, list(truth), truth)


@settings(max_examples=15, deadline=None)
@given(
    v=st.lists(st.floats(0.5, 300.0), min_size=2, max_size=4),
    gaps=st.lists(st.floats(3.0, 20.0), min_size=4, max_size=4),
    seed=st.integers(0, 1000),
)
def test_detection_recovers_random_piecewise_linear_histories(v, gaps, seed):
    """Any history whose neighbouring velocities differ by 2x or more is recovered, with lp
    noise of 0.05 µm: velocities within 1 % (+0.02 µm/s), change times within one sample plus
    the intersection uncertainty ~ noise / velocity difference."""
    assume(all(max(a, b) / min(a, b) >= 2.0 for a, b in zip(v[:-1], v[1:])))
    edges = np.concatenate([[0.0], np.cumsum(gaps[: len(v)])])
    t = np.linspace(0.0, edges[-1], 3000)
    idx = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(v) - 1)
    start = np.concatenate([[0.0], np.cumsum(np.array(v) * np.diff(edges))])
    lp = start[idx] + np.array(v)[idx] * (t - edges[idx]) + np.random.default_rng(seed).normal(0, 0.05, t.size)
    vel, changes = steps.detect_velocity_changes(t, lp)
    assert vel == pytest.approx(v, rel=0.01, abs=0.02)
    assert len(changes) == len(v) - 1
    for tc, te, dv in zip(changes, edges[1:-1], np.abs(np.diff(v))):
        assert abs(tc - te) < (t[1] - t[0]) + 3 * 0.05 / dv
