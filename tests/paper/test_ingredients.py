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
