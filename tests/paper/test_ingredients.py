"""Ingredient switches of the paper's scenes (stzlab.paper.ingredients) and the box-edge flag."""

import json
import subprocess
import sys

import pytest

from stzlab.model import steady, stz
from stzlab.model.presets import load_params
from stzlab.paper import ingredients as I
from stzlab.paper.reproduce import FIGURES


def _steady(params, p=8e6, v=5e-6):
    return max(steady.steady_states(stz.pack(params, p, v)), key=lambda r: r[1])


@pytest.mark.parametrize("off", [["mu0"], ["G"], ["chihat"], ["mu0", "G", "chihat"]])
def test_simplest_forms_keep_the_operating_point(off):
    """mu0, G and chi_hat enter the steady state only through their values at chi_ss, so
    replacing them by those values keeps (mu_ss, chi_ss) at the operating point, while the
    dependence on chi (and the rate) is gone."""
    base = load_params("table1-r0x10")
    ablated = base.replace(**I.overrides(base, off))
    assert _steady(ablated) == pytest.approx(_steady(base), rel=1e-9)
    if "chihat" in off:  # at another rate chi_hat(q) moves, the constant does not
        assert _steady(ablated, v=50e-6)[1] != pytest.approx(_steady(base, v=50e-6)[1], rel=1e-6)


def test_xi_off_moves_the_steady_state_to_chi_hat_and_r_is_rigid():
    base = load_params("table1-r0x10")
    ov = I.overrides(base, ["xi", "r"])
    assert ov == {"xi_law": "off", "r": 0.0}
    inv, _ = stz._inv_chihat_of_rate(1e-2, stz.pack(base, 8e6, 5e-6))
    assert _steady(base.replace(**ov))[1] == pytest.approx(1 / inv, rel=1e-9)
    with pytest.raises(ValueError, match="unknown ingredient"):
        I.overrides(base, ["nope"])


def test_every_figure_has_a_recorded_ingredient_set():
    assert set(I.MINIMAL) == set(FIGURES)
    assert all(set(v) <= set(I.INGREDIENTS) for v in I.MINIMAL.values())
    assert all(I.describe(f).startswith(f) for f in I.MINIMAL)


def test_params_flags_a_parameter_at_the_box_edge(tmp_path):
    from stzlab.explore.calibrate import BOX

    doc = load_params("table1", {"B": BOX["B"][1], "r0": 1.55e-3}).to_dict()
    f = tmp_path / "edge.json"
    f.write_text(json.dumps(doc))
    out = subprocess.run(
        [sys.executable, "-m", "stzlab", "params", "--params", str(f)], capture_output=True, text=True, check=True
    ).stdout
    flagged = [line.split()[0] for line in out.splitlines() if "EDGE" in line]
    assert flagged == ["B"]


def _fake_choice(monkeypatch, reduced_off_by, full_events):
    """``ingredients.choose`` for fig6 on table1-r0x10 at 8 MPa over 100 s with a runner whose
    full model reports recurrence 10 s and ``full_events`` events in any window, and whose
    every reduced set reports the recurrence ``reduced_off_by`` (relative) off: the rule's
    inputs are known, no model runs."""
    from types import SimpleNamespace

    def runner(ov, p, span):
        return SimpleNamespace(catalogue=[0] * full_events, recurrence=10.0 * (1.0 + (reduced_off_by if ov else 0.0)))

    monkeypatch.setattr(I, "reported", lambda figure, run: {"recurrence": run.recurrence, "events": 1.0})
    return I.choose("fig6", "table1-r0x10", runner, [8.0], 100.0)


@pytest.mark.parametrize("off_by, reduced", [(0.005, True), (0.02, False)])
def test_a_reduced_set_is_used_only_within_one_percent_of_the_full_model(monkeypatch, off_by, reduced):
    """docs/architecture.md: the reduced set a scene runs reports within 1 % (TOLERANCE) of
    the full model, else the full model runs. 0.5 % off is used, 2 % off is not; a tolerance
    of 10 % or 0.1 % turns one around."""
    choice = _fake_choice(monkeypatch, off_by, full_events=5)
    assert bool(choice.reduced) is reduced
    assert choice.checks[0].differences["recurrence"] == pytest.approx(off_by)


@pytest.mark.parametrize("full_events, window", [(2, 100.0), (5, 50.0)])
def test_the_check_runs_the_whole_duration_when_half_holds_fewer_than_3_events(monkeypatch, full_events, window):
    """The paired check runs half the scene's duration (CHECK_FRACTION), or all of it where the
    full model has fewer than MIN_EVENTS (3) events in the half: 2 events there give the whole
    100 s, 5 events the half. A minimum of 30 or 0 events turns one around."""
    assert _fake_choice(monkeypatch, 0.0, full_events).windows == {8.0: window}
