"""Parameters (defaults, presets, validation) and loading histories."""

import json

import numpy as np
import pytest

from stzlab import loading as L
from stzlab.errors import LoadingError, ParameterError
from stzlab.model.params import STZParams, info
from stzlab.model.presets import load_params, presets


def test_table1_defaults_and_sources():
    p = STZParams()
    table1 = dict(
        mu1=0.35,
        mu2=0.2,
        B=25,
        chi2=0.2,
        a=1e-4,
        rho_g=2600,
        R0=1,
        p1=2e3,
        r0=1.55e-4,
        G0=21.6475,
        G1=90,
        chi4=0.21,
        chihat0=0.3,
        eps0=1.5,
        epsZ=0.5,
        eps1=0.3,
    )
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


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"foo": 1}, "unknown parameter"),
        ({"mu1": "abc"}, "is not a number"),
        ({"G1": 200.0}, "G0 - G1\\*chi4"),
        ({"mu2": 0.5}, "mu1 - \\|mu2\\|"),
        ({"chihatA": 0.2}, "chihatA"),
        ({"mu_init": 50.0}, "mu_init"),
    ],
)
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
    """Constructors take lab units (µm/s, MPa, s) and the Loading answers in them; it holds
    SI (m/s, Pa), which the ``_si`` accessors give."""
    load = L.slide_hold_slide(velocity=5.0, slide=10.0, holds=[5.0, 50.0], normal_stress=8.0)
    assert np.allclose(load.boundaries, [0, 10, 15, 25, 75, 85])
    t = np.array([0.0, 10.0, 12.0, 15.0, 20.0, 85.0])
    assert np.allclose(load.lp_disp_at(t), 5.0 * np.array([0, 10, 10, 10, 15, 30]), rtol=1e-14)  # µm
    assert np.allclose(load.lp_disp_at_si(t), 5e-6 * np.array([0, 10, 10, 10, 15, 30]))
    assert np.allclose(load.velocity_at([9.9, 10.0, 14.9, 15.0]), [5.0, 0.0, 0.0, 5.0], rtol=1e-14, atol=0)
    assert np.allclose(load.velocity_at_si([9.9, 10.0, 14.9, 15.0]), [5e-6, 0.0, 0.0, 5e-6], rtol=1e-15, atol=0)
    assert load.normal_stress_at(0.0) == pytest.approx(8.0, rel=1e-15)
    assert load.normal_stress_at_si(0.0) == 8e6
    steps = L.normal_stress_steps(normal_stresses=[2.0, 4.0], durations=[1.0, 2.0], velocity=5.0)
    assert list(steps.normal_stress_at([0.5, 1.0, 2.9])) == [2.0, 4.0, 4.0]
    assert list(steps.normal_stress_at_si([0.5, 1.0, 2.9])) == [2e6, 4e6, 4e6]
    table = L.from_table(durations=[1.0, 2.0], velocities=[5.0, 50.0], normal_stresses=[8.0, 6.0])
    assert [(s.duration, s.velocity_si, s.normal_stress_si) for s in table.segments] == [
        (1.0, pytest.approx(5e-6, rel=1e-15), 8e6),
        (2.0, pytest.approx(50e-6, rel=1e-15), 6e6),
    ]
    assert [(s.velocity, s.normal_stress) for s in table.segments] == [
        (pytest.approx(5.0, rel=1e-14), pytest.approx(8.0)),
        (pytest.approx(50.0, rel=1e-14), pytest.approx(6.0)),
    ]
    steps = L.velocity_steps(velocities=[5.0, 50.0], durations=[1.0, 2.0], normal_stress=8.0)
    assert steps.velocity_at(2.5) == pytest.approx(50.0, rel=1e-14)


def test_loading_constructors_are_keyword_only_and_check_their_inputs():
    with pytest.raises(TypeError):
        L.constant_rate(5.0, 8.0, 100.0)  # a velocity must not be taken for a stress
    with pytest.raises(LoadingError, match="2 velocities and 1 durations: lengths must match"):
        L.velocity_steps(velocities=[5.0, 50.0], durations=[1.0], normal_stress=8.0)
    with pytest.raises(LoadingError, match="normal_stress='8 MPa' is not a number"):
        L.constant_rate(velocity=5.0, normal_stress="8 MPa", duration=1.0)
    with pytest.raises(LoadingError, match="segment 0: velocity=-5 µm/s must be >= 0"):
        L.constant_rate(velocity=-5.0, normal_stress=8.0, duration=1.0)


def test_lab_units_in_python_give_the_cli_run(tmp_path):
    """``constant_rate(velocity=5, normal_stress=8, ...)`` is the lab run the CLI makes from
    ``--velocity 5 --normal-stress 8``: the same table, stick-slip, load point at 5 µm/s."""
    import pandas as pd

    from stzlab import constant_rate, detect, simulate
    from stzlab.cli import main

    out = tmp_path / "cli.csv"
    assert (
        main(
            [
                "simulate",
                "--params",
                "table1-r0x10",
                "--velocity",
                "5",
                "--normal-stress",
                "8",
                "--duration",
                "80",
                "--dt",
                "0.01",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    cli = pd.read_csv(out)
    api = simulate(
        load_params("table1-r0x10"), constant_rate(velocity=5, normal_stress=8, duration=80.0), dt=0.01
    ).table()
    assert np.allclose(api[list(cli.columns)].to_numpy(), cli.to_numpy(), rtol=1e-8, atol=1e-9)
    assert api.lp_disp.iloc[-1] == pytest.approx(5.0 * 80.0) and np.allclose(api.normal_stress, 8.0)
    events = detect(api)
    assert len(events) >= 2  # table1-r0x10 stick-slips at 8 MPa (docs/reproduce.md: recurrence ~23 s)
    assert 15.0 < np.diff(events.t_onset).mean() < 35.0


def test_a_simulation_answers_in_lab_units_and_names_its_si_arrays():
    """``Simulation.normal_stress`` [MPa] and ``lp_disp`` [µm] are the loading's (8 MPa; 5 µm/s
    for 4 s, held 2 s: 20 µm), the ``_si`` arrays the same in Pa and m."""
    from stzlab import simulate
    from stzlab.model.rsf import RSFParams

    load = L.slide_hold_slide(velocity=5.0, slide=4.0, holds=[2.0], normal_stress=8.0)
    run = simulate(RSFParams(), load, method="Radau", dt=0.5)
    assert run.ok
    np.testing.assert_allclose(run.normal_stress, 8.0, rtol=1e-15)
    np.testing.assert_allclose(run.normal_stress_si, 8e6, rtol=0)
    i = np.searchsorted(run.t, [2.0, 4.0, 5.0, 6.0])
    np.testing.assert_allclose(run.lp_disp[i], [10.0, 20.0, 20.0, 20.0], rtol=1e-13)
    np.testing.assert_allclose(run.lp_disp_si[i], [10e-6, 20e-6, 20e-6, 20e-6], rtol=1e-13)
    np.testing.assert_allclose(run.table()["lp_disp"].to_numpy(), run.lp_disp, rtol=1e-15)


@pytest.mark.parametrize(
    "segment, match",
    [
        ((0.0, 1e-6, 1e6), "duration=0.0 s must be > 0"),
        ((1.0, -1e-6, 1e6), "velocity=-1 µm/s must be >= 0"),
        ((1.0, 1e-6, 0.0), "normal stress=0 MPa must be > 0"),
        ((1.0, float("nan"), 1e6), "finite"),
    ],
)
def test_bad_segments(segment, match):
    with pytest.raises(LoadingError, match=match):
        L.Loading((L.Segment(*segment),))


def test_public_api_resolves_to_the_layered_homes():
    """Every public name resolves; detect is the slip-event detector (not data.sniff's format
    detection) and catalogues a known saw-tooth: 5 events at their onsets with their drops."""
    import stzlab
    import stzlab.events
    import stzlab.fitting.rsf
    import stzlab.fitting.stz
    import stzlab.integrate
    from tests.events.test_events import DROPS, ONSETS, stick_slip

    for name in stzlab.__all__:
        assert getattr(stzlab, name) is not None
    assert stzlab.detect is stzlab.events.detect
    assert stzlab.summarize is stzlab.events.summarize
    assert stzlab.fit_rsf is stzlab.fitting.rsf.fit_rsf and stzlab.fit_stz is stzlab.fitting.stz.fit_stz
    assert stzlab.simulate is stzlab.integrate.simulate and stzlab.STZParams is STZParams
    table, truth = stick_slip(np.arange(0.0, 55.0, 5e-4), ONSETS, DROPS, np.random.default_rng(3))
    cat = stzlab.detect(table)
    assert len(cat) == len(ONSETS)
    assert np.allclose(cat.t_onset, truth.t_onset, atol=2e-3)  # 4 samples
    assert np.allclose(cat.stress_drop, truth.stress_drop, rtol=0.02)
    with pytest.raises(AttributeError):
        stzlab.no_such_name  # noqa: B018  (the attribute access is the test)


def test_table1_classes_match_the_papers_nature_column():
    """The Nature column of Table 1, parsed from the paper's text (../shared/paper)."""
    import pathlib
    import re

    from stzlab.model.ranges import table1_class

    paper = pathlib.Path(__file__).resolve().parents[3] / "shared" / "paper" / "lieou2017_stz_stick_slip.md"
    if not paper.exists():
        pytest.skip("the paper's text is not beside the checkout")
    symbols = {
        r"\mu_1": "mu1",
        r"\mu_2": "mu2",
        "B": "B",
        r"\chi_2": "chi2",
        "a": "a",
        r"\rho_g": "rho_g",
        "R_0": "R0",
        "p_1": "p1",
        "r_0": "r0",
        "G_0/p": "G0",
        "G_1/p": "G1",
        r"\chi_4": "chi4",
        r"\hat{\chi}_0": "chihat0",
        r"\epsilon_0": "eps0",
        r"\epsilon_Z": "epsZ",
        r"\epsilon_1": "eps1",
    }
    rows = re.findall(r"^\$([^$]+)\$\t.*\t([BEP])$", paper.read_text(encoding="utf-8"), flags=re.M)
    assert len(rows) == 16
    for symbol, nature in rows:
        assert table1_class(symbols[symbol]) == nature, symbol
    assert table1_class("r") == "not given"
