"""Identifiable directions, Table 1 classes, plausible ranges and preset flags (issue 22 §1),
and the graded signed distance of a claim to its band (§2)."""

import json
import math
import subprocess
import sys

import pytest

from stzlab.errors import ParameterError
from stzlab.explore import calibrate as C
from stzlab.explore import stages as S
from stzlab.explore.records import Evaluation, RunQuantities
from stzlab.model import ranges as P
from stzlab.model.presets import load_params
from stzlab.model.ranges import identifiable_changes, preset_flags


def n_changes(**x):
    return len(identifiable_changes(load_params("table1", x)))


def test_r_alone_is_one_direction_a_rescaling_of_both_G_terms():
    # G/(1+r) at r = 1 is G/2; r = 3 gives G/4: both halved, one direction
    ch = identifiable_changes(load_params("table1", {"r": 3.0}))
    assert len(ch) == 1 and "x 0.5" in ch[0][1]


def test_r_with_G0_and_G1_in_proportion_is_no_change_at_all():
    # (G0, G1, r) = (2 G0, 2 G1, 3): G/(1+r) unchanged, the same model as Table 1
    assert n_changes(r=3.0, G0=2 * 21.6475, G1=2 * 90.0) == 0


def test_r_with_G0_alone_is_two_directions():
    assert n_changes(r=3.0, G0=30.0) == 2
    assert n_changes(G0=30.0) == 1 and n_changes(G0=30.0, G1=100.0) == 2


def test_other_parameters_count_once_each_and_switches_too():
    assert n_changes() == 0
    assert n_changes(r0=1e-3, p1=500.0, mu2=0.1) == 3
    assert n_changes(G_law="constant") == 1


def test_the_calibration_counts_identifiable_directions():
    assert S.distance(load_params("table1", {"r": 3.0, "G0": 2 * 21.6475, "G1": 180.0}))[0] == 0
    n, d = S.distance(load_params("table1", {"r": 3.0}))  # both G/(1+r) halved: 2 x log10(2)^2
    assert n == 1 and d == pytest.approx(math.sqrt(2) * math.log10(2))


def test_flags_E_P_changes_ranges_and_degenerate_pairs_but_not_r0():
    assert preset_flags(load_params("table1", {"r0": 1.2e-3})) == []
    flags = preset_flags(load_params("table1", {"eps1": 0.2}))
    assert len(flags) == 1 and "eps1" in flags[0] and "'P'" in flags[0]
    assert any("rho_g" in f and "'E'" in f for f in preset_flags(load_params("table1", {"rho_g": 2500.0})))
    lo, hi, _ = P.PARAMETER_RANGES["r"]
    assert any("outside its plausible range" in f for f in preset_flags(load_params("table1", {"r": hi * 1.5})))
    assert preset_flags(load_params("table1", {"r": (lo + hi) / 2})) == []
    assert any("moves r together with G0" in f for f in preset_flags(load_params("table1", {"r": 1.5, "G0": 25.0})))


def test_searches_and_fits_refuse_to_vary_r_G0_and_G1_together():
    with pytest.raises(ParameterError, match="two directions"):
        P.check_independent(["r", "G0", "G1", "mu2"])
    P.check_independent(["r", "G0", "mu2"])
    for stage, _, names in S.default_plan():
        P.check_independent(names, stage)


def test_one_range_table():
    assert C.BOX == {n: P.PARAMETER_RANGES[n] for n in C.BOX}
    lo, hi, _ = P.PARAMETER_RANGES["r"]
    assert lo <= 1.0 and hi >= 2.5  # docs/model.md §2: default r = 1, apparatus estimate up to 2.5


def test_table1_classes_match_the_paper():
    assert P.table1_class("r0") == "P" and P.table1_class("p1") == "B" and P.table1_class("a") == "E"
    assert P.table1_class("r") == "not given"


def _target(lo, hi, quantity="recurrence"):
    return C.Target("t", quantity, (8.0,), lo, hi)


def test_signed_distance_in_band_widths_and_relative_to_a_one_sided_bound():
    band = _target(10.0, 20.0)  # width 10 s
    assert band.signed_distance(15.0) == 0.0
    assert band.signed_distance(25.0) == pytest.approx(0.5)
    assert band.signed_distance(7.0) == pytest.approx(-0.3)
    assert math.isnan(band.signed_distance(math.nan))
    events = _target(3.0, math.inf, "n_events")  # at least 3: relative to 3
    assert events.signed_distance(0.0) == pytest.approx(-1.0)
    assert events.signed_distance(1.5) == pytest.approx(-0.5)


def test_graded_score_is_the_sum_of_squared_misfits_with_the_worst_run_signed():
    claims = C.Claims((4.0, 8.0), 5.0, 200.0, (C.Target("rec", "recurrence", (4.0, 8.0), 10.0, 20.0),))
    per_run = {"4.0": RunQuantities(recurrence=25.0), "8.0": RunQuantities(recurrence=8.0)}
    out = C.score(per_run, claims)
    assert out.distances["rec"] == pytest.approx(0.5)  # 4 MPa is worse than 8 MPa (-0.2)
    assert out.score == pytest.approx(((0.5 + 0.2) / 2) ** 2)
    assert S.criterion(out.score, 2) == pytest.approx(out.score + 2 * S.CHANGE_PENALTY)


def _params_cli(*argv):
    proc = subprocess.run([sys.executable, "-m", "stzlab", "params", *argv], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_params_cli_shows_classes_counts_and_flags():
    doc = json.loads(_params_cli("--params", "table1", "--param", "r=3", "--param", "eps1=0.2", "--json"))
    assert doc["_class"]["r0"] == "P" and doc["_class"]["mu2"] == "B" and doc["_class"]["r"] == "not given"
    assert doc["_identifiable_changes"] == 2
    assert any("eps1" in f for f in doc["_flags"]) and any("r = 3" in f for f in doc["_flags"])
    table = _params_cli("--param", "r0=1e-3")
    assert "identifiable changes from Table 1: 1" in table and "FLAG" not in table
    row = next(line for line in table.splitlines() if line.startswith("p1 "))
    assert " B " in row


def test_the_stated_rule_trades_closeness_for_parsimony():
    def rec(score, n_changed, n_met=3):
        return Evaluation(score=score, n_changed=n_changed, n_met=n_met, distance=1.0)

    # one more change pays only when it brings Σ misfit² down by more than CHANGE_PENALTY
    close, simple = rec(0.5, 3), rec(0.5 + S.CHANGE_PENALTY * 0.9, 2)
    assert min([close, simple], key=S.simplest_key) is simple
    closer = rec(0.5, 3)
    far = rec(0.5 + S.CHANGE_PENALTY * 1.1, 2)
    assert min([closer, far], key=S.simplest_key) is closer


def _verdict_module():
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "benchmarks" / "calibration_verdict.py"
    spec = importlib.util.spec_from_file_location("calibration_verdict", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_graded_front_and_the_margin_of_the_preset_choice():
    V = _verdict_module()
    recs = [Evaluation(score=s, n_changed=n) for s, n in ((9.0, 0), (3.0, 1), (4.0, 1), (3.5, 2), (0.1, 3), (0.2, 4))]
    assert [(r.score, r.n_changed) for r in V.graded_front(recs)] == [(9.0, 0), (3.0, 1), (0.1, 3)]
    core = {c: 0.0 for c in V.CORE}
    at_edge = Evaluation(misfits=core, per_run={"8.0": RunQuantities(recurrence=10.1)})
    inside = Evaluation(misfits=core, per_run={"8.0": RunQuantities(recurrence=10.5)})
    assert not V.robust(at_edge) and V.robust(inside)
