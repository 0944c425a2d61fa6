"""Base rates of predictions (stzlab.paper.base_rates) and what they do to a claim's count."""

import json

import pytest

from stzlab.paper import base_rates as BR
from stzlab.paper import claims as K

STEADY, REC8 = "steady sliding at 2 MPa and below", "recurrence 10-20 s at 8 MPa"


def _run(n_events, recurrence=float("nan")):
    return {
        "n_events": n_events,
        "recurrence": recurrence,
        "stress_drop": 0.5,
        "mu_drop": 0.05,
        "mu_peak": 0.5,
        "mu_trough": 0.45,
        "loading_rate": 0.1,
        "thickness_drop": 12.0,
        "chi_rise_fraction": 1.0,
        "chi_drop": 0.012,
        "stick_rate_ratio": 0.5,
    }


def _write_log(path, rows, phase="global", record=False):
    """One log line per (n2, rec8): n2 events at 2 MPa, recurrence rec8 at 8 MPa; ``phase`` the
    line's search phase (None: a Nelder-Mead line, no phase); ``record`` adds the 5.81 µm/s run."""
    with open(path, "a", encoding="utf-8") as fh:
        for i, (n2, rec8) in enumerate(rows):
            runs = {"2.0": _run(n2), "4.0": _run(10, 15.0), "6.0": _run(10, 12.0), "8.0": _run(10, rec8)}
            if record:
                runs["8.0@5.81"] = _run(10, 9.66)
            doc = {"kind": "eval", "x": {"r0": 1e-3 * (1 + i), "tag": f"{path}{phase}{record}"}, "per_run": runs}
            if phase is not None:
                doc["phase"] = phase
            fh.write(json.dumps(doc) + "\n")


def test_base_rate_is_the_share_of_target_meeting_sets_that_pass(tmp_path):
    """Synthetic truth: 12 sets slide steadily at 2 MPa, 3 of them recur in 10-20 s at 8 MPa;
    5 sets stick-slip at 2 MPa (all in band at 8 MPa) and are not target-meeting."""
    log = tmp_path / "a_log.jsonl"
    _write_log(log, [(0, 15.0)] * 3 + [(0, 30.0)] * 9 + [(5, 15.0)] * 5)
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 12
    assert rates[REC8] == pytest.approx(3 / 12)
    assert rates[STEADY] == 1.0


@pytest.mark.parametrize("phase", ["local0", "local1", "start", "prune", None])
def test_the_pool_excludes_local_search_lines(tmp_path, phase):
    """20 independent (global) sets, 5 of them in band at 8 MPa; 30 local-search sets, all in
    band. The base rate is 5/20 over the global sets alone, not 35/50."""
    log = tmp_path / "c_log.jsonl"
    _write_log(log, [(0, 15.0)] * 5 + [(0, 30.0)] * 15)
    _write_log(log, [(0, 15.0)] * 30, phase=phase)
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 20 and rates[REC8] == pytest.approx(5 / 20)


def test_the_first_logs_global_stage_is_independent():
    assert BR.independent({"stage": "global"}) and BR.independent({"phase": "global"})
    assert not BR.independent({"stage": "local"}) and not BR.independent({"objective": 1.0})


def test_one_pool_a_quantity_some_pool_set_lacks_has_no_base_rate(tmp_path):
    """15 pool sets with the record's 5.81 µm/s run, 15 without: its target has no base rate
    (not a rate over the 15 that have it); the 8 MPa target is rated over all 30."""
    log = tmp_path / "d_log.jsonl"
    _write_log(log, [(0, 15.0)] * 15, record=True)
    _write_log(log, [(0, 30.0)] * 15, phase="global")
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 30 and rates[REC8] == pytest.approx(0.5)
    assert "record: recurrence 9.66 s" not in rates


def test_a_rate_of_zero_is_kept(tmp_path):
    """No target-meeting set passes: the base rate is 0 (a falsification that could have
    passed), not left out."""
    log = tmp_path / "e_log.jsonl"
    _write_log(log, [(0, 30.0)] * 12)
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 12 and rates[REC8] == 0.0


def test_prediction_log_quantities_join_the_pool_by_parameter_set(tmp_path):
    """The prediction log holds a peak rate for 12 pool sets (3 >= 10x) and for 20 local-search
    sets (all >= 10x): the rate is 3/12, from the pool's sets alone."""
    import gzip

    log = tmp_path / "f_log.jsonl"
    _write_log(log, [(0, 15.0)] * 12)
    _write_log(log, [(0, 15.0)] * 20, phase="local0")
    lines = [json.loads(x) for x in log.read_text(encoding="utf-8").splitlines()]
    with gzip.open(tmp_path / BR.PREDICTION_LOG, "wt", encoding="utf-8") as fh:
        for k, d in enumerate(lines):
            peak = 20.0 if (k < 3 or k >= 12) else 5.0
            fh.write(json.dumps({"base": {}, "x": d["x"], "quantities": {"peak_rate_ratio": peak}}) + "\n")
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 12 and rates["peak plastic rate >= 10x imposed"] == pytest.approx(3 / 12)


def test_too_few_target_meeting_sets_give_no_base_rate(tmp_path):
    log = tmp_path / "b_log.jsonl"
    _write_log(log, [(0, 15.0)] * (BR.MIN_SETS - 1))
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == BR.MIN_SETS - 1 and REC8 not in rates


@pytest.mark.parametrize("rate, counted", [(0.89, True), (0.9, False), (1.0, False), (None, False)])
def test_a_prediction_implied_by_the_targets_is_shown_not_counted(monkeypatch, rate, counted):
    monkeypatch.setattr(BR, "base_rates", lambda preset: ({K.TARGETS["slope"]: rate} if rate is not None else {}, 50))
    row = K.with_role(K.Claim("8", "paper-calibrated", "c", "s", "m", K.PASS), "paper-calibrated", K.TARGETS["slope"])
    assert row.role == K.PREDICTION and row.base_rate == rate and row.counts is counted
    assert ("implied by the targets" in K.rate_note(row)) is (rate is not None and rate >= 0.9)


def test_a_reference_calibrated_on_nothing_has_no_base_rate_and_counts():
    row = K.with_role(K.Claim("4", "table1", "c", "s", "m", K.FAIL), "table1", K.TARGETS["slope"])
    assert row.role == K.PREDICTION and row.base_rate is None and row.counts


@pytest.mark.slow
def test_paper_calibrated_pool_is_independent_samples_only():
    """The real logs: every pool set comes from a global (Sobol) line, none from the Nelder-Mead
    searches that made paper-calibrated; the pool is far smaller than the 603 target-meeting
    sets of all logs (issue 29: 411 of them are Nelder-Mead refinements)."""
    met = BR.preset_met("paper-calibrated")
    sets = BR.pool(met)
    assert all(s.independent for s in sets)
    nm = tuple(str(f) for f in BR.log_files() if "paper_calibrated_search" in str(f))
    assert nm and not any(s.independent for s in BR.logged_sets(nm, BR._targets_path()))
    assert len(sets) < len(BR.meeting_sets(met)) / 10


@pytest.mark.parametrize("rate, pool, shown", [(0.0, 40, "no target-meeting set passes"), (0.25, 40, "of 40 sets")])
def test_the_index_shows_the_pool_and_labels_a_rate_of_zero(rate, pool, shown):
    """A rate of 0 stays counted (a falsification that could have passed) and is labelled."""
    from stzlab.paper.index import claims_html

    row = dict(K.Claim("4", "p", "c", "s", "m", K.FAIL, base_rate=rate, base_pool=pool).__dict__)
    html = claims_html({"figure": "", "verdict": "fail", "claims": [row]})
    assert shown in html and ("no target-meeting set passes" in html) is (rate == 0)
    assert ">fail</td>" in html  # counted: no "(not counted)" beside the verdict
    assert shown in K.rate_note(K.Claim("4", "p", "c", "s", "m", K.FAIL, base_rate=rate, base_pool=pool))


def test_an_unknown_base_rate_shows_the_pool_and_does_not_count(monkeypatch):
    """A pool too small for a rate: the row says so with the pool size and is not counted."""
    from stzlab.paper.index import claims_html

    monkeypatch.setattr(BR, "base_rates", lambda preset: ({}, 1))
    row = K.with_role(K.Claim("8", "paper-calibrated", "c", "s", "m", K.PASS), "paper-calibrated", K.TARGETS["slope"])
    assert row.base_rate is None and row.base_pool == 1 and not row.counts
    assert "base rate unknown (1 set(s) in the pool)" == K.rate_note(row)
    for pool in (1, 1.0):  # a claims DataFrame turns the column into floats
        html = claims_html({"figure": "", "verdict": "x", "claims": [{**row.__dict__, "base_pool": pool}]})
        assert "unknown (1 set(s) in the pool)" in html
    html = claims_html({"figure": "", "verdict": "x", "claims": [{**row.__dict__, "base_pool": float("nan")}]})
    assert "unknown" not in html and "nan" not in html


def test_the_neighbourhood_log_is_read_as_independent_samples():
    """The Sobol sample of the box round paper-calibrated (docs/reproduction.md, "Base rates":
    512 points, r0 and p1 a factor 2 either side) is one of the logs the pool reads, and each
    of its 512 Sobol points counts as an independent sample; only the calibration's pruning
    steps toward Table 1 do not. A log written with another phase gives a pool without it."""
    log = BR.repository_path("reports", "calibration", "neighbourhood_log.jsonl.gz")
    assert log in BR.log_files()
    header = next(d for d in BR._lines(log) if d.get("kind") == "header")
    assert set(header["plan"][0]["box"]) == {"r0", "p1"}
    sobol = [d for d in BR._lines(log) if d.get("kind") == "eval" and d.get("phase") != "prune"]
    assert len(sobol) == 512 and all(BR.independent(d) for d in sobol)
    sets = BR.logged_sets((str(log),), BR._targets_path())
    assert sum(s.independent for s in sets) == 512


def test_the_velocity_exponent_gives_fig8s_one_over_v_a_base_rate(tmp_path):
    """12 pool sets with a logged velocity exponent: 3 at -1 (1/v), 2 at -0.7 and -1.3 (just
    outside ±25 % of -1), 7 at -0.3. The 1/v base rate is 3/12."""
    import gzip

    log = tmp_path / "g_log.jsonl"
    _write_log(log, [(0, 15.0)] * 12)
    lines = [json.loads(x) for x in log.read_text(encoding="utf-8").splitlines()]
    ks = [-1.0, -1.0, -1.0, -0.7, -1.3] + [-0.3] * 7
    with gzip.open(tmp_path / BR.PREDICTION_LOG, "wt", encoding="utf-8") as fh:
        for d, k in zip(lines, ks):
            fh.write(json.dumps({"base": {}, "x": d["x"], "quantities": {"velocity_exponent": k}}) + "\n")
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 12 and rates["recurrence ~ 1/v"] == pytest.approx(3 / 12)


def test_fig4_shape_quantities_give_their_predictions_base_rates(tmp_path):
    """12 pool sets with logged Fig 4 shape quantities: softening 1.5 in 4 sets (1.0 in the
    rest), trough spread 0.02 in 5 (0.05), drop spread 0.1 in 6 (0.5). Base rates 4/12, 5/12
    and 6/12 against softening >= 1.2, trough spread <= 0.03, drop spread <= 0.2; any of the
    three tolerances ×10 or ÷10 moves its rate to 0 or 1."""
    import gzip

    log = tmp_path / "h_log.jsonl"
    _write_log(log, [(0, 15.0)] * 12)
    lines = [json.loads(x) for x in log.read_text(encoding="utf-8").splitlines()]
    with gzip.open(tmp_path / BR.PREDICTION_LOG, "wt", encoding="utf-8") as fh:
        for k, d in enumerate(lines):
            q = {
                "softening": 1.5 if k < 4 else 1.0,
                "trough_spread": 0.02 if k < 5 else 0.05,
                "drop_spread": 0.1 if k < 6 else 0.5,
            }
            fh.write(json.dumps({"base": {}, "x": d["x"], "quantities": q}) + "\n")
    rates, n = BR.rates_for(frozenset({STEADY}), files=[log], root=tmp_path)
    assert n == 12
    assert rates["pre-failure softening at 4-8 MPa"] == pytest.approx(4 / 12)
    assert rates["trough s/p the same at 4-8 MPa"] == pytest.approx(5 / 12)
    assert rates["s/p drop the same at 4-8 MPa"] == pytest.approx(6 / 12)


def _box_log(path, rows, phase="global"):
    """A box log (benchmarks/table1_rho_box.py's format): one line per (A/p, verdict of claim c)."""
    import gzip

    with gzip.open(path, "at", encoding="utf-8") as fh:
        for k, (a, v) in enumerate(rows):
            line = {"kind": "eval", "phase": phase, "x": {"rho": 1e-9 * (1 + k)}}
            line["a_over_p"] = a  # a failed run has its A/p too (eq (11) needs no run)
            line.update({"failed": "ParameterError: G <= 0"} if v is None else {"claims": {"fig2: c": v}})
            fh.write(json.dumps(line) + "\n")


def test_a_box_rate_is_the_share_of_the_direct_effect_band_that_passes(tmp_path, monkeypatch):
    """Synthetic truth: 12 sets inside the A/p band, 4 of them fail claim c; 20 sets outside the band
    (below and above) all fail it; 5 failed runs and 30 local-search lines inside the band that pass
    are left out. The rate is 8/12 of a pool of 12, not 38/62 or 8/32."""
    lo, hi = BR.DIRECT_EFFECT_BAND
    name = "box_log.jsonl.gz"
    monkeypatch.setitem(BR.BOX_LOGS, "some-preset", name)
    _box_log(tmp_path / name, [(lo, "pass")] * 4 + [(hi, "pass")] * 4 + [(0.5 * (lo + hi), "fail")] * 4)
    _box_log(tmp_path / name, [(0.9 * lo, "fail")] * 10 + [(1.1 * hi, "fail")] * 10 + [(lo, None)] * 5)
    _box_log(tmp_path / name, [(lo, "pass")] * 30, phase="local0")
    rates, n = BR.box_rates("some-preset", root=tmp_path)
    assert n == 12 and rates["fig2: c"] == pytest.approx(8 / 12)
    assert BR.box_off_rates("some-preset", root=tmp_path) == {"fig2: c": 0.0}  # the 20 outside the band


def test_a_box_rate_needs_min_sets_and_a_log(tmp_path, monkeypatch):
    name = "box_log.jsonl.gz"
    monkeypatch.setitem(BR.BOX_LOGS, "small", name)
    _box_log(tmp_path / name, [(BR.DIRECT_EFFECT_BAND[0], "pass")] * (BR.MIN_SETS - 1))
    assert BR.box_rates("small", root=tmp_path) == ({}, BR.MIN_SETS - 1)
    assert BR.box_rates("table1", root=tmp_path) == ({}, 0)  # no box log of its own


@pytest.mark.parametrize("n, rate", [(12, 0.25), (8, None)])
def test_a_base_rate_needs_ten_target_meeting_sets(n, rate):
    """MIN_SETS (10): a share of a pool of 12 sets (3 pass) is a base rate, 0.25; a pool of 8
    has none (too few to say how often a prediction passes by chance). A minimum of 100 or 1
    turns one around."""
    from stzlab.paper import base_rates

    passes = [True] * (n // 4) + [False] * (n - n // 4)
    assert base_rates._share(passes) == rate
