"""Calibration: target files, misfits, resumable search, and the shipped calibrated preset."""

import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from stzlab.explore import calibrate as C
from stzlab.errors import ParameterError
from stzlab.model.params import load_params, presets

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLAIMS = ROOT / "data" / "paper_claims.toml"


def test_paper_claims_file_parses():
    claims = C.load_targets(CLAIMS)
    assert claims.normal_stresses == (2.0, 4.0, 6.0, 8.0) and claims.velocity == 5.0
    names = [t.quantity for t in claims.targets]
    assert {"n_events", "recurrence", "thickness_drop", "stick_rate_ratio", "recurrence_slope"} <= set(names)
    rec = next(t for t in claims.targets if t.quantity == "recurrence")
    assert (rec.lo, rec.hi) == (10.0, 20.0)


@pytest.mark.parametrize("text, match", [
    ("[runs]\nnormal_stress=[2]\n[[target]]\nquantity='nope'\nmin=1\n", "unknown quantity"),
    ("[runs]\nnormal_stress=[2]\n[[target]]\nquantity='recurrence'\nruns=[5]\nmin=1\n", "not in \\[runs\\]"),
    ("[runs]\nnormal_stress=[2]\n[[target]]\nquantity='recurrence'\n", "give min and/or max"),
    ("[runs]\nnormal_stress=[2]\n", "no \\[\\[target\\]\\]"),
    ("[runs\n", "not valid TOML"),
    ("[[target]]\nquantity='recurrence'\nmin=1\n", "\\[runs\\] needs normal_stress"),
])
def test_bad_target_files(tmp_path, text, match):
    f = tmp_path / "t.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=match):
        C.load_targets(f)


def test_misfit_is_zero_inside_and_scaled_outside():
    t = C.Target("rec", "recurrence", (4.0,), 10.0, 20.0)
    assert t.misfit(15.0) == 0 and t.misfit(25.0) == pytest.approx(0.5) and t.misfit(5.0) == pytest.approx(0.5)
    assert t.misfit(math.nan) == 2.0
    one_sided = C.Target("none", "n_events", (2.0,), -math.inf, 0.0)
    assert one_sided.misfit(3.0) == pytest.approx(3.0)


def test_table1_meets_only_the_steady_sliding_claims():
    """docs/model.md §9: Table 1 slides stably at 2-8 MPa."""
    out = C.evaluate(load_params("table1"), C.load_targets(CLAIMS))
    assert out["misfits"]["steady sliding at 2 MPa and below"] == 0
    assert out["misfits"]["stick-slip at 4-8 MPa"] > 0 and not out["passed"]
    assert all(q["n_events"] == 0 for q in out["per_run"].values())


def test_search_logs_every_evaluation_and_resumes(tmp_path):
    claims = C.load_targets(CLAIMS)
    box = {"r0": (1e-3, 5e-3, True)}
    log = tmp_path / "log.jsonl"
    best = C.search(claims, log, box=box, base_spec="table1", n_global=3, n_local=2, n_starts=1, jobs=1)
    recs = C.read_log(log)
    assert len([r for r in recs if r["stage"] == "global"]) == 3 and len(recs) >= 4
    assert best["score"] == min(r["score"] for r in recs)
    n = len(recs)
    with open(log, "a") as fh:  # a truncated last line (killed run) is ignored
        fh.write('{"index": 99, "sta')
    C.search(claims, log, box=box, base_spec="table1", n_global=3, n_local=0, n_starts=1, jobs=1)
    recs = C.read_log(log)
    assert len([r for r in recs if r["stage"] == "global"]) == 3  # nothing re-evaluated
    assert len(recs) >= n


def _verdict():
    path = ROOT / "reports" / "calibration" / "verdict.json"
    if not path.exists() or "paper-calibrated" not in presets():
        pytest.skip("no calibration verdict yet (run benchmarks/calibration_verdict.py)")
    return json.loads(path.read_text())


def _run_cli(tmp_path, p_mpa):
    sim = tmp_path / f"sim{p_mpa:g}.csv"
    subprocess.run([sys.executable, "-m", "stzlab", "simulate", "--params", "paper-calibrated", "--normal-stress",
                    str(p_mpa), "--duration", "200", "--dt", "0.01", "--out", str(sim)], check=True, capture_output=True)
    proc = subprocess.run([sys.executable, "-m", "stzlab", "events", str(sim), "--json"], check=True,
                          capture_output=True, text=True)
    return pd.read_csv(sim), json.loads(proc.stdout)


def test_calibrated_preset_meets_the_claims_the_verdict_says_it_meets(tmp_path):
    """Independent re-check through the CLI: stzlab simulate, then stzlab events (the lab detector)."""
    verdict = _verdict()
    met = verdict["presets"]["paper-calibrated"]["met"]
    runs = {p: _run_cli(tmp_path, p) for p in (2.0, 4.0, 6.0, 8.0)}

    def late(doc):  # events after the first (stzlab.events.late)
        return doc["events"][1:]

    checks = {
        "stick-slip at 4-8 MPa": lambda: all(len(late(runs[p][1])) >= 3 for p in (4.0, 6.0, 8.0)),
        "steady sliding at 2 MPa and below": lambda: len(late(runs[2.0][1])) == 0,
        "recurrence 10-20 s at gdot = 1e-2 /s": lambda: all(
            10 <= np.mean([e["recurrence"] for e in late(runs[p][1])[1:]]) <= 20 for p in (4.0, 6.0, 8.0)),
        "thickness drop about 12 µm": lambda: all(
            9 <= np.mean([e["thickness_drop"] for e in late(runs[p][1])]) <= 15 for p in (4.0, 6.0, 8.0)),
        "compactivity rises during stick": lambda: all(
            all(e["dilation_before"] > 0 for e in late(runs[p][1])[1:]) for p in (4.0, 6.0, 8.0)),
        "compactivity drops at slip": lambda: all(
            all(e["thickness_drop"] > 0 for e in late(runs[p][1])) for p in (4.0, 6.0, 8.0)),
        "recurrence decreases with normal stress": lambda: np.polyfit(
            [4.0, 6.0, 8.0], [np.mean([e["recurrence"] for e in late(runs[p][1])[1:]]) for p in (4.0, 6.0, 8.0)], 1)[0] <= 0,
    }
    sim8, doc8 = runs[8.0]
    ev = late(doc8)
    if ev:
        stick = np.ones(len(sim8), bool)
        for e in doc8["events"]:
            stick &= ~((sim8.time >= e["t_onset"] - 0.5) & (sim8.time <= e["t_end"] + 0.5))
        stick &= sim8.time > ev[0]["t_end"]
        ratio = float(np.median(sim8.gdot_pl[stick])) / 1e-2
        checks["stick-phase plastic rate below, but within 10x of, the imposed rate"] = lambda: 0.1 <= ratio <= 1.0
    for name, is_met in met.items():
        if is_met and name in checks:
            assert checks[name](), name
    assert sum(met.values()) >= 6  # the verdict's own count (docs/reproduction.md)
