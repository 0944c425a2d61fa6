"""``stzlab simulate`` refuses, in one line and before any integration, a run whose
load-point travel exceeds a lab apparatus' (``units.LAB_LIMITS["travel"]``): such a run
computes for minutes to hours without a word (``--duration 1e7 --dt 1e3``: 50 m of travel).
A run within the limit runs; an output too big for memory keeps its own message."""

import pytest

from stzlab.cli import main
from stzlab.integrate import simulation
from stzlab.units import LAB_LIMITS

LIMIT_UM = LAB_LIMITS["travel"][1]


@pytest.fixture()
def never_integrates(monkeypatch):
    import stzlab.cli.simulate as cmd

    monkeypatch.setattr(cmd, "simulate", lambda *a, **k: pytest.fail("the integration started"))


@pytest.mark.parametrize(
    "argv",
    [
        ["--duration", "1e7", "--dt", "1e3"],  # the reported case: 5e7 µm at the default 5 µm/s
        ["--duration", "3e4", "--velocity", "5", "--dt", "10"],  # 1.5 x the limit
        ["--duration", "2", "--velocity", "1e6"],  # a fast load point: 2e6 µm in 2 s
    ],
)
def test_a_run_beyond_the_lab_travel_is_refused_at_once(argv, capsys, never_integrates):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "load-point travel" in err and "µm" in err and "--duration" in err, err


def test_a_loading_file_is_summed_over_its_segments(tmp_path, capsys, never_integrates):
    path = tmp_path / "steps.csv"
    half = LIMIT_UM * 0.6 / 10.0  # two segments of 0.6 x the limit each at 10 µm/s
    path.write_text(f"duration,velocity\n{half},10\n100,0\n{half},10\n")
    assert main(["simulate", "--loading", str(path), "--dt", "100"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--loading" in err and "load-point travel of 1.2e+05 µm" in err, err


def test_just_within_the_limit_the_run_starts(capsys, monkeypatch):
    """0.9 x the limit reaches the integration (the rule is the documented 1e5 µm, not less)."""
    import stzlab.cli.simulate as cmd

    started = []
    monkeypatch.setattr(cmd, "simulate", lambda *a, **k: started.append(k) or pytest.skip("reached"))
    with pytest.raises(pytest.skip.Exception):
        main(["simulate", "--duration", f"{0.9 * LIMIT_UM / 5.0:g}", "--velocity", "5", "--dt", "10"])
    assert started and started[0]["t_eval"][-1] == pytest.approx(0.9 * LIMIT_UM / 5.0)
    assert LIMIT_UM == 1e5


def test_memory_refusal_comes_first(capsys, never_integrates):
    assert main(["simulate", "--duration", "1e12"]) == 2
    assert "fit in the available memory" in capsys.readouterr().err
    assert simulation.max_output_rows() < 1e14
