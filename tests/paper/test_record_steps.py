"""``stzlab report``'s velocity steps (stzlab.paper.record): found and fitted as ``stzlab fit
rsf FILE`` does, so both give the same a − b on the same record, with the windows shown; and
its HTML hides the code cells, linking the executed notebook beside it."""

import json

import pytest

from stzlab.cli import main
from stzlab.fitting import rsf_steps
from stzlab.paper import record
from tests.fitting.test_rsf_steps import TRUE, synthetic_step


@pytest.fixture(scope="module")
def step_csv(tmp_path_factory):
    """One 3 → 10 µm/s step with a − b = +0.0003 on a slip trend, as a lab table at 10 MPa."""
    table = synthetic_step()
    table["normal_stress"] = 10.0
    table["shear_stress"] = table["mu"] * 10.0
    path = tmp_path_factory.mktemp("record_steps") / "step.csv"
    table.to_csv(path, index=False)
    return path


def test_report_steps_are_the_fit_rsf_steps_with_their_windows(step_csv):
    table = record.read_stick_slip(step_csv)
    (mine,) = record.velocity_steps(table)
    (theirs,) = rsf_steps.fit_steps(table)
    assert mine.a_minus_b == theirs.a_minus_b and mine.routes[0].window == theirs.routes[0].window
    (row,) = record.step_rows([mine])
    w, lp = mine.routes[0].window, mine.routes[0].pre_lp
    assert row["window [s]"] == f"{w[0]:.6g}–{w[1]:.6g}" and row["pre-step lp_disp [µm]"] == f"{lp[0]:.6g}–{lp[1]:.6g}"
    lo, hi = mine.interval
    assert lo <= TRUE["a"] - TRUE["b"] <= hi  # the synthetic truth, as fit rsf's tests require


@pytest.mark.slow
def test_report_and_fit_rsf_agree_and_the_html_hides_the_code(step_csv, tmp_path, capsys):
    assert main(["report", str(step_csv), "--no-fit", "--out", str(tmp_path / "rep")]) == 0
    doc = json.loads((tmp_path / "rep" / "step.json").read_text())
    capsys.readouterr()
    assert main(["fit", "rsf", str(step_csv), "--json"]) == 0
    (fitted,) = json.loads(capsys.readouterr().out)["steps"]
    (reported,) = doc["velocity_steps"]
    assert reported["a_minus_b"] == pytest.approx(fitted["a_minus_b"], rel=1e-9)
    assert reported["window"] == fitted["window"] and reported["detrend"] == fitted["detrend"]
    html = (tmp_path / "rep" / "step.html").read_text()
    code = "report.velocity_steps(table, max_steps=max_steps)"  # a line of notebooks/record_report.py
    assert code not in html and 'href="step.ipynb"' in html and "window [s]" in html
    assert code in (tmp_path / "rep" / "step.ipynb").read_text()


def test_a_record_without_a_friction_column_has_its_steps_fitted(step_csv, tmp_path):
    """New-user finding: a lab table with shear and normal stress but no mu column had its
    velocity steps skipped by the report ("no velocity step found"), while fit rsf fitted them."""
    import pandas as pd

    stresses_only = tmp_path / "stresses.csv"
    pd.read_csv(step_csv).drop(columns=["mu"]).to_csv(stresses_only, index=False)
    (with_mu,) = record.velocity_steps(record.read_stick_slip(step_csv))
    (derived,) = record.velocity_steps(record.read_stick_slip(stresses_only))
    assert derived.a_minus_b == pytest.approx(with_mu.a_minus_b, rel=1e-6)
