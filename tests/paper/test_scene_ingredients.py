"""Scenes run the model they name: a reduced ingredient set only where a short paired run
finds it within 1 % of the full model for the preset (stzlab.paper.ingredients.choose)."""

import json
import math
import pathlib
import subprocess
import sys

import pytest

from stzlab import events, paper
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.paper import ingredients as I

ROOT = pathlib.Path(__file__).resolve().parents[2]
#: full model, table1-r0x10, 5 µm/s, 300 s, scipy Radau rtol 1e-8 (docs/model.md §9):
#: recurrence [s] and thickness drop [µm] per normal stress [MPa]
PUBLISHED = {4.0: (25.9, 39.9), 6.0: (23.7, 34.4), 8.0: (22.9, 30.7)}


def _full_model(preset, p, duration, dt=0.02):
    """Late-event statistics of an independent full-model run (no scene code)."""
    sim = simulate(load_params(preset), constant_rate(velocity=5.0, normal_stress=p, duration=duration), dt=dt)
    return events.late_statistics(events.native_catalogue(sim.raise_for_status()))


def test_g_constant_is_refused_where_g_varies_and_the_scene_matches_the_full_model():
    """table1-r0x10 at 8 MPa: with G and chi_hat constant the recurrence is ~14 % long
    (26.1 s against 22.9 s), so the scene must not run that set; what it runs reports the
    full model's recurrence and thickness drop within 2 % (an independent run and the
    published scipy-Radau numbers). Today's main ran G constant here and failed this."""
    choice = paper.choose_ingredients("fig4", "table1-r0x10", [8.0], 100.0, dt=0.02)
    assert "G" not in choice.off
    both = next(c for c in choice.checks if set(c.off) == {"chihat", "G"})
    assert not both.passed and both.differences["recurrence"] > 0.1
    run = paper.stick_slip("table1-r0x10", [8.0], 100.0, 5.0, 0.02, figure="fig4")[8.0]
    got, full = paper.late_stats(run), _full_model("table1-r0x10", 8.0, 100.0)
    for q, published in zip(("recurrence", "thickness_drop"), PUBLISHED[8.0]):
        assert got[q] == pytest.approx(full[q], rel=0.02)
        assert got[q] == pytest.approx(published, rel=0.02)
    assert run.ingredients.off == choice.off and run.overrides == choice.overrides


def test_a_used_reduced_set_is_within_tolerance_of_the_full_model_over_the_whole_run():
    """The set the check picks for table1-r0x10 (chi_hat constant) is within 1 % of an
    independent full-model run over the scene's whole duration, not only the check window,
    at the lowest and highest pressure; the measured differences and speed are printed."""
    runs = paper.stick_slip("table1-r0x10", [4.0, 8.0], 120.0, 5.0, 0.02, figure="fig8")
    choice = runs[8.0].ingredients
    assert choice.reduced and all(d <= I.TOLERANCE for d in choice.checks[-1].differences.values())
    for p, run in runs.items():
        assert run.overrides == choice.overrides
        got, full = paper.late_stats(run), _full_model("table1-r0x10", p, 120.0)
        for q in ("recurrence", "stress_drop", "thickness_drop"):
            assert got[q] == pytest.approx(full[q], rel=I.TOLERANCE), (p, q)
    text = paper.describe_ingredients(runs)
    assert "→ used" in text and "faster" in text and "recurrence" in text


def test_without_a_passing_reduced_set_the_scene_runs_the_full_model():
    """A tolerance nothing meets: every candidate fails, the full model runs (its runs are
    bitwise those of an independent full-model run) and the notebook line says so."""
    runner_calls = []

    def runner(ov, p, span):
        runner_calls.append(ov)
        load = constant_rate(velocity=5.0, normal_stress=p, duration=span)
        return paper.simulate_run("table1-r0x10", load, 0.02, ov)

    choice = I.choose("fig6", "table1-r0x10", runner, [8.0], 100.0, tolerance=1e-9)
    assert choice.off == () and choice.overrides == {} and not choice.reduced
    assert [c.off for c in choice.checks] == I.candidates("fig6") == [("chihat", "G"), ("chihat",), ("G",)]
    assert "full model used" in choice.describe()
    assert runner_calls[0] is None  # the full model's check run comes first
    # 50 s hold 2 events of the full model (< MIN_EVENTS): the check ran the whole 100 s, and
    # that full-model run is the scene's (reused, not rerun)
    assert choice.windows == {8.0: 100.0}
    got = events.late_statistics(choice.runs[8.0].catalogue)
    assert got["recurrence"] == pytest.approx(_full_model("table1-r0x10", 8.0, 100.0)["recurrence"], rel=1e-9)


def test_relative_differences_treat_missing_numbers_as_a_regime_change():
    full = {"recurrence": 10.0, "thickness_drop": math.nan, "stress_drop": 2.0, "events": 5.0}
    assert I.relative_differences(
        full, {"recurrence": 10.1, "thickness_drop": math.nan, "stress_drop": math.nan, "events": 4.0}
    ) == {"recurrence": pytest.approx(0.01), "stress_drop": math.inf, "events": 0.0}
    assert I.relative_differences({"events": 3.0}, {"events": 0.0}) == {"events": math.inf}


def test_no_scene_claims_the_full_model_changes_nothing():
    """The unconditional 'adds these back without changing the figure's verdicts' is gone."""
    texts = [p.read_text(encoding="utf-8") for p in (ROOT / "notebooks").glob("fig*.py")]
    texts.append((ROOT / "stzlab" / "paper" / "ingredients.py").read_text(encoding="utf-8"))
    assert not any("without changing the figure" in t for t in texts)
    assert I.describe("fig2") == "fig2: full model" and I.candidates("fig3") == []


@pytest.mark.slow
def test_reproduce_fig4_fig6_on_table1_r0x10_matches_the_full_model(tmp_path):
    """The issue's acceptance: `stzlab reproduce --only fig4,fig6 --set preset=table1-r0x10`
    reports recurrence and thickness drop at 4, 6, 8 MPa within 2 % of the full model
    (`stzlab simulate` + `stzlab events`, the lab detector on the simulated table)."""
    out = tmp_path / "r"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "stzlab",
            "reproduce",
            "--only",
            "fig4,fig6",
            "--set",
            "preset=table1-r0x10",
            "--out",
            str(out),
        ],
        check=False,
        capture_output=True,
        cwd=tmp_path,
    )
    values = {k: v for r in json.loads((out / "index.json").read_text())["reports"] for k, v in r["values"].items()}
    printed = (out / "fig4_stick_slip_stress.html").read_text(encoding="utf-8")
    assert "paired check against the full model" in printed and "faster → used" in printed
    for p in (4, 6, 8):
        sim = tmp_path / f"sim{p}.csv"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "stzlab",
                "simulate",
                "--params",
                "table1-r0x10",
                "--normal-stress",
                str(p),
                "--velocity",
                "5",
                "--duration",
                "200",
                "--out",
                str(sim),
            ],
            check=True,
            capture_output=True,
        )
        summary = json.loads(
            subprocess.run(
                [sys.executable, "-m", "stzlab", "events", str(sim), "--json"],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
        )["summary"]
        assert values[f"recurrence_{p}MPa"] == pytest.approx(summary["recurrence_mean"], rel=0.02)
        assert values[f"thickness_drop_{p}MPa"] == pytest.approx(summary["thickness_drop_mean"], rel=0.02)
        assert values[f"recurrence_{p}MPa"] == pytest.approx(PUBLISHED[float(p)][0], rel=0.02)
