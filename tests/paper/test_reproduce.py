"""stzlab reproduce: every notebook runs in quick mode without an error cell, reports come
from the run (a changed parameter changes the reported number), failures are reported with
their cell while the other notebooks still run, and bad input gives one-line errors."""

import json
import math

import pytest

from stzlab import paper as scenes
from stzlab.cli import main
from stzlab.errors import ParameterError
from stzlab.paper import reproduce


@pytest.fixture(scope="module")
def quick_build(tmp_path_factory):
    out = tmp_path_factory.mktemp("reports")
    outcomes = reproduce.build(out, quick=True)
    return out, {o.key: o for o in outcomes}


def test_every_notebook_runs_in_quick_mode_without_error_cells(quick_build):
    out, outcomes = quick_build
    assert set(outcomes) == set(reproduce.NOTEBOOKS)
    for o in outcomes.values():
        assert o.status == "ok", f"{o.name} failed in cell {o.cell}: {o.error}"
        assert o.claims, f"{o.name} published no claim table"
        assert o.parameters["quick"] is True
        html = (out / o.report).read_text(encoding="utf-8")
        assert "Verdict:" in html
        assert "Traceback" not in html and "ename" not in html
    index = json.loads((out / "index.json").read_text(encoding="utf-8"))
    assert index["meta"]["quick"] is True
    assert [r["key"] for r in index["reports"]] == list(reproduce.NOTEBOOKS)
    assert "stzlab" in (out / "index.html").read_text(encoding="utf-8")


def test_figure_notebooks_write_their_pngs(quick_build):
    out, outcomes = quick_build
    for key in ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8"):
        pngs = list((out / "figures").glob(f"{key}_*.png"))
        assert pngs and all(p.stat().st_size > 10_000 for p in pngs), key


def test_reported_numbers_come_from_the_run(quick_build, tmp_path):
    """Fig 4 at 4 µm/s instead of 5: the reported recurrence changes, equals the value the
    scene computes for the same settings, and is longer (slower loading)."""
    _, outcomes = quick_build
    base = outcomes["fig4"].values["recurrence_8MPa"]
    (o,) = reproduce.build(tmp_path, quick=True, only=["fig4"], overrides={"velocity": 4.0, "pressures": [8.0]})
    assert o.status == "ok", o.error
    got = o.values["recurrence_8MPa"]
    cfg = scenes.settings("stick_slip", quick=True)
    run = scenes.stick_slip(None, [8.0], cfg["duration"], 4.0, cfg["dt"], figure="fig4")[8.0]
    assert got == pytest.approx(scenes.late_stats(run)["recurrence"], rel=1e-9)
    assert math.isfinite(base) and got > 1.1 * base


def _notebook(path, source):
    """A jupytext percent source: parameters cell, then ``source``."""
    path.write_text(
        f'# %% tags=["parameters"]\nquick = False\nfigures_dir = None\nx = 1\n\n# %%\n{source}\n', encoding="utf-8"
    )


def test_a_failing_notebook_is_reported_with_its_cell_and_the_others_still_run(tmp_path, monkeypatch):
    nbdir = tmp_path / "nb"
    nbdir.mkdir()
    _notebook(nbdir / "bad.py", "raise ValueError('deliberate failure x=' + str(x))")
    _notebook(nbdir / "good.py", "y = x + 1")
    monkeypatch.setattr(reproduce, "NOTEBOOKS", {"bad": "bad", "good": "good"})
    outcomes = reproduce.build(tmp_path / "out", nb_dir=nbdir, overrides={"x": 7})
    bad, good = outcomes
    assert bad.status == "error" and bad.cell == 2  # 0 parameters, 1 injected, 2 the raise
    assert "ValueError: deliberate failure x=7" in bad.error
    assert good.status == "ok"
    assert reproduce.exit_status(outcomes) == reproduce.EXIT_ERROR
    assert "deliberate failure x=7" in (tmp_path / "out" / "index.html").read_text(encoding="utf-8")


def test_exit_status_distinguishes_errors_and_failed_claims():
    ok = reproduce.Outcome("a", "a", verdict="pass")
    failed = reproduce.Outcome("b", "b", verdict="fail")
    broken = reproduce.Outcome("c", "c", status="error", verdict="error")
    assert reproduce.exit_status([ok]) == reproduce.EXIT_OK
    assert reproduce.exit_status([ok, failed]) == reproduce.EXIT_OK  # a failed claim is a finding
    assert reproduce.exit_status([ok, failed], strict=True) == reproduce.EXIT_CLAIM_FAILED
    assert reproduce.exit_status([failed, broken]) == reproduce.EXIT_ERROR


def test_parameters_are_injected_by_papermill_and_unknown_names_rejected(tmp_path):
    src = tmp_path / "p.py"
    _notebook(src, "print(x * 2)")
    nb, exc = reproduce.execute(src, {"x": 21, "quick": True}, tmp_path / "p.ipynb")
    assert exc is None
    assert [c.metadata.get("tags") for c in nb.cells][:2] == [["parameters"], ["injected-parameters"]]
    assert nb.cells[2].outputs[0]["text"] == "42\n"
    assert reproduce.parameter_values(nb) == {"quick": True, "figures_dir": None, "x": 21}
    with pytest.raises(ParameterError, match="unknown notebook parameter.*xx.*this notebook has figures_dir, quick, x"):
        reproduce.execute(src, {"xx": 1}, tmp_path / "q.ipynb")
    (tmp_path / "none.py").write_text("# %%\nx = 1\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="notebook has no cell tagged 'parameters'"):
        reproduce.execute(tmp_path / "none.py", {}, tmp_path / "r.ipynb")
    (tmp_path / "eq.py").write_text('# %% tags=["parameters"]\nv = 5.0  # rate, gdot = 1e-2\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="papermill cannot read parameter.*v of the parameters cell"):
        reproduce.execute(tmp_path / "eq.py", {}, tmp_path / "s.ipynb")


def test_notebook_sources_are_percent_scripts_with_a_parameters_cell():
    """notebooks/<name>.py is the one source: each reads with jupytext and has the parameters
    reproduce injects; no stale .ipynb copies sit beside them."""
    nb_dir = reproduce.notebooks_dir()
    assert not list(nb_dir.glob("*.ipynb"))
    for name in reproduce.NOTEBOOKS.values():
        nb = reproduce.read_notebook(nb_dir / f"{name}.py")
        reproduce.check_parameters(nb, {"quick": True, "figures_dir": "x"})


def test_overrides_and_selection():
    assert reproduce.parse_overrides(["pressures=[4, 8]", "preset=table1", "experiment=data/p1.txt", "x=None"]) == {
        "pressures": [4, 8],
        "preset": "table1",
        "experiment": "data/p1.txt",
        "x": None,
    }
    with pytest.raises(ParameterError, match="--set 'nope': expected NAME=VALUE"):
        reproduce.parse_overrides(["nope"])
    assert list(reproduce.select(["fig7", "fig2_velocity_step"])) == ["fig2", "fig7"]
    with pytest.raises(ParameterError, match="unknown report 'fig9' in --only"):
        reproduce.select(["fig9"])


def test_cli_bad_only_is_one_line_exit_2(capsys, tmp_path):
    assert main(["reproduce", "--only", "fig9", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown report 'fig9'" in err[0]


def test_verdict_counts_only_counted_tested_claims():
    c = scenes.Claim
    assert scenes.figure_verdict([c("4", "a", "x", "", "", "pass"), c("4", "t1", "x", "", "", "fail", False)]) == "pass"
    assert scenes.figure_verdict([c("4", "a", "x", "", "", "pass"), c("4", "a", "y", "", "", "fail")]) == "fail"
    assert scenes.figure_verdict([c("4", "a", "x", "", "", "not tested")]) == "not tested"


def test_fig5_overlays_a_real_record_when_given(tmp_path):
    """The experiment parameter reads a lab file (here the bundled p655 record, reduced with
    its recipe) and compares its detected events with the model's; the claim rows name the file."""
    root = scenes.repository_path("data", "p655")
    (o,) = reproduce.build(
        tmp_path,
        quick=True,
        only=["fig5"],
        overrides={"experiment": str(root / "p655intact100l"), "recipe": str(root / "p655_recipe.toml")},
    )
    assert o.status == "ok", o.error
    vs = [c for c in o.claims if "p655intact100l" in c["source"]]
    assert [c["claim"] for c in vs] == [
        "model recurrence agrees with experiment",
        "model stress drop agrees with experiment",
    ]
    assert all(c["verdict"] in ("pass", "fail") for c in vs)
    assert any("(stated, not data)" in c["stated"] for c in o.claims)


def test_a_missing_notebook_is_an_error_row_not_a_crash(tmp_path, monkeypatch):
    monkeypatch.setattr(reproduce, "NOTEBOOKS", {"gone": "gone"})
    (o,) = reproduce.build(tmp_path / "out", nb_dir=tmp_path)
    assert o.status == "error" and "gone.py not found" in o.error
    assert reproduce.exit_status([o]) == reproduce.EXIT_ERROR


def test_effective_parameters_come_from_papermill_metadata():
    """The values papermill records in the notebook's metadata win over the defaults, whatever
    the cells hold; a default that is not a literal stays as its source text."""
    import nbformat

    nb = nbformat.v4.new_notebook(
        metadata={"kernelspec": dict(reproduce.KERNELSPEC), "papermill": {"parameters": {"x": 2, "r": float("nan")}}}
    )
    nb.cells = [nbformat.v4.new_code_cell("x = 1\nr = 0.5\nn = len('ab')", metadata={"tags": ["parameters"]})]
    vals = reproduce.parameter_values(nb)
    assert vals["x"] == 2 and vals["r"] != vals["r"] and vals["n"] == "len('ab')"
