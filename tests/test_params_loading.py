"""Parameters (defaults, presets, validation) and loading histories."""

import json

import numpy as np
import pytest

from stzlab import loading as L
from stzlab.errors import LoadingError, ParameterError
from stzlab.model.params import STZParams, info, load_params, presets


def test_table1_defaults_and_sources():
    p = STZParams()
    table1 = dict(mu1=0.35, mu2=0.2, B=25, chi2=0.2, a=1e-4, rho_g=2600, R0=1, p1=2e3, r0=1.55e-4,
                  G0=21.6475, G1=90, chi4=0.21, chihat0=0.3, eps0=1.5, epsZ=0.5, eps1=0.3)
    for k, v in table1.items():
        assert getattr(p, k) == v, k
    assert all(source for _, _, _, source, _ in info())
    assert (p.mu_init, p.chi_init, p.h) == (0.001, 0.18, 500e-6)


def test_presets_differ_only_where_documented():
    assert {"table1", "table1-r0x10"} <= set(presets())
    a, b = load_params("table1").to_dict(), load_params("table1-r0x10").to_dict()
    assert {k for k in a if a[k] != b[k]} == {"r0"} and b["r0"] == pytest.approx(10 * a["r0"])


def test_json_round_trip(tmp_path):
    p = load_params("table1-r0x10", {"mu2": "0.25", "G_law": "constant"})
    f = tmp_path / "p.json"
    f.write_text(json.dumps(p.to_dict()))
    assert load_params(str(f)) == p


def test_all_bad_fields_reported_at_once():
    with pytest.raises(ParameterError) as err:
        load_params(None, {"chi_init": -1, "eps1": 0, "r": -2, "G_law": "eq99"})
    msg = str(err.value)
    assert "G_law='eq99'" in msg
    with pytest.raises(ParameterError) as err:
        load_params(None, {"chi_init": -1, "eps1": 0, "r": -2})
    msg = str(err.value)
    assert "chi_init=-1.0 must be > 0" in msg and "eps1=0.0 must be > 0" in msg and "r=-2.0 must be >= 0" in msg


@pytest.mark.parametrize("changes, match", [
    ({"foo": 1}, "unknown parameter"),
    ({"mu1": "abc"}, "is not a number"),
    ({"G1": 200.0}, "G0 - G1\\*chi4"),
    ({"mu2": 0.5}, "mu1 - \\|mu2\\|"),
    ({"chihatA": 0.2}, "chihatA"),
    ({"mu_init": 50.0}, "mu_init"),
])
def test_unphysical_parameters_rejected(changes, match):
    with pytest.raises(ParameterError, match=match):
        load_params(None, changes)


def test_unknown_preset_and_bad_json(tmp_path):
    with pytest.raises(ParameterError, match="no preset or file"):
        load_params("nonesuch")
    bad = tmp_path / "bad.json"
    bad.write_text("{r: 1")
    with pytest.raises(ParameterError, match="not valid JSON"):
        load_params(str(bad))


def test_loading_histories_are_exact_piecewise_functions():
    v = 5e-6
    load = L.slide_hold_slide(v, 10.0, [5.0, 50.0], 8e6)
    assert np.allclose(load.boundaries, [0, 10, 15, 25, 75, 85])
    t = np.array([0.0, 10.0, 12.0, 15.0, 20.0, 85.0])
    assert np.allclose(load.lp_disp_at(t), v * np.array([0, 10, 10, 10, 15, 30]))
    assert list(load.velocity_at([9.9, 10.0, 14.9, 15.0])) == [v, 0.0, 0.0, v]
    steps = L.normal_stress_steps([2e6, 4e6], [1.0, 2.0], v)
    assert list(steps.normal_stress_at([0.5, 1.0, 2.9])) == [2e6, 4e6, 4e6]


@pytest.mark.parametrize("segment, match", [
    ((0.0, 1e-6, 1e6), "duration"),
    ((1.0, -1e-6, 1e6), "velocity"),
    ((1.0, 1e-6, 0.0), "normal stress"),
    ((1.0, float("nan"), 1e6), "finite"),
])
def test_bad_segments(segment, match):
    with pytest.raises(LoadingError, match=match):
        L.Loading((L.Segment(*segment),))


def test_public_api_resolves():
    import stzlab

    for name in stzlab.__all__:
        assert getattr(stzlab, name) is not None
    with pytest.raises(AttributeError):
        stzlab.no_such_name
