"""fitting.stz_checks: the out-of-sample loadings and doubts, and the slip-character
comparison, each at the documented thresholds (±15 % velocity, ±2 MPa, μ in [0, 1], a
factor 3, a duration within 2 sampling intervals an upper bound): moving a threshold turns
these red."""

import pytest

from stzlab.fitting import stz_checks as C


def test_out_of_sample_loadings_are_15_percent_in_velocity_and_2_mpa_in_normal_stress():
    runs = C.out_of_sample_loadings(5.0, 8.0)
    assert [(r.velocity, r.p) for r in runs] == [
        (pytest.approx(4.25), 8.0),
        (pytest.approx(5.75), 8.0),
        (5.0, 6.0),
        (5.0, 10.0),
    ]
    assert [r.p for r in C.out_of_sample_loadings(5.0, 1.5)] == [1.5, 1.5, 3.5]  # no normal stress <= 0


def run(label, regime="stick-slip", mu=(0.3, 0.5)):
    return {
        "label": label,
        "velocity": 5.0,
        "normal_stress": 8.0,
        "regime": regime,
        "n_events": 10,
        "recurrence": 9.0,
        "mu_min": mu[0],
        "mu_max": mu[1],
    }


def test_a_set_that_stops_stick_slipping_within_15_percent_of_the_velocity_is_a_doubt():
    assert C.out_of_sample_doubts([run("v -15%"), run("v +15%")]) == []
    doubts = C.out_of_sample_doubts([run("v -15%"), run("v +15%", "steady sliding")])
    assert len(doubts) == 1 and "does not stick-slip at v +15%" in doubts[0]
    # the ±2 MPa runs are reported, not doubted
    assert C.out_of_sample_doubts([run("normal stress +2 MPa", "steady sliding")]) == []


def test_friction_outside_0_1_within_15_percent_is_a_doubt():
    assert C.out_of_sample_doubts([run("v +15%", mu=(0.0, 1.0))]) == []
    assert "leaves [0, 1]" in C.out_of_sample_doubts([run("v +15%", mu=(0.3, 1.001))])[0]
    assert "leaves [0, 1]" in C.out_of_sample_doubts([run("v -15%", mu=(-0.001, 0.5))])[0]


def character(duration, rate, cls="fast", bound=False):
    return {"duration": duration, "duration_upper_bound": bound, "peak_slip_rate": rate, "fall_rate": 1.0, "class": cls}


def test_slip_characters_more_than_a_factor_3_apart_are_a_doubt_in_words():
    assert C.slip_doubts(character(1.5, 10.0, "slow"), character(1.5 / 2.99, 29.9, "slow")) == []
    d = C.slip_doubts(character(1.5, 10.0, "slow"), character(1.5 / 3.01, 30.1, "slow"))
    assert len(d) == 2 and "times shorter" in d[0] and "more than 3 times" in d[1]
    d = C.slip_doubts(character(1.5, 10.0, "slow"), character(0.02, 2000.0, "fast"))
    assert d[0] == "the model's slips are fast where the record's are slow"


def test_a_duration_at_the_sampling_limit_is_an_upper_bound_and_not_compared():
    import pandas as pd

    cat = pd.DataFrame(
        {
            "t_onset": [1.0, 11.0, 21.0],
            "duration": [0.3, 0.2, 0.2],
            "peak_slip_rate": [5.0] * 3,
            "fall_rate": [3.0] * 3,
            "event_class": ["fast"] * 3,
        }
    )
    assert C.slip_character(cat, 0.1)["duration_upper_bound"]  # 2 sampling intervals
    assert not C.slip_character(cat, 0.099)["duration_upper_bound"]
    # the record bounds its duration (<= 0.2 s): a model slip of 0.02 s is not "10 times shorter"
    assert C.slip_doubts(character(0.2, 50.0, bound=True), character(0.02, 60.0)) == []


def test_an_improbable_chi_square_rejects_the_model_at_the_documented_probability():
    """The bound is an upper-tail probability of 1e-3 (scipy's chi2 the independent truth):
    a chi-square at probability 5e-4 rejects, one at 5e-3 does not; a bound moved tenfold
    either way turns one of them red."""
    from scipy.stats import chi2

    for dof in (5, 81, 400):
        assert "does not describe this record" in C.rejection(float(chi2.isf(5e-4, dof)), dof)
        assert C.rejection(float(chi2.isf(5e-3, dof)), dof) == ""
        assert C.rejection(float(dof), dof) == ""
    assert C.rejection(1e9, 0) == ""  # no degrees of freedom: nothing to test (the residual-count rule says so)


def test_a_rejected_fit_clears_the_printed_standard_errors_and_keeps_the_fit_results():
    """A line fitted to a parabola with small errors (reduced chi-square about 60; the
    slow-slip benchmark record's is 1.5e5): reject() says so and clears the lmfit standard errors lmfit's report prints;
    the same line fitted to a line with its own noise keeps them."""
    import lmfit
    import numpy as np

    x = np.linspace(0, 1, 50)
    noise = np.random.default_rng(0).normal(0, 0.01, x.size)

    def fit(y):
        pars = lmfit.Parameters()
        pars.add_many(("a", 0.0), ("b", 0.0))
        return lmfit.minimize(lambda p: (p["a"] + p["b"] * x - y) / 0.01, pars)

    bad = fit(x**2 + noise)
    assert bad.params["b"].stderr is not None
    assert "does not describe" in C.reject(bad, 48) and bad.params["b"].stderr is None
    assert "+/-" not in lmfit.fit_report(bad)
    good = fit(1 + 2 * x + noise)
    assert C.reject(good, 48) == "" and good.params["b"].stderr is not None


def test_below_the_calibrated_cycle_count_the_rejection_test_is_not_applied_and_says_so():
    """CALIBRATED_CYCLES (15, reports/waveform_calibration.md): 10 cycles are not tested, 30 are;
    a count moved tenfold either way flips one of the two."""
    assert C.uncalibrated(10) == "chi-square is not calibrated with 10 cycles (fewer than 15): the model is not tested"
    assert C.uncalibrated(30) == "" and C.uncalibrated(None) == ""

    class Out:
        residual = [3.0] * 100  # chi-square 900 for dof 96: improbable
        params = {}

    assert C.reject(Out, 96, cycles=30).startswith("the model does not describe this record")
    assert C.reject(Out, 96, cycles=10) == ""
    assert C.reject(Out, 96).startswith("the model does not describe")  # no waveform: tested
