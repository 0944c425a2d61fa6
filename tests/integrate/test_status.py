"""Solver status is one enumeration, ``integrate.contract.Status``, shared by both backends
(issue 31: ``raise_for_status`` matched message substrings such as "maximum number of steps")."""

import dataclasses

import pytest

from stzlab import loading as L
from stzlab import simulate
from stzlab.errors import SolverError
from stzlab.integrate import contract
from stzlab.integrate.radau import constants
from stzlab.model.presets import load_params

Status = contract.Status


def test_radau5_codes_are_the_status_values():
    for name in (
        "SUCCESS",
        "EVENT_LIMIT",
        "MAX_STEPS",
        "STEP_TOO_SMALL",
        "GUARD",
        "NEWTON_FAIL",
        "NONFINITE",
        "INVALID_INPUT",
    ):
        assert getattr(constants, name) == Status[name]
    assert set(constants.STATUS_MESSAGES) <= {int(s) for s in Status}


@pytest.mark.parametrize("method", ["radau5", "LSODA"])
def test_both_backends_report_a_step_budget_as_max_steps(method):
    res = simulate(
        load_params("table1-r0x10"),
        L.constant_rate(velocity=5.0, normal_stress=8.0, duration=50.0),
        method=method,
        max_steps=20,
    )
    assert not res.ok and res.status is Status.MAX_STEPS
    with pytest.raises(SolverError, match="needs more steps than allowed"):
        res.raise_for_status()


def test_a_success_is_status_success():
    res = simulate(load_params("table1"), L.constant_rate(velocity=5.0, normal_stress=8.0, duration=1.0))
    assert res.ok and res.status is Status.SUCCESS


def test_the_advice_follows_the_status_not_the_message():
    """A run stopped by the step budget gets the budget's advice whatever its message says,
    and a message naming "maximum number of steps" does not make another failure one."""
    res = simulate(load_params("table1"), L.constant_rate(velocity=5.0, normal_stress=8.0, duration=1.0))
    budget = dataclasses.replace(res, status=Status.MAX_STEPS, message="segment 0: out of budget")
    with pytest.raises(SolverError, match="needs more steps than allowed"):
        budget.raise_for_status()
    other = dataclasses.replace(res, status=Status.NEWTON_FAIL, message="maximum number of steps (not really)")
    with pytest.raises(SolverError) as err:
        other.raise_for_status()
    assert "needs more steps" not in str(err.value) and "try another method" in str(err.value)
