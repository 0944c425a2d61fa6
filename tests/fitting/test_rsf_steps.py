"""Every step of a record fitted with a − b and its real uncertainty (stzlab.fitting.rsf_steps):
synthetic velocity steps with a known a − b on a known slip trend, the numbers on the figure
against the JSON, the model-free ratio helper."""

import math
import re

import numpy as np
import pandas as pd
import pytest

from stzlab.fitting import rsf, rsf_steps
from stzlab.fitting.steps import StepWindow, find_steps

#: the truth: a − b = +0.0003 (a step 3 → 10 µm/s, the issue's BRAVA route), aging law
TRUE = {"a": 0.006, "b": 0.0057, "Dc": 10.0, "k": 2e-3, "mu0": 0.6}
#: a slip trend [1/µm] the size of the one the issue's BRAVA routes disagree by: over the
#: 300 µm after the step it moves friction by 1.2e-3, (a − b) ln(10/3) is 3.6e-4
TREND = -4e-6


def synthetic_step(trend=TREND, noise=1e-4, seed=0, v1=3.0, v2=10.0, pre=100.0, post=30.0, hz=10.0):
    """A reduced table (time [s], lp_disp [µm], mu) of one velocity step v1 → v2 [µm/s] at
    t = pre [s], the RSF spring-slider (TRUE) plus ``trend`` [1/µm] in lp_disp and white noise."""
    t = np.arange(0.0, pre + post, 1.0 / hz)
    lp = np.where(t < pre, v1 * t, v1 * pre + v2 * (t - pre))
    w = StepWindow(t, np.zeros_like(t), lp, (v1, v2), (pre - 0.5 / hz,), "truth")
    mu, ok = rsf.model_friction({**TRUE, "trend": trend}, w, "aging")
    assert ok
    rng = np.random.default_rng(seed)
    return pd.DataFrame(
        {"time": t, "lp_disp": lp + rng.normal(0, 0.02, len(t)), "mu": mu + rng.normal(0, noise, len(t))}
    )


@pytest.fixture(scope="module")
def trended():
    table = synthetic_step()
    steps = find_steps(table)
    return table, steps, rsf_steps.fit_step(table, steps[0])


def test_the_step_is_found(trended):
    _, steps, _ = trended
    assert len(steps) == 1
    s = steps[0]
    assert s.t_step == pytest.approx(100.0, abs=0.3)
    assert s.v_before == pytest.approx(3.0, rel=0.02) and s.v_after == pytest.approx(10.0, rel=0.02)


def test_with_the_right_detrend_the_interval_holds_the_truth(trended):
    _, _, fit = trended
    truth = TRUE["a"] - TRUE["b"]
    assert fit.routes[0].detrend == "pre"
    lo, hi = fit.interval
    assert lo <= truth <= hi
    assert fit.a_minus_b == pytest.approx(truth, abs=1.5e-4)  # the primary route itself is close
    assert fit.routes[0].trend == pytest.approx(TREND, rel=0.25)


def test_a_wrong_detrend_shows_in_the_spread(trended):
    _, _, fit = trended
    truth = TRUE["a"] - TRUE["b"]
    none = next(r for r in fit.routes if r.detrend == "none")
    # without the trend the fit is off by about trend x slip / ln(v2/v1), many of its own sigmas
    assert abs(none.a_minus_b - truth) > 5e-4 and abs(none.a_minus_b - truth) > 10 * none.a_minus_b_stderr
    assert fit.a_minus_b_spread >= 0.8 * abs(none.a_minus_b - fit.a_minus_b)
    z = rsf_steps.INTERVAL_SIGMAS
    assert z * fit.a_minus_b_stderr >= fit.a_minus_b_spread > 10 * fit.a_minus_b_stderr_fit
    assert not fit.sign_determined  # the routes disagree in sign: the text says so
    words = fit.sign_words()
    assert words.startswith("the sign of a − b is not determined by this step") and "no trend" in words


def test_a_wrong_primary_route_still_has_the_truth_in_its_interval(trended):
    table, steps, _ = trended
    fit = rsf_steps.fit_step(table, steps[0], detrend="none")
    truth = TRUE["a"] - TRUE["b"]
    lo, hi = fit.interval
    assert fit.routes[0].detrend == "none" and lo <= truth <= hi
    assert rsf_steps.INTERVAL_SIGMAS * fit.a_minus_b_stderr >= abs(fit.a_minus_b - truth)


def test_without_a_trend_the_sign_is_determined():
    table = synthetic_step(trend=0.0, noise=5e-5, seed=3)
    fit = rsf_steps.fit_step(table, find_steps(table)[0])
    truth = TRUE["a"] - TRUE["b"]
    lo, hi = fit.interval
    assert fit.sign_determined and 0 < lo <= truth <= hi
    assert fit.a_minus_b_spread < 1e-4


def test_the_covariance_sigma_includes_corr_ab(trended):
    _, _, fit = trended
    r = fit.result
    sa, sb, rho = r.stderr["a"], r.stderr["b"], r.correl["a"]["b"]
    independent = math.sqrt(sa * sa + sb * sb - 2 * rho * sa * sb)
    assert rho > 0.5  # a and b move together at a step, so the naive sum overstates sigma
    assert r.stderr["a_minus_b"] == pytest.approx(independent, rel=1e-3)
    assert r.stderr["a_minus_b"] < 0.9 * math.hypot(sa, sb)
    # the held pre-step trend's own standard error is added in quadrature
    assert fit.a_minus_b_stderr_fit > r.stderr["a_minus_b"]


def test_json_has_the_quoted_numbers(trended):
    _, _, fit = trended
    doc = fit.to_json()
    for key in ("a_minus_b", "a_minus_b_stderr", "sign_determined", "detrend", "window", "steady_state"):
        assert key in doc
    assert doc["a_minus_b"] == pytest.approx(doc["params"]["a"]["value"] - doc["params"]["b"]["value"], rel=1e-9)
    # one story (docs/rsf.md §5): the interval is a − b ± 2 stderr, and it holds every route's
    # a − b ± 2 of its own sigmas (recomputed here); the sign is determined when it excludes 0
    amb, sd, (lo, hi) = doc["a_minus_b"], doc["a_minus_b_stderr"], doc["a_minus_b_interval"]
    assert (lo, hi) == pytest.approx((amb - 2 * sd, amb + 2 * sd), rel=1e-12)
    ends = [
        (r["a_minus_b"] - 2 * r["a_minus_b_stderr"], r["a_minus_b"] + 2 * r["a_minus_b_stderr"]) for r in doc["routes"]
    ]
    assert lo <= min(e[0] for e in ends) + 1e-15 and max(e[1] for e in ends) <= hi + 1e-15
    assert max(amb - min(e[0] for e in ends), max(e[1] for e in ends) - amb) == pytest.approx(2 * sd, rel=1e-12)
    assert sd >= doc["a_minus_b_stderr_fit"] and 2 * sd >= doc["a_minus_b_spread"]
    assert doc["sign_determined"] is (lo > 0 or hi < 0)
    others = [abs(r["a_minus_b"] - doc["a_minus_b"]) for r in doc["routes"][1:]]
    assert doc["a_minus_b_spread"] == pytest.approx(max(others), rel=1e-12)
    st = doc["steady_state"]  # the model-free estimate, from the detrended medians
    assert st["a_minus_b_detrended"] == pytest.approx(TRUE["a"] - TRUE["b"], abs=2e-4)


def test_the_numbers_on_the_figure_are_the_numbers_in_the_json(trended):
    from stzlab import plot
    from stzlab.cli._plots import step_panels

    _, _, fit = trended
    plot.use_agg()
    fig = plot.rsf_steps_figure(step_panels([fit]))
    ax = next(a for a in fig.axes if a.get_label() == "step-0")
    text = next(t for t in ax.texts if t.get_gid() == "values").get_text()
    doc = fit.to_json()
    shown = dict(re.findall(r"^(a − b|a|b|Dc|k) = ([+-]?[\d.e+-]+ ± [\d.e+-]+)", text, flags=re.M))
    assert set(shown) == {"a", "b", "Dc", "k", "a − b"}
    for name, key in (("a", "a"), ("b", "b"), ("Dc", "Dc"), ("k", "k")):
        v, s = (float(u) for u in shown[name].split(" ± "))
        assert v == pytest.approx(doc["params"][key]["value"], rel=6e-4)
        assert s == pytest.approx(doc["params"][key]["stderr"], rel=6e-2)
    v, s = (float(u) for u in shown["a − b"].split(" ± "))
    assert v == pytest.approx(doc["a_minus_b"], rel=6e-4) and s == pytest.approx(doc["a_minus_b_stderr"], rel=6e-2)
    x0, x1 = ax.get_xlim()  # zoomed on the step: a few Dc either side, not the whole window
    assert x1 - x0 < 0.5 * (fit.result.details.windows[0].lp_disp[-1] - fit.result.details.windows[0].lp_disp[0])
    assert any(p.get_gid() == "pre-window" for p in ax.patches)
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_rate_dependence_ratio_compares_magnitudes():
    class Fit:
        a_minus_b, interval = 0.002, (0.0015, 0.0025)

    r = rsf_steps.rate_dependence_ratio(0.12, Fit)  # 60x off: same sign, not the same number
    assert r.ratio == pytest.approx(60.0) and not r.agrees and r.band == pytest.approx((48.0, 80.0))
    ok = rsf_steps.rate_dependence_ratio(0.0021, Fit)
    assert ok.agrees and ok.band[0] < 1 < ok.band[1]

    class Unsure:
        a_minus_b, interval = 0.0002, (-0.0008, 0.0012)

    u = rsf_steps.rate_dependence_ratio(0.001, Unsure)
    assert u.band == (-math.inf, math.inf) and u.agrees


def test_emcee_posterior_of_a_step_sits_in_its_interval():
    pytest.importorskip("emcee")
    table = synthetic_step(trend=0.0, noise=5e-5, seed=3)
    fit = rsf_steps.fit_step(table, find_steps(table)[0], stiffness=TRUE["k"], emcee_steps=20)
    q = fit.posterior["a_minus_b"]
    lo, hi = fit.interval
    assert q["q16"] <= q["median"] <= q["q84"] and lo <= q["median"] <= hi
    assert 0 < fit.posterior["acceptance_fraction"] <= 1
    assert "chain" not in fit.to_json()["posterior"]  # the JSON keeps the quantiles, not the chain


def test_a_decaying_transient_is_not_extrapolated_through_the_step():
    """A step with a − b = +0.0003 on the tail of a transient of the previous change (friction
    rising 8e-3 (1 − exp(−x / 100 µm)): 6e-6 /µm before the step, under 1e-6 after): the trend
    does not persist, so the reported fit holds no trend on the stretch next to the step; the
    pre-step line held through the step gets the sign wrong and is kept in the spread."""
    table = synthetic_step(trend=0.0)
    table["mu"] += 8e-3 * (1 - np.exp(-table["lp_disp"].to_numpy() / 100.0))
    fit = rsf_steps.fit_step(table, find_steps(table)[0], stiffness=TRUE["k"])
    truth = TRUE["a"] - TRUE["b"]
    by = {r.detrend: r.a_minus_b for r in fit.routes}
    assert not fit.persistence.persists and fit.routes[0].detrend == "near" and fit.routes[0].trend == 0.0
    assert by["pre"] < 0 < truth and abs(fit.a_minus_b - truth) < 0.5 * abs(by["pre"] - truth)
    lo, hi = fit.interval
    assert lo <= truth <= hi and not fit.sign_determined


def test_a_background_trend_is_removed(trended):
    _, _, fit = trended
    assert fit.persistence.persists and fit.routes[0].detrend == "pre"


def test_a_background_that_reverses_at_the_step_is_not_read_as_a_rate_effect():
    """A step with a − b = +0.0003 on a background that rises before the step and falls after it
    (friction + 3e-6 /µm × the slip from the step, up to it, then − 3e-6 /µm: a parabola-like
    peak at the step, not a line): neither `pre` nor `none` assumes this background. The
    persistence test sees the reversal; the interval must hold the truth or the sign be reported
    as not determined."""
    table = synthetic_step(trend=0.0)
    x = table["lp_disp"].to_numpy()
    x_step = float(np.interp(100.0, table["time"], x))
    table["mu"] += -3e-6 * np.abs(x - x_step)
    fit = rsf_steps.fit_step(table, find_steps(table)[0], stiffness=TRUE["k"])
    truth = TRUE["a"] - TRUE["b"]
    assert fit.persistence.persists is not True  # a reversed trend is not a kept background
    lo, hi = fit.interval
    assert lo <= truth <= hi or not fit.sign_determined
    assert (lo, hi) == pytest.approx(
        (fit.a_minus_b - 2 * fit.a_minus_b_stderr, fit.a_minus_b + 2 * fit.a_minus_b_stderr)
    )
