"""Sweeps: classification against known regimes, parallel == serial, Dask LocalCluster, CLI."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from stzlab.errors import ParameterError
from stzlab.events import make_catalogue
from stzlab.explore import sweep


def test_classification_matches_the_known_regimes():
    pts = sweep.grid({"normal_stress": [2.0, 8.0]}, preset="table1", duration=150.0)
    pts += sweep.grid({"normal_stress": [8.0]}, preset="table1-r0x10", duration=150.0)
    table = sweep.run(pts, jobs=1, progress=False)
    assert list(table.regime) == ["steady", "steady", "periodic"]
    ss = table.iloc[2]
    # periodic stick-slip at 8 MPa with r0 x10: recurrence 22.9 s (docs/model.md §9)
    assert ss.recurrence == pytest.approx(22.909, rel=1e-3) and ss.recurrence_cv < 1e-4
    # stress drop 1.005 MPa at 8 MPa (reports/table1_regimes.md, scipy Radau, an independent path)
    assert ss.stress_drop == pytest.approx(1.005, rel=0.02)


def test_linear_stability_prediction_matches_the_simulated_regimes():
    """k/k_c from the STZ->RSF mapping: stable where the run slides, unstable where it stick-slips."""
    from stzlab.model.presets import load_params

    for preset, p_mpa, expected in (
        ("table1", 8.0, "stable"),
        ("table1-r0x10", 1.0, "stable"),
        ("table1-r0x10", 4.0, "unstable"),
        ("table1-r0x10", 8.0, "unstable"),
    ):
        ratio, verdict = sweep.linear_stability(load_params(preset), p_mpa * 1e6, 5e-6)
        assert verdict == expected, (preset, p_mpa, ratio)
    table = sweep.run(
        sweep.grid({"normal_stress": [1.0, 4.0]}, preset="table1-r0x10", duration=150.0), jobs=1, progress=False
    )
    assert list(table.regime) == ["steady", "periodic"] and list(table.linear_prediction) == ["stable", "unstable"]


def _catalogue(onsets, drop=0.1):
    return make_catalogue(
        onsets, t_end=np.asarray(onsets) + 0.5, mu_peak=[0.3] * len(onsets), mu_drop=[drop] * len(onsets)
    )


def test_classify_rules():
    ev = _catalogue([10.0, 30.0, 50.0, 70.0, 90.0])
    assert sweep.classify(ev)["regime"] == "periodic"
    assert sweep.classify(_catalogue([10.0, 30.0, 45.0, 70.0, 99.0]))["regime"] == "irregular"
    assert sweep.classify(ev.iloc[:1])["regime"] == "steady"  # only the transient event
    assert sweep.classify(ev.iloc[[0, 4]])["regime"] == "few-events"
    # cv with ddof = 1: intervals 20, 20, 20, 21 -> sd 0.5, mean 20.25
    near = sweep.classify(_catalogue([10.0, 30.0, 50.0, 70.0, 91.0]))
    assert near["recurrence_cv"] == pytest.approx(0.5 / 20.25) and near["regime"] == "periodic"


def test_parallel_run_equals_serial_and_keeps_grid_order():
    pts = sweep.grid({"normal_stress": [4.0, 8.0], "r": [0.5, 1.0]}, preset="table1-r0x10", duration=60.0)
    serial = sweep.run(pts, jobs=1, progress=False)
    parallel = sweep.run(pts, jobs=2, progress=False)
    assert list(serial.normal_stress) == [4.0, 4.0, 8.0, 8.0] and list(serial.r) == [0.5, 1.0, 0.5, 1.0]
    cols = ["regime", "n_events", "mu_end"]
    pd.testing.assert_frame_equal(serial[cols], parallel[cols])


def test_dask_local_cluster_gives_the_same_table():
    distributed = pytest.importorskip("distributed")
    pts = sweep.grid({"normal_stress": [2.0, 8.0]}, preset="table1-r0x10", duration=60.0)
    local = sweep.run(pts, jobs=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = sweep.run(pts, scheduler=client, progress=False)
    assert list(remote.n_events) == list(local.n_events)
    assert np.allclose(remote.mu_end, local.mu_end, rtol=1e-12)


@pytest.mark.parametrize(
    "axes, match",
    [({"bogus": [1.0]}, "unknown sweep axis"), ({}, "at least one axis"), ({"r": [-1.0]}, "r=-1.0 must be >= 0")],
)
def test_bad_grids(axes, match):
    with pytest.raises(ParameterError, match=match):
        sweep.grid(axes)


def test_cli_sweep_writes_table_and_map(tmp_path):
    out, fig = tmp_path / "s.csv", tmp_path / "s.png"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "stzlab",
            "sweep",
            "--axis",
            "normal_stress=2,8",
            "--axis",
            "velocity=5",
            "--params",
            "table1",
            "--duration",
            "50",
            "--jobs",
            "1",
            "--out",
            str(out),
            "--map",
            str(fig),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert list(pd.read_csv(out).regime) == ["steady", "steady"] and fig.stat().st_size > 1000
    bad = subprocess.run(
        [sys.executable, "-m", "stzlab", "sweep", "--axis", "normal_stress=a,b", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "comma-separated numbers" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


def test_10_a_run_that_never_yielded_is_not_steady_sliding():
    """2 s at 5 µm/s: the plastic rate is still 0 (friction loading elastically); 200 s slides steadily."""
    short = sweep.run_point(sweep.SweepPoint("table1", (), 8.0, 5.0, 2.0))
    long = sweep.run_point(sweep.SweepPoint("table1", (), 8.0, 5.0, 200.0))
    assert short["regime"] == "not-yielded" and short["rate_ratio_end"] < 1e-3
    assert long["regime"] == "steady" and long["rate_ratio_end"] == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("rate_ratio_end, regime", [(0.002, "not-yielded"), (0.05, "steady")])
def test_a_run_without_events_has_not_yielded_below_a_hundredth_of_the_imposed_rate(rate_ratio_end, regime):
    """NOT_YIELDED_RATIO (0.01): a run without any event whose plastic rate ends at 0.002 of
    the imposed rate still loads elastically (not-yielded); at 0.05 it yields and slides
    (steady). A ratio of 0.1 or 0.001 turns one around."""
    assert sweep.classify(_catalogue([]), rate_ratio_end)["regime"] == regime
