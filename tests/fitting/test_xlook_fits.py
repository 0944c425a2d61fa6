"""xlook's qi/qi_tool fits: known truth of generated data (both laws, weighting, forward
mode), the model column, and p655 against the fit results xlook printed in its own copy of
p655_r (PennStateRockandSedimentMechanics/xlook, example/p655_r)."""

import functools
import json
import os

import numpy as np
import pandas as pd
import pytest

from stzlab import data as io
from stzlab.cli import main
from stzlab.data import xlook
from stzlab.fitting import xlook_fits
from stzlab.recordmeta import meta_of
from tests.fitting.test_rsf_fit import TRUE, synthetic

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655")
P655 = os.path.join(DATA, "p655intact100l")
#: xlook example/p655_r, the 100 MPa step 2.2 -> 22 µm/s: printed values and std devs
XLOOK = {"mu0": (0.487596, 0.000026), "a": (0.006005, 0.000053), "b": (0.004230, 0.000051), "Dc": (17.745, 0.334)}
ORDER_AND_FIT = (
    "order 1 0 -1\nqi_tool.r 1 6 9 24303 24533 25084 24559 0 1e-3 {lam} 0 1.6e-3 2.2 22 {mu0} {a} {b} {dc} 1 -1\n"
)


def step_table(law):
    df = synthetic(law, n=301)  # step at row 50 (t = 5 s), 2 -> 20 µm/s
    t = pd.DataFrame({"disp": df["lp_disp"], "mu": df["mu"]})
    t.attrs = {"units": {"disp": "micron", "mu": "."}}
    return t


def run(tmp_path, table, body):
    path = tmp_path / "fit_r"
    path.write_text("begin\n" + body + "\nend\n")
    return xlook.run(table, path, fit=xlook_fits.fit)


@pytest.mark.parametrize("law, letter", [("aging", "d"), ("slip", "r")])
def test_qi_recovers_the_generating_parameters(tmp_path, law, letter):
    qi = f"qi.{letter} 1 2 3 0 50 300 50 0 1e-4 0.1 {{wc}} {TRUE['k']} 2 20 0.6 0.005 0.008 8 1 -1"
    r = run(tmp_path, step_table(law), qi.format(wc=0) + "\n" + qi.format(wc=0.5))
    plain, weighted = r.fits
    assert plain["law"] == law and plain["line"] == 2 and plain["success"]
    for name in ("a", "b", "Dc"):
        p = plain["params"][name]
        assert abs(p["value"] - TRUE[name]) < 3 * p["stderr"], (name, p)
        w = weighted["params"][name]  # weights move the estimate by well under its error
        assert abs(w["value"] - p["value"]) < 2 * p["stderr"] and w["stderr"] > 0
    assert plain["params"]["mu0"]["value"] == pytest.approx(0.62, abs=1e-3)
    model = r.table[f"mod_mu1_{letter}"].to_numpy()
    assert np.all(model[:51] == model[0])  # steady before the step row, as xlook
    assert meta_of(r.table).units[f"mod_mu1_{letter}"] == "."


def test_qi_fits_are_the_one_fit_result_with_the_documented_json(tmp_path):
    """Every qi request gives the FitResult every fit gives (XlookDetails); its to_json is the
    FITS.json entry of docs/xlook.md, also for a request that cannot run."""
    from stzlab.fitting.details import XlookDetails
    from stzlab.fitting.result import FitResult

    results = []

    def keep(table, req):
        results.append(xlook_fits.fit(table, req))
        return results[-1]

    qi = f"qi.d 1 2 3 0 50 300 50 0 1e-4 0.1 0 {TRUE['k']} 2 20 0.6 0.005 0.008 8 1 -1"
    bad = f"qi.d 1 2 3 0 350 600 350 0 1e-4 0.1 0 {TRUE['k']} 2 20 0.6 0.005 0.008 8 1 -1"  # rows 350-600 repeat
    t = step_table("aging")
    t = pd.concat([t, t.iloc[-1:].loc[[300] * 300]], ignore_index=True)  # a repeated displacement from row 301
    path = tmp_path / "fit_r"
    path.write_text("begin\n" + qi + "\n" + bad + "\nend\n")
    r = xlook.run(t, path, fit=keep)
    good, failed = results
    assert all(isinstance(x, FitResult) and isinstance(x.details, XlookDetails) for x in results)
    assert r.fits == [good.to_json(), failed.to_json()]
    assert list(r.fits[0]) == ["line", "command", "law", "states", "params", "chisqr", "success", "ndata", "message"]
    assert r.fits[0]["line"] == 2 and r.fits[0]["params"]["Dc"]["value"] == pytest.approx(TRUE["Dc"], rel=0.05)
    assert r.fits[1]["params"] is None and not r.fits[1]["success"] and "does not increase" in r.fits[1]["message"]
    assert good.details.friction.shape == (301,) and failed.details.friction is None
    assert "[[xlook fit]] r-file line 2" in good.report()


def test_xlook_weights_and_the_prompted_end_weight_row(tmp_path):
    line = "qi.d 1 2 3 0 50 300 60 0 1e-4 0.1 {wc} 0.002 2 20 0.6 0.005 0.008 8 1 -1"
    r = run(tmp_path, step_table("aging"), line.format(wc=-4) + "\n120\nquit\nmath 1 * 2 = 4 x .")
    assert r.warnings == [] and "x" not in r.table.columns  # '120' answered the prompt
    assert r.fits[0]["success"] and [s[0] for s in r.skipped] == [4]
    req = lambda wc, end=0: type(
        "R",
        (),
        dict(
            wc=wc,
            vs=50,
            first=0,
            last=300,  # noqa: E731
            weight_row=60,
            end_weight_row=end,
        ),
    )
    w = xlook_fits.weights(req(-4, 120), 301)
    assert np.all(w[60:121] == 4) and np.all(w[:60] == 1) and np.all(w[121:] == 1)
    w = xlook_fits.weights(req(0.5), 301)  # rows 49..300 get (252/j)^0.5, j = 1..252
    np.testing.assert_allclose(w[49:], np.sqrt(252.0 / np.arange(1, 253)))
    assert np.all(w[:49] == 1)


def test_forward_mode_reproduces_noise_free_data(tmp_path):
    t = step_table("aging")
    t["mu"] = synthetic("aging", n=301, noise=0.0)["mu"].to_numpy()
    line = f"qi.d 1 2 3 0 50 300 50 0 1e-4 -0.1 0 {TRUE['k']} 2 20 0.62 {TRUE['a']} {TRUE['b']} {TRUE['Dc']} 1 -1"
    fit = run(tmp_path, t, line).fits[0]
    assert fit["forward_only"] and fit["chisqr"] < 1e-14  # ~rtol^2 x n


def test_qi_without_order_fails_clearly_and_the_run_goes_on(tmp_path):
    t = step_table("aging")
    t.loc[100, "disp"] = t.loc[99, "disp"]  # a repeated displacement count
    r = run(
        tmp_path, t, "qi.d 1 2 3 0 50 300 50 0 1e-4 0.1 0 0.002 2 20 0.6 0.005 0.008 8 1 -1\nmath 1 * 2 = 4 twice ."
    )
    assert not r.fits[0]["success"] and "does not increase at row 100" in r.fits[0]["message"]
    assert any("fit failed" in w for w in r.warnings) and "twice" in r.table.columns


@pytest.fixture(scope="module")
def p655_runs(tmp_path_factory):
    """p655_r + xlook's 'order' and 'qi_tool.r' lines, as printed, and without the spike
    removal (offset_int 2 4075 4089 y), which xlook's printed numbers turn out not to have."""
    base = open(os.path.join(DATA, "p655_r")).read()
    raw = io.read(P655)
    out = {}
    for name, text in (("bundled", base), ("no_spike", base.replace("offset_int 2 4075 4089 y\n", ""))):
        for mode, lam, start in (
            ("fit", 0.1, (0.4877, 0.0067, 0.005, 10)),
            ("xlook_iteration", 0.1, (0.4877, 0.0067, 0.005, 10)),
            ("at_xlook", -0.1, (0.487596, 0.006005, 0.004230, 17.745063)),
        ):
            if name == "bundled" and mode != "fit":
                continue
            fit = functools.partial(xlook_fits.fit, iteration="xlook" if mode == "xlook_iteration" else "lmfit")
            cut = text.rindex("\nend")
            body = (
                text[: cut + 1]
                + ORDER_AND_FIT.format(lam=lam, mu0=start[0], a=start[1], b=start[2], dc=start[3])
                + text[cut + 1 :]
            )
            path = tmp_path_factory.mktemp("p655") / "p655_q_r"
            path.write_text(body)
            out[name, mode] = xlook.run(raw, path, fit=fit)
    return out


def test_p655_fit_against_xlooks_printed_results(p655_runs):
    fit = p655_runs["no_spike", "fit"].fits[0]
    assert fit["success"] and fit["law"] == "slip" and fit["ndata"] == 782
    p = {n: fit["params"][n]["value"] for n in XLOOK}
    assert abs(p["mu0"] - XLOOK["mu0"][0]) < XLOOK["mu0"][1]
    for n in ("a", "b", "Dc"):  # 2.0-2.1 printed std devs: xlook stops early (docs/xlook.md)
        assert abs(p[n] - XLOOK[n][0]) < 2.5 * XLOOK[n][1], n
    assert p["a"] - p["b"] == pytest.approx(0.001775, abs=2e-5)  # xlook's a-b
    for n in XLOOK:  # our standard errors are xlook's
        assert fit["params"][n]["stderr"] == pytest.approx(XLOOK[n][1], rel=0.06), n
    at_xlook = p655_runs["no_spike", "at_xlook"].fits[0]["chisqr"]
    assert round(at_xlook, 6) == 0.000129 and fit["chisqr"] < at_xlook < 1.01 * fit["chisqr"]


def test_p655_xlooks_own_iteration_on_our_model_gives_xlooks_numbers(p655_runs):
    fit = p655_runs["no_spike", "xlook_iteration"].fits[0]
    assert fit["success"] and fit["iterations"] == 28  # xlook printed "Iteration: 28"
    for n, (value, sd) in XLOOK.items():
        assert abs(fit["params"][n]["value"] - value) < 0.2 * sd, n
        assert fit["params"][n]["stderr"] == pytest.approx(sd, rel=0.06), n
    assert round(fit["chisqr"], 6) == 0.000129


def test_p655_spike_removal_shifts_mu0_by_the_shear_offset(p655_runs):
    with_spike = p655_runs["bundled", "fit"]
    no_spike = p655_runs["no_spike", "fit"]
    d_mu0 = no_spike.fits[0]["params"]["mu0"]["value"] - with_spike.fits[0]["params"]["mu0"]["value"]
    rows = slice(24303, 24534)
    tau_shift = (no_spike.table["Shear_stress"] - with_spike.table["Shear_stress"]).to_numpy()[rows]
    expect = np.mean(tau_shift / with_spike.table["Nor_stress"].to_numpy()[rows])
    assert d_mu0 == pytest.approx(expect, rel=0.02) and expect > 10 * XLOOK["mu0"][1]


def test_cli_fits_json_and_recipe(tmp_path, capsys):
    base = open(os.path.join(DATA, "p655_r")).read()
    cut = base.rindex("\nend")
    rfile = tmp_path / "p655_q_r"
    rfile.write_text(
        base[: cut + 1] + ORDER_AND_FIT.format(lam=0.1, mu0=0.4877, a=0.0067, b=0.005, dc=10) + base[cut + 1 :]
    )
    out, fits, recipe = tmp_path / "x.csv", tmp_path / "fits.json", tmp_path / "x.toml"
    assert (
        main(
            ["reduce", P655, "--rfile", str(rfile), "--out", str(out), "--fits", str(fits), "--to-recipe", str(recipe)]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "command(s) run" in text and "line 4: read" in text
    entry = json.loads(fits.read_text())[0]
    line = base[: cut + 1].count("\n") + 2  # 'order' then 'qi_tool.r'
    assert entry["command"].startswith("qi_tool.r 1 6 9 24303")
    assert set(entry["params"]) == {"mu0", "a", "b", "Dc", "k"}
    assert set(entry["params"]["a"]) == {"value", "stderr"} and entry["line"] == line
    assert f"fits on r-file line(s) [{line}]" in recipe.read_text()
    again = tmp_path / "again.csv"
    assert main(["reduce", P655, "--recipe", str(recipe), "--out", str(again)]) == 0
    a, b = pd.read_csv(out, skiprows=[1]), pd.read_csv(again, skiprows=[1])
    assert list(a.columns.drop("mod_mu1_r")) == list(b.columns)
    pd.testing.assert_frame_equal(a.drop(columns="mod_mu1_r"), b)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--fits", "f.json"], "go with --rfile"),
        (["--xlook-iteration"], "go with --rfile"),
        (["--rfile", "RFILE", "--to-recipe", "r.json"], "cannot write a file with '.json'; use .toml"),
        (["--rfile", "RFILE", "--strict"], "com_file"),
    ],
)
def test_cli_bad_input_one_line_exit_2(tmp_path, capsys, extra, message):
    extra = [os.path.join(DATA, "p655_r") if e == "RFILE" else str(tmp_path / e) if "." in e else e for e in extra]
    args = ["reduce", P655, "--out", str(tmp_path / "x.csv")] + extra
    if "--rfile" not in extra:
        args += ["--recipe", os.path.join(DATA, "p655_recipe.toml")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.csv").exists()
