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
