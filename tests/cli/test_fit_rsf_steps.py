"""``stzlab fit rsf FILE`` without a window: every step found and fitted, a − b with its
uncertainty in the text and the JSON; the acceptance records (p655 against xlook's printed
fit, the two Giacomel records against their raw steady-state medians)."""

import json
import os
import pathlib

import numpy as np
import pandas as pd
import pytest

from stzlab.cli import main
from tests.fitting.test_rsf_steps import TRUE, synthetic_step

ROOT = pathlib.Path(__file__).resolve().parents[2]
GIACOMEL = ROOT / "data" / "giacomel"
BRAVA = GIACOMEL / "velstep7_BRAVA_expb819_basalt.txt"
TR2 = GIACOMEL / "velstep3_TR2_exp013_sepiolite.txt"
P655 = ROOT / "data" / "p655"


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    path = tmp_path_factory.mktemp("steps") / "step.csv"
    synthetic_step().to_csv(path, index=False)
    return path


def test_steps_are_listed_without_fitting(record, capsys):
    assert main(["fit", "rsf", str(record), "--steps", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["steps"]) == 1 and doc["steps"][0]["t_step"] == pytest.approx(100.0, abs=0.3)
    assert main(["fit", "rsf", str(record), "--steps"]) == 0
    assert "1 velocity step(s)" in capsys.readouterr().out


def test_every_step_is_fitted_and_the_undetermined_sign_is_said_in_words(record, capsys, tmp_path):
    fig = tmp_path / "steps.png"
    assert main(["fit", "rsf", str(record), "--plot", str(fig)]) == 0
    cap = capsys.readouterr()
    assert fig.stat().st_size > 0
    header = next(line for line in cap.out.splitlines() if line.startswith("step  "))
    for column in ("t_step [s]", "v1 → v2 [µm/s]", "window [s]", "a", "b", "Dc [µm]", "k [/µm]", "a − b"):
        assert column in header
    assert "the sign of a − b is not determined by this step" in cap.out
    assert "(no trend)" in cap.out and "warning" in cap.err


def test_json_of_every_step(record, capsys):
    assert main(["fit", "rsf", str(record), "--json", "--stiffness", str(TRUE["k"])]) == 0
    doc = json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"{c} is not JSON"))
    (step,) = doc["steps"]
    assert step["params"]["k"] == {"value": TRUE["k"], "stderr": None} and step["k_note"] is None
    lo, hi = step["a_minus_b_interval"]
    assert lo <= TRUE["a"] - TRUE["b"] <= hi and step["sign_determined"] is (lo > 0 or hi < 0)
    assert step["detrend"] == "pre" and {r["detrend"] for r in step["routes"]} == {"pre", "none", "fit", "pre-half"}


def test_a_record_without_a_step_is_refused(tmp_path, capsys):
    t = np.arange(0, 100, 0.1)
    path = tmp_path / "flat.csv"
    pd.DataFrame({"time": t, "lp_disp": 3 * t, "mu": 0.6 + 0 * t}).to_csv(path, index=False)
    assert main(["fit", "rsf", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no velocity step found" in err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--trend", "--detrend", "none"], "--trend is --detrend fit"),
        (["--velocities", "3,10"], "--velocities applies to one window"),
        (["--emcee", "5"], "--emcee 5: give at least 10"),
    ],
)
def test_contradictory_options_are_one_line(record, capsys, args, message):
    assert main(["fit", "rsf", str(record), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


@pytest.fixture(scope="module")
def p655(tmp_path_factory):
    out = tmp_path_factory.mktemp("p655") / "p655.csv"
    assert (
        main(["reduce", str(P655 / "p655intact100l"), "--recipe", str(P655 / "p655_recipe.toml"), "--out", str(out)])
        == 0
    )
    return out


@pytest.mark.slow
def test_p655_xlooks_printed_fit_on_its_window(p655, capsys):
    # xlook's qi_tool.r fit (docs/xlook.md): rows 24303-25084 of its table are 3829-3863.22 s,
    # slip law, k = 1.6e-3 /µm, no trend; printed a = 0.006005, b = 0.004230
    assert (
        main(["fit", "rsf", str(p655), "--time", "3829:3863.22", "--law", "slip", "--stiffness", "1.6e-3", "--json"])
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert doc["a_minus_b"] == pytest.approx(0.006005 - 0.004230, rel=0.10)
    assert doc["sign_determined"] and doc["a_minus_b_interval"][0] > 0


@pytest.mark.slow
def test_p655_steps_are_all_found_and_reported(p655, capsys):
    assert main(["fit", "rsf", str(p655), "--json", "--plot", str(p655.with_name("steps.png"))]) == 0
    steps = json.loads(capsys.readouterr().out)["steps"]
    for v1, v2 in ((2.29, 22.9), (22.9, 229.0)):  # the steps of docs/rsf.md §7, at 75 and 100 MPa
        like = [s for s in steps if abs(s["v_before"] / v1 - 1) < 0.02 and abs(s["v_after"] / v2 - 1) < 0.02]
        assert len(like) == 2 and all(s["success"] for s in like)
    the_step = next(s for s in steps if abs(s["t_step"] - 3852.3) < 1)  # xlook's step
    lo, hi = the_step["a_minus_b_interval"]
    assert the_step["sign_determined"] and lo <= 0.001775 <= hi
    # the friction rises 4.5e-6 /µm before it but < 1e-6 /µm after it: a transient, not removed
    # (docs/rsf.md §5), and xlook's printed a − b = 0.006005 − 0.004230 is met within 10 %
    assert not the_step["trend_persistence"]["persists"] and the_step["detrend"] == "near"
    assert the_step["a_minus_b"] == pytest.approx(0.006005 - 0.004230, rel=0.10)


def _hand_check(path, before, after, ratio):
    """Δμss / ln(v2/v1) from the medians of the raw friction in two time spans, numpy alone."""
    values = np.loadtxt(path, skiprows=1)
    t, mu = values[:, 0], values[:, 2]
    return (np.median(mu[(t > after[0]) & (t < after[1])]) - np.median(mu[(t > before[0]) & (t < before[1])])) / np.log(
        ratio
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "path, before, after, ratio",
    [
        (BRAVA, (11746.5, 11747.6), (11748.2, 11749.6), 3.0),
        (TR2, (21120, 21320), (21500, 21800), 10.0),
    ],
)
def test_giacomel_records_every_step_against_the_raw_medians(path, before, after, ratio, capsys):
    assert main(["fit", "rsf", os.fspath(path), "--json"]) == 0
    (step,) = json.loads(capsys.readouterr().out)["steps"]
    by_hand = _hand_check(path, before, after, ratio)
    assert {"a_minus_b", "a_minus_b_stderr", "sign_determined"} <= set(step)
    amb, sd, (lo, hi) = step["a_minus_b"], step["a_minus_b_stderr"], step["a_minus_b_interval"]
    # what a referee accepts: the reported value within its stated uncertainty (one stderr) of
    # the independent hand estimate, the interval being a − b ± 2 stderr
    assert abs(amb - by_hand) <= sd and (lo, hi) == pytest.approx((amb - 2 * sd, amb + 2 * sd))
    assert step["sign_determined"] is (lo > 0 or hi < 0)
    assert np.sign(amb) == np.sign(by_hand)
