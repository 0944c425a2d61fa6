"""STZ fits: synthetic recovery within the stated uncertainties; bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from stzlab.errors import FitError, ParameterError
from stzlab.events import noise_level
from stzlab.fitting.stz import fit_stz
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params


@pytest.fixture(scope="module")
def record():
    """150 s of stick-slip at 8 MPa, 1 kHz, 1e-3 MPa load-cell noise; truth: r0 x10 preset with p1 = 1 kPa."""
    truth = load_params("table1-r0x10", {"p1": 1e3})
    res = simulate(truth, constant_rate(velocity=5.0, normal_stress=8.0, duration=150.0), dt=1e-3)
    tb = res.table()
    tb["shear_stress"] += np.random.default_rng(7).normal(0.0, 1e-3, len(tb))
    tb["mu"] = tb.shear_stress / tb.normal_stress
    return truth, tb


def test_noise_level_estimate(record):
    _, tb = record
    assert noise_level(tb.time.to_numpy(), tb.shear_stress.to_numpy()) == pytest.approx(1e-3, rel=0.1)


@pytest.fixture(scope="module")
def fitted(record):
    truth, tb = record
    start = truth.replace(mu2=truth.mu2 * 1.05, p1=truth.p1 * 0.7)
    return fit_stz(tb, start, ["mu2", "p1"], max_nfev=80)


def test_recovers_perturbed_parameters_within_two_standard_errors(record, fitted):
    truth, tb = record
    fit = fitted
    assert fit.success and not fit.why_no_uncertainties
    for name in ("mu2", "p1"):
        assert abs(fit.values[name] - getattr(truth, name)) < 2 * fit.stderr[name], (name, fit.values, fit.stderr)
        assert fit.stderr[name] < 0.05 * getattr(truth, name)  # the record really constrains them
    assert all(abs(v) < 2 for v in fit.details.misfit.values())  # every statistic matched within 2 standard errors


def test_an_stz_fit_is_the_one_fit_result_with_the_documented_json(record, fitted):
    """fit_stz returns the FitResult every fit returns, its STZ part in STZDetails, and its JSON
    has the keys of docs/rsf.md §6."""
    from stzlab.fitting.details import STZDetails
    from stzlab.fitting.result import FitResult

    truth, _ = record
    assert isinstance(fitted, FitResult) and isinstance(fitted.details, STZDetails) and fitted.model == "stz"
    assert fitted.details.params.mu2 == pytest.approx(fitted.values["mu2"]) and fitted.details.params.r0 == truth.r0
    doc = json.loads(json.dumps(fitted.to_json(), default=float))
    # 150 s of stick-slip stack fewer cycles than stz_checks.CALIBRATED_CYCLES, so the
    # one doubt is that the chi-square is not calibrated (the model is not tested)
    assert [d.split(" with ")[0] for d in doc.pop("doubts")] == ["chi-square is not calibrated"]
    assert list(doc) == [
        "model",
        "params",
        "chisqr",
        "redchi",
        "success",
        "nfev",
        "evaluations",
        "objective",
        "n_residuals",
        "n_varied",
        "dof",
        "fixed",
        "correl",
        "misfit",
        "why_no_uncertainties",
        "unconstrained",
        "statistics",
        "loading",
        "out_of_sample",
        "slip_character",
        "stick_curvature",
        "model_rejected",
        "stderr_meaningful",
    ] + (["derived"] if "thickness_drop" in doc["statistics"] else [])  # the model's table has a thickness
    assert doc["dof"] == doc["n_residuals"] - doc["n_varied"] and doc["n_varied"] == 2
    assert doc["model_rejected"] is None and doc["stderr_meaningful"] is True  # the truth's own record
    assert [r["label"] for r in doc["out_of_sample"]] == [
        "v -15%",
        "v +15%",
        "normal stress -2 MPa",
        "normal stress +2 MPa",
    ]
    assert doc["loading"] == {"velocity": pytest.approx(5.0, rel=1e-3), "normal_stress": pytest.approx(8.0)}
    assert set(doc["statistics"]["mu_peak"]) == {"record", "stderr", "model", "unit"}
    assert "[[STZ fit]]" in fitted.report() and "[[Event statistics]]" in fitted.report()


def test_bad_requests(record):
    truth, tb = record
    with pytest.raises(ParameterError, match="cannot fit"):
        fit_stz(tb, truth, ["eps0"])
    steady = simulate(
        load_params("table1"), constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0), dt=0.1
    ).table()
    with pytest.raises(FitError, match="no slip event"):
        fit_stz(steady, load_params("table1"), ["mu2"])
    with pytest.raises(FitError, match="needs a 'lp_disp' column"):
        fit_stz(tb.drop(columns="lp_disp"), truth, ["mu2"])


def test_cli_fit_stz(tmp_path, record):
    truth, tb = record
    f = tmp_path / "rec.csv"
    tb.iloc[::5].to_csv(f, index=False)
    out = tmp_path / "best.json"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "stzlab",
            "fit",
            "stz",
            str(f),
            "--vary",
            "mu2",
            "--params",
            "table1-r0x10",
            "--param",
            "p1=1000",
            "--param",
            "mu2=0.205",
            "--json",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["model"] == "stz" and doc["success"] is True
    mu2 = doc["params"]["mu2"]
    assert abs(mu2["value"] - 0.2) < 3 * mu2["stderr"]
    assert json.loads(out.read_text())["mu2"] == pytest.approx(mu2["value"])
    bad = subprocess.run(
        [sys.executable, "-m", "stzlab", "fit", "stz", str(f), "--vary", "eps0"], capture_output=True, text=True
    )
    assert bad.returncode == 2 and "cannot fit eps0" in bad.stderr and "Traceback" not in bad.stderr


def test_fit_axes_clip_the_start_and_read_log_axes_in_their_own_units():
    """The one lmfit builder (fit and calibration search alike): a start outside a range is
    clipped to it, a log axis spans exactly the range in log, and its expression gives the
    parameter back in its own units."""
    import math

    import lmfit

    from stzlab.model.ranges import PARAMETER_RANGES, fit_axes

    pars = lmfit.Parameters()
    pars.add_many(*fit_axes({"B": 1e4, "mu2": 0.1}, {n: PARAMETER_RANGES[n] for n in ("B", "mu2")}))
    lo, hi, _ = PARAMETER_RANGES["B"]
    assert math.isclose(pars["B"].value, hi) and not pars["B"].vary
    assert math.isclose(math.exp(pars["log_B"].min), lo) and math.isclose(math.exp(pars["log_B"].max), hi)
    pars["log_B"].value = math.log(7.0)
    pars.update_constraints()
    assert math.isclose(pars["B"].value, 7.0) and pars["mu2"].value == 0.1 and pars["mu2"].vary
