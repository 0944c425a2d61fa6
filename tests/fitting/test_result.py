"""The one fit result type (fitting.result) and the STZ fits' log-scale parameters: lmfit's
propagation through exp(log_<name>) against the closed-form covariance of a linear least-squares
problem and against the scatter of refits of independent noise realisations."""

import json
import subprocess
import sys

import lmfit
import numpy as np
import pandas as pd
import pytest

from stzlab.fitting import details, result, stz
from stzlab.model.presets import load_params

TRUTH = {"mu2": 0.2, "p1": 1000.0}  # p1 is fitted on a log axis (PARAMETER_RANGES)
X = np.linspace(0.0, 1e-4, 200)
SIGMA = 0.01


def _data(seed):
    return TRUTH["mu2"] + TRUTH["p1"] * X + np.random.default_rng(seed).normal(0.0, SIGMA, X.size)


def _fit(y):
    """y = mu2 + p1 x fitted with the STZ fit's parameters (p1 = exp(log_p1))."""
    pars = stz.make_parameters(load_params("table1"), ["mu2", "p1"])
    out = lmfit.minimize(lambda pp: pp["mu2"].value + pp["p1"].value * X - y, pars, method="least_squares")
    return result.from_minimizer(
        out,
        "stz",
        result.why_no_uncertainties(out, None),
        {"p1": "Pa"},
        names=["mu2", "p1"],
        correl_names=["mu2", "p1"],
        json_names=("mu2", "p1"),
    )


def test_log_parameter_stderr_and_correlation_are_the_linear_least_squares_ones():
    y = _data(0)
    res = _fit(y)
    assert not res.why_no_uncertainties
    A = np.vstack([np.ones_like(X), X]).T  # closed form: cov = s^2 (A^T A)^-1, s^2 = SSE / (n - 2)
    coef, sse, *_ = np.linalg.lstsq(A, y, rcond=None)
    cov = sse[0] / (X.size - 2) * np.linalg.inv(A.T @ A)
    assert res.values["p1"] == pytest.approx(coef[1], rel=1e-6)
    assert res.stderr["p1"] == pytest.approx(np.sqrt(cov[1, 1]), rel=1e-4)
    assert res.stderr["mu2"] == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-4)
    r = cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1])
    assert res.correl["p1"]["mu2"] == pytest.approx(r, abs=1e-4)
    assert res.correl["mu2"]["p1"] == pytest.approx(r, abs=1e-4)
    assert res.lmfit.params["log_p1"].stderr == pytest.approx(res.stderr["p1"] / res.values["p1"], rel=1e-4)


def test_log_parameter_stderr_matches_the_scatter_of_refits():
    """Standard deviation of p1 over 300 independent noise realisations = the stated stderr (±10 %)."""
    stated = _fit(_data(0)).stderr["p1"]
    refits = [_fit(_data(seed)).values["p1"] for seed in range(1, 301)]
    assert np.std(refits, ddof=1) == pytest.approx(stated, rel=0.1)
    assert np.mean(refits) == pytest.approx(TRUTH["p1"], abs=3 * stated / np.sqrt(300))


def test_json_shape_and_report_of_an_stz_result():
    res = _fit(_data(0))
    doc = json.loads(json.dumps(res.to_json(), default=float))
    assert doc["model"] == "stz" and "law" not in doc
    assert set(doc["params"]) == {"mu2", "p1"}
    assert doc["params"]["p1"] == {"value": res.values["p1"], "stderr": res.stderr["p1"]}
    assert doc["correl"]["p1"]["mu2"] == pytest.approx(res.correl["p1"]["mu2"])
    assert doc["why_no_uncertainties"] is None
    text = res.report()
    assert "[[STZ fit]]" in text and "p1 Pa" in text and "log_p1" in text and "exp(log_p1)" in text


def test_failed_residual_policy_replaces_only_points_the_model_did_not_produce():
    r = result.penalise([0.1, np.nan, -0.2, np.inf], result.RSF_PENALTY)
    assert r.tolist() == [0.1, 1.0, -0.2, 1.0]


def test_an_rsf_fit_is_the_one_fit_result_with_the_documented_json():
    """fit_rsf returns the FitResult every fit returns, its RSF part in RSFDetails; the JSON is
    docs/rsf.md §6's and the values recover the synthetic record's truth."""
    from stzlab.fitting import rsf, steps
    from tests.fitting.test_rsf_fit import TRUE, synthetic

    df = synthetic("aging", n=301)
    res = rsf.fit_rsf([steps.window_from_table(df, rows=(0, len(df)))], law="aging", stiffness=TRUE["k"])
    assert isinstance(res, result.FitResult) and isinstance(res.details, details.RSFDetails) and res.model == "rsf"
    assert res.details.law == "aging" and len(res.details.windows) == 1
    doc = json.loads(json.dumps(res.to_json(), default=float))
    assert list(doc) == ["law", "params", "chisqr", "redchi", "success", "doubts"] and doc["law"] == "aging"
    assert list(doc["params"]) == ["mu0", "a", "b", "Dc", "k"]
    assert doc["params"]["Dc"]["value"] == pytest.approx(TRUE["Dc"], rel=0.05)
    assert "[[Rate-and-state fit]]" in res.report() and len(res.curves()) == 1


def test_the_result_dispatches_on_its_details_not_on_the_model_name():
    """No ``... .model == ...`` branch in fitting/result.py or details.py: each kind's details say how it reads."""
    import ast
    import pathlib

    for module in (result, details):
        tree = ast.parse(pathlib.Path(module.__file__).read_text())
        branches = [
            n.lineno
            for n in ast.walk(tree)
            if isinstance(n, ast.Compare)
            and any(isinstance(x, ast.Attribute) and x.attr == "model" for x in [n.left, *n.comparators])
        ]
        assert branches == [], module.__name__
    assert _fit(_data(0)).details == details.STZDetails()  # the empty STZ details of a bare from_minimizer
    with pytest.raises(Exception, match="curves"):
        _fit(_data(0)).curves()


def test_a_fit_the_data_do_not_determine_is_flagged(tmp_path):
    """A step in lp_disp with no friction response at all: a, b and Dc are not determined
    (their errors exceed their values), and the fit must say so instead of passing quietly."""
    t = np.linspace(0.0, 30.0, 601)
    lp = np.where(t < 5.0, 2.0 * t, 10.0 + 20.0 * (t - 5.0))
    rec = pd.DataFrame({"time": t, "lp_disp": lp, "mu": 0.62 + np.random.default_rng(1).normal(0, 2e-4, t.size)})
    path = tmp_path / "noresponse.csv"
    rec.to_csv(path, index=False)
    r = subprocess.run(
        [sys.executable, "-m", "stzlab", "fit", "rsf", str(path), "--rows", "0:601", "--stiffness", "0.002"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0 and "warning:" in r.stderr
    assert "the data do not determine it" in r.stderr or "uncertainties not available" in r.stderr
    assert "[[Doubts]]" in r.stdout or "[[Uncertainties]]" in r.stdout


def test_a_well_determined_fit_has_no_doubts():
    """Data of the aging law with known a, b, Dc (tests/fitting/test_rsf_fit.py's synthetic record):
    the recovered values have small errors, so nothing is flagged."""
    from stzlab.fitting import rsf, steps
    from tests.fitting.test_rsf_fit import synthetic

    df = synthetic("aging")
    res = rsf.fit_rsf([steps.window_from_table(df, rows=(0, len(df)))], law="aging", stiffness=2e-3)
    assert res.success and res.doubts() == [] and "[[Doubts]]" not in res.report()


@pytest.mark.parametrize("cond, singular", [(3e7, False), (3e8, True)])
def test_a_jacobian_conditioned_beyond_1e8_names_the_unconstrained_direction(cond, singular):
    """SINGULAR_CONDITION (1e8, docs/rsf.md §5): residuals a + b and a + (1 + e) b at a = b = 1
    have a Jacobian [[1, 1], [1, 1 + e]] of condition number 4 / e (analytic). Without error
    bars, 3e8 names a and b as unconstrained ("singular covariance"), 3e7 is a covariance that
    is only not positive definite. A limit of 1e9 or 1e7 turns one around."""
    from types import SimpleNamespace

    e = 4.0 / cond
    pars = lmfit.Parameters()
    pars.add("a", value=1.0)
    pars.add("b", value=1.0)
    out = SimpleNamespace(params=pars, success=True, errorbars=False, covar=np.eye(2))

    def residual(p):
        return np.array([p["a"].value + p["b"].value, p["a"].value + (1.0 + e) * p["b"].value])

    assert result.null_direction(out, residual)[1] == pytest.approx(cond, rel=0.05)
    why = result.why_no_uncertainties(out, residual)
    if singular:
        assert why.startswith("singular covariance: the data do not constrain a, b independently")
    else:
        assert why == "the covariance matrix is not positive definite"
