"""One binning for every histogram (``stzlab.plot.records.histogram_edges``): values equal
to within SAME_VALUE_SPREAD (a model run's recurrences, equal to a few ulp) get one bin
instead of numpy's "Too many bins for data range", and a record from ``stzlab simulate``
goes through ``stzlab events --plot`` and ``stzlab report``."""

import json
import subprocess
import sys

import numpy as np
import pytest

from stzlab.cli import main
from stzlab.plot import records


def test_values_a_few_ulp_apart_get_one_bin_holding_them_all():
    v = 1.2345678 + np.array([0.0, 1, 2, 3]) * np.spacing(1.2345678)
    with pytest.raises(ValueError, match="Too many bins"):
        np.histogram(v, bins=records.HIST_BINS)  # the failure the rule exists for
    edges = records.histogram_edges(v)
    counts, _ = np.histogram(v, bins=edges)
    assert len(edges) == 2 and counts.sum() == v.size
    assert edges[1] - edges[0] == pytest.approx(0.01 * 1.2345678)


def test_the_same_value_spread_is_the_documented_rule():
    """Just above the spread: the full bin count; just below: one bin (a rule moved tenfold
    either way turns one of the two red)."""
    base = 7.0
    above = base * (1 + 3 * records.SAME_VALUE_SPREAD * np.array([0.0, 1.0]))
    below = base * (1 + 0.3 * records.SAME_VALUE_SPREAD * np.array([0.0, 1.0]))
    assert len(records.histogram_edges(above)) == records.HIST_BINS + 1
    assert len(records.histogram_edges(below)) == 2


@pytest.mark.parametrize("values", [[0.0, 0.0], [5.0], [-2.0, -2.0], [np.nan, 3.0, np.inf, 3.0]])
def test_degenerate_values_count_in_their_one_bin(values):
    edges = records.histogram_edges(values)
    finite = np.asarray(values)[np.isfinite(values)]
    assert np.histogram(finite, bins=edges)[0].sum() == finite.size and edges[1] > edges[0]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """A real ``stzlab simulate`` record: table1-r0x10 at 8 MPa, 5 µm/s, 80 s (3 events)."""
    path = tmp_path_factory.mktemp("sim") / "sim.csv"
    assert (
        main(
            [
                "simulate",
                "--params",
                "table1-r0x10",
                "--normal-stress",
                "8",
                "--velocity",
                "5",
                "--duration",
                "80",
                "--dt",
                "0.002",
                "--out",
                str(path),
            ]
        )
        == 0
    )
    return path


def test_events_plot_of_a_simulate_record(simulated, tmp_path, capsys):
    capsys.readouterr()
    png, cat = tmp_path / "sim.png", tmp_path / "cat.csv"
    assert main(["events", str(simulated), "--plot", str(png), "--out", str(cat)]) == 0, capsys.readouterr().err
    assert png.read_bytes()[:4] == b"\x89PNG"
    import pandas as pd

    rec = pd.read_csv(cat).recurrence.dropna().to_numpy()
    assert rec.size >= 1 and np.ptp(rec) <= records.SAME_VALUE_SPREAD * rec.max() * 10  # a strictly periodic run


@pytest.mark.slow
def test_report_of_a_simulate_record(simulated, tmp_path):
    """Three events: drawn, and the STZ fit (which needs MIN_LATE + 1) skipped with a note,
    not a failure in the kernel."""
    from stzlab.fitting.stz import MIN_LATE

    out = tmp_path / "rep"
    proc = subprocess.run(
        [sys.executable, "-m", "stzlab", "report", str(simulated), "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((out / "sim.json").read_text())
    assert doc["summary"]["n_events"] == 3  # the model's own events (stzlab simulate said 3)
    assert doc["fit"] is None and MIN_LATE + 1 > 3
    assert f"needs at least {MIN_LATE + 1}" in (out / "sim.html").read_text()
