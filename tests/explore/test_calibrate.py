"""Calibration: target files, misfits, resumable search, and the shipped calibrated preset."""

import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from stzlab.errors import ParameterError
from stzlab.explore import calibrate as C
from stzlab.explore import calibration_log as L
from stzlab.explore import stages as S
from stzlab.explore.records import Evaluation, Rate
from stzlab.model.presets import load_params, presets

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLAIMS = ROOT / "data" / "paper_claims.toml"


def test_paper_claims_file_parses():
    claims = C.load_targets(CLAIMS)
    assert claims.normal_stresses == (2.0, 4.0, 6.0, 8.0) and claims.velocity == 5.0
    names = [t.quantity for t in claims.targets]
    assert {"n_events", "recurrence", "thickness_drop", "stick_rate_ratio", "recurrence_slope"} <= set(names)
    rec = next(t for t in claims.targets if t.quantity == "recurrence" and t.group == "paper")
    assert (rec.lo, rec.hi) == (10.0, 20.0)
    record = [t for t in claims.targets if t.group == "psu-glass-beads-8mpa"]
    assert {t.velocity for t in record} == {5.81} and all(t.runs == (8.0,) for t in record)
    assert all("PSU biax glass-bead record at 8 MPa, catalogued values" in t.source for t in record)
    assert claims.runs["8.0@5.81"] == (8.0, 5.81) and len(claims.runs) == 5


RUNS = "[runs]\nnormal_stress=[2]\n"


@pytest.mark.parametrize(
    "text, match",
    [
        (RUNS + "[[target]]\nquantity='nope'\nmin=1\n", "unknown quantity"),
        (RUNS + "[[target]]\nquantity='recurrence'\nruns=[5]\nmin=1\n", "not in \\[runs\\]"),
        (RUNS + "[[target]]\nquantity='recurrence'\n", "give min and/or max"),
        (RUNS, "no \\[\\[target\\]\\]"),
        ("[runs\n", "not valid TOML"),
        ("[[target]]\nquantity='recurrence'\nmin=1\n", "\\[runs\\] needs normal_stress"),
        ("target = 5\n" + RUNS, "array of tables"),
        ("target = [1, 2]\n" + RUNS, "must be a table"),
        ("[runs]\nnormal_stress=[2]\nduration=1e308\n[[target]]\nquantity='recurrence'\nmin=1\n", "too long"),
        ("[runs]\nnormal_stress=[2]\nduration='x'\n[[target]]\nquantity='recurrence'\nmin=1\n", "finite number"),
        (RUNS + "[[target]]\nquantity='recurrence'\nmin='a'\n", "min must be a finite number"),
        (RUNS + "[[target]]\nquantity='recurrence'\nruns=2\nmin=1\n", "non-empty list"),
        (RUNS + "[[target]]\nquantity='recurrence'\nvelocity=-1\nruns=[2]\nmin=1\n", "must be > 0"),
    ],
)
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


def test_cross_run_quantities():
    assert C.cross_run("recurrence_slope", [(4.0, 12.0), (6.0, 11.0), (8.0, 10.0)]) == pytest.approx(-0.5)
    assert C.cross_run("chi_drop_spread", [(4.0, 0.9), (6.0, 1.0), (8.0, 1.1)]) == pytest.approx(0.2)
    assert math.isnan(C.cross_run("chi_drop_spread", [(4.0, 0.9), (6.0, math.nan)]))


def test_table1_meets_only_the_steady_sliding_claims():
    """docs/model.md §9: Table 1 slides stably at 2-8 MPa."""
    out = C.evaluate(load_params("table1"), C.load_targets(CLAIMS))
    assert out.misfits["steady sliding at 2 MPa and below"] == 0
    assert out.misfits["stick-slip at 4-8 MPa"] > 0 and not out.passed
    assert all(q.n_events == 0 for q in out.per_run.values()) and out.met["paper"] == 1


def test_screening_agrees_with_integration():
    """Runs screened out by the linear-stability prediction have no late events when
    integrated anyway; a stick-slip run is not screened."""
    claims = C.load_targets(CLAIMS)
    for preset, p in (("table1", 8.0), ("paper-calibrated", 2.0)):
        params = load_params(preset)
        screened = C.run_quantities(params, p, claims, screen=True)
        assert screened.screened and screened.n_events == 0
        assert C.run_quantities(params, p, claims).n_events == 0
    stick = C.run_quantities(load_params("table1-r0x10"), 8.0, claims, screen=True)
    assert not stick.screened and stick.n_events >= 3


def test_loosened_solver_gives_the_same_claim_quantities():
    """C.SOLVER's rtol 1e-6 against the default 1e-8 on a stick-slip run (docs/reproduction.md)."""
    claims = C.load_targets(CLAIMS)
    params = load_params("table1-r0x10")
    loose = C.run_quantities(params, 6.0, claims)
    tight = C.run_quantities(params, 6.0, claims, solver={"rtol": 1e-8})
    for k in ("n_events", "recurrence", "thickness_drop", "stress_drop", "mu_peak", "loading_rate"):
        assert loose.value(k) == pytest.approx(tight.value(k), rel=1e-3), k


def test_distance_from_table1():
    assert S.distance(load_params("table1")) == (0, 0.0)
    n, d = S.distance(load_params("table1", {"r0": 1.55e-3, "p1": 20.0}))
    assert n == 2 and d == pytest.approx(math.sqrt(1 + 4))


def test_pareto_front_keeps_only_non_dominated_sets():
    def rec(n_met, n_changed, dist):
        return Evaluation(score=1.0, n_met=n_met, n_changed=n_changed, distance=dist)

    recs = [
        rec(7, 3, 2.0),
        rec(7, 3, 1.0),
        rec(7, 5, 0.5),
        rec(6, 1, 0.3),
        rec(6, 2, 0.4),
        rec(5, 1, 0.1),
        rec(8, 10, 3.0),
        Evaluation(score=math.inf, n_met=-1),
    ]
    front = [(r.n_met, r.n_changed, r.distance) for r in S.pareto(recs)]
    # brute force: r is kept unless another record is at least as good in all three and better in one
    cands = [(r.n_met, r.n_changed, r.distance) for r in recs[:-1]]
    truth = sorted(
        {c for c in cands if not any(o != c and o[0] >= c[0] and o[1] <= c[1] and o[2] <= c[2] for o in cands)},
        key=lambda c: (-c[0], c[1], c[2]),
    )
    assert front == truth


def _tiny(tmp_path, text=None):
    claims_file = tmp_path / "claims.toml"
    claims_file.write_text(text or CLAIMS.read_text())
    return claims_file


def _cli(*argv):
    from stzlab.cli import main

    return main(["calibrate", *map(str, argv)])


def test_search_logs_every_evaluation_and_resumes(tmp_path):
    claims = C.load_targets(CLAIMS)
    log = tmp_path / "log.jsonl"
    plan = [("r0", 1, ("r0",))]
    box = {"r0": (1e-3, 5e-3, True)}
    best = S.Search(claims, log, plan=plan, box=box, jobs=1).run(n_global=3, n_local=2, n_starts=1)
    recs = [r for r in L.read_log(log) if r.kind == "eval"]
    assert len([r for r in recs if r.phase == "global"]) == 4 and len(recs) >= 5  # 3 -> a power of two
    assert best.n_met == max(r.n_met for r in recs)
    n = len(recs)
    with open(log, "a") as fh:  # a truncated last line (killed run) is ignored
        fh.write('{"kind": "eval", "sta')
    S.Search(claims, log, plan=plan, box=box, jobs=1).run(n_global=3, n_local=2, n_starts=1)
    recs = [r for r in L.read_log(log) if r.kind == "eval"]
    assert len(recs) == n  # nothing re-evaluated: global and Nelder-Mead steps come from the log
    assert any(isinstance(r, Rate) and r.per_s > 0 for r in L.read_log(log))


def test_resume_refuses_a_log_of_another_search(tmp_path, capsys):
    claims_file = _tiny(tmp_path)
    log = tmp_path / "log.jsonl"
    base = [
        "--vary",
        "r0",
        "--range",
        "r0=1e-3:5e-3:log",
        "--n-global",
        "1",
        "--n-local",
        "0",
        "--jobs",
        "1",
        "--log",
        log,
    ]
    assert _cli(claims_file, *base) == 0
    digest = log.read_bytes()
    other_targets = _tiny(tmp_path / "..", CLAIMS.read_text().replace("min = 10.0", "min = 11.0"))
    cases = [
        ([other_targets, *base], "other targets file"),
        ([claims_file, *base[:3], "r0=1e-3:6e-3:log", *base[4:]], "other varied names or ranges"),
        ([claims_file, *base, "--param", "eps1=0.2"], "other base parameters"),
        ([claims_file, *base, "--rtol", "1e-7"], "other solver settings"),
        ([claims_file, *base, "--seed", "3"], "other seed"),
    ]
    for argv, what in cases:
        capsys.readouterr()
        assert _cli(*argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and what in err[0] and "Traceback" not in err[0], err
        assert log.read_bytes() == digest
    record = tmp_path / "rec.jsonl"  # right suffix, not a calibration log (the policy refuses a .csv)
    record.write_text("time,shear_stress\n0,1\n")
    assert _cli(claims_file, *base[:-1], record) == 2
    assert "not a calibration log" in capsys.readouterr().err and record.read_text() == "time,shear_stress\n0,1\n"


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--n-local", "-1"], "--n-local -1 must be >= 0"),
        (["--jobs", "0"], "--jobs 0 must be >= 1"),
        (["--n-global", "0"], "--n-global 0 must be >= 1"),
        (["--out", "CLAIMS"], "choose another name"),
        (["--out", "LOG"], "choose another name"),
    ],
)
def test_cli_refuses_bad_counts_and_paths(tmp_path, capsys, extra, match):
    claims_file = _tiny(tmp_path)
    log = tmp_path / "log.jsonl"
    extra = [{"CLAIMS": claims_file, "LOG": log}.get(e, e) for e in extra]
    assert _cli(claims_file, "--vary", "r0", "--log", log, *extra) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]
    assert not log.exists() and claims_file.read_text() == CLAIMS.read_text()


def test_scheduler_runs_the_global_stage_on_a_dask_cluster(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    claims_file = _tiny(tmp_path)
    argv = ["--vary", "r0", "--range", "r0=1e-3:5e-3:log", "--n-global", "2", "--n-local", "0"]
    assert _cli(claims_file, *argv, "--jobs", "1", "--log", tmp_path / "local.jsonl") == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        assert _cli(claims_file, *argv, "--scheduler", cl.scheduler_address, "--log", tmp_path / "dask.jsonl") == 0
    local, remote = ([r for r in L.read_log(tmp_path / f) if r.kind == "eval"] for f in ("local.jsonl", "dask.jsonl"))
    assert sorted((r.index, r.score) for r in local) == sorted((r.index, r.score) for r in remote)
    assert any(isinstance(r, Rate) and r.workers == "dask" for r in L.read_log(tmp_path / "dask.jsonl"))


def _verdict():
    path = ROOT / "reports" / "calibration" / "verdict.json"
    if not path.exists() or "paper-calibrated" not in presets():
        pytest.skip("no calibration verdict yet (run benchmarks/calibration_verdict.py)")
    return json.loads(path.read_text())


def _run_cli(tmp_path, p_mpa):
    sim = tmp_path / f"sim{p_mpa:g}.csv"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "stzlab",
            "simulate",
            "--params",
            "paper-calibrated",
            "--normal-stress",
            str(p_mpa),
            "--duration",
            "200",
            "--dt",
            "0.01",
            "--out",
            str(sim),
        ],
        check=True,
        capture_output=True,
    )
    proc = subprocess.run(
        [sys.executable, "-m", "stzlab", "events", str(sim), "--json"], check=True, capture_output=True, text=True
    )
    return pd.read_csv(sim), json.loads(proc.stdout)


def test_calibrated_preset_meets_the_claims_the_verdict_says_it_meets(tmp_path):
    """Independent re-check through the CLI: stzlab simulate, then stzlab events (the lab detector)."""
    verdict = _verdict()
    met = {name: m == 0 for name, m in verdict["presets"]["paper-calibrated"]["misfits"].items()}
    runs = {p: _run_cli(tmp_path, p) for p in (2.0, 4.0, 6.0, 8.0)}

    def late(doc):  # events after the first (stzlab.events.late)
        return doc["events"][1:]

    checks = {
        "stick-slip at 4-8 MPa": lambda: all(len(late(runs[p][1])) >= 3 for p in (4.0, 6.0, 8.0)),
        "steady sliding at 2 MPa and below": lambda: len(late(runs[2.0][1])) == 0,
        "recurrence 10-20 s at 8 MPa": lambda: 10 <= np.mean([e["recurrence"] for e in late(runs[8.0][1])[1:]]) <= 20,
        "recurrence 10-20 s at 4 and 6 MPa": lambda: all(
            10 <= np.mean([e["recurrence"] for e in late(runs[p][1])[1:]]) <= 20 for p in (4.0, 6.0)
        ),
        "thickness drop about 12 µm": lambda: all(
            9 <= np.mean([e["thickness_drop"] for e in late(runs[p][1])]) <= 15 for p in (4.0, 6.0, 8.0)
        ),
        "compactivity rises during stick": lambda: all(
            all(e["dilation_before"] > 0 for e in late(runs[p][1])[1:]) for p in (4.0, 6.0, 8.0)
        ),
        "compactivity drops at slip": lambda: all(
            all(e["thickness_drop"] > 0 for e in late(runs[p][1])) for p in (4.0, 6.0, 8.0)
        ),
        "recurrence decreases with normal stress": lambda: (
            np.polyfit(
                [4.0, 6.0, 8.0], [np.mean([e["recurrence"] for e in late(runs[p][1])[1:]]) for p in (4.0, 6.0, 8.0)], 1
            )[0]
            <= 0
        ),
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
    checked = [name for name, is_met in met.items() if is_met and name in checks]
    for name in checked:
        assert checks[name](), name
    assert "stick-slip at 4-8 MPa" in checked  # the preset stick-slips (docs/reproduction.md)


def test_start_sets_are_evaluated_pruned_and_part_of_the_log_identity(tmp_path, capsys):
    """--start evaluates a given set and prunes it toward Table 1 without losing a claim it
    meets; the start sets belong to the log's header (another --start refuses the resume)."""
    claims_file = _tiny(tmp_path)
    log = tmp_path / "log.jsonl"
    argv = [claims_file, "--vary", "r0,p1", "--n-global", "1", "--n-local", "0", "--jobs", "1", "--log", log]
    start = tmp_path / "start.json"
    start.write_text(json.dumps(load_params("table1-r0x10", {"p1": 2.5e3}).to_dict()))
    assert _cli(*argv, "--start", start) == 0
    recs = [r for r in L.read_log(log) if r.kind == "eval"]
    first = next(r for r in recs if r.stage == "start")
    assert first.x == {"r0": pytest.approx(1.55e-3), "p1": pytest.approx(2.5e3)}
    kept = {k for k, m in first.misfits.items() if m == 0}
    pruned = [r for r in recs if r.stage == "prune-start"]
    # resetting p1 keeps what r0 x 10 meets; resetting r0 (Table 1) loses stick-slip
    assert any(r.x["p1"] == 2e3 and kept <= {k for k, m in r.misfits.items() if m == 0} for r in pruned)
    capsys.readouterr()
    assert _cli(*argv, "--start", "table1") == 2
    assert "other --start sets" in capsys.readouterr().err


def test_committed_logs_read_as_typed_records_and_write_back_every_key():
    """The committed calibration logs (version 2, before records had ids, fewer keys) read as
    typed records, and each record's JSON carries every key of its line with the same value:
    the on-disk format is unchanged."""
    import gzip

    from stzlab.explore.records import Evaluation, Header, RunQuantities, from_json

    path = pathlib.Path(__file__).resolve().parents[2] / "reports" / "calibration" / "start_log.jsonl.gz"
    lines = [json.loads(line) for line in gzip.decompress(path.read_bytes()).decode().splitlines()]
    recs = [from_json(d) for d in lines]
    assert isinstance(recs[0], Header) and recs[0].version == 2 and recs[0].id is None
    evals = [r for r in recs if isinstance(r, Evaluation)]
    assert evals and all(isinstance(q, RunQuantities) for r in evals for q in r.per_run.values())
    for line, rec in zip(lines, recs):
        back = rec.to_json()
        assert {k: json.dumps(line[k], sort_keys=True) for k in line} == {
            k: json.dumps(back[k], sort_keys=True) for k in line
        }
    assert from_json({"kind": "eval", "x": {}}).n_changed == 99 and from_json({"objective": 1.0}) is None


@pytest.mark.parametrize("ratio, screened", [(1.05, False), (2.0, True), (math.nan, False)])
def test_a_run_is_screened_out_only_when_predicted_clearly_stable(monkeypatch, ratio, screened):
    """docs/calibration.md: a run is screened out (not integrated, 0 events) when the
    linear-stability prediction gives k/k_c > 1.1 (model.mapping.SCREEN_MARGIN). k/k_c = 1.05,
    stable but at the boundary where a prediction from the RSF mapping is not sure, is
    integrated; 2.0 is screened; no prediction never is. A margin of 11 or 0.11 turns one around."""
    from stzlab.model import mapping

    monkeypatch.setattr(mapping, "linear_stability", lambda params, p, v: (ratio, "stable"))
    assert C._screened(load_params("table1"), 8.0, 5.0) is screened
