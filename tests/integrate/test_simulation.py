"""``integrate.simulation``: a failed run says where it stopped, what was asked and what to try (issue 21)."""

import numpy as np
import pytest

from stzlab import loading as L
from stzlab.errors import StzlabError


def test_a_failed_simulation_says_what_was_asked_and_what_to_try():
    """The solver's bare reason did not say which run failed or what to change."""
    from stzlab import simulate
    from stzlab.model.presets import load_params

    res = simulate(
        load_params("table1"), L.constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0), max_steps=50
    )
    with pytest.raises(StzlabError) as err:
        res.raise_for_status()
    said = str(err.value)
    assert "of the 100 s asked (velocity 5 µm/s, normal stress 8 MPa)" in said
    assert "maximum number of steps" in said and "shorten it or split it" in said


def test_a_step_size_failure_says_how_fine_float64_is_there():
    """'step size became too small' alone did not say that a long run outgrows float64's
    time resolution (10 ulp of t: 10 x 2**-33 = 1.2e-9 s at t = 1e6 s, in [2**19, 2**20))."""
    import dataclasses

    from stzlab import simulate
    from stzlab.model.presets import load_params

    res = simulate(load_params("table1"), L.constant_rate(velocity=5.0, normal_stress=8.0, duration=1.0))
    failed = dataclasses.replace(
        res,
        t=np.array([0.0, 1e6]),
        status=-2,
        message="segment 0 (t=0-1e+07 s): step size became too small (below 10 ulp of t)",
    )
    with pytest.raises(StzlabError, match=r"at t=1e\+06 s float64 resolves steps of 1\.2e-09 s.*split the run"):
        failed.raise_for_status()
