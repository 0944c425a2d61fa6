"""Plot titles are plain text (``stzlab.plot.plain_title``): a record's file name with
mathtext's special characters is drawn as written, in every figure of stzlab.plot and in
``stzlab events --plot``, and never stops the drawing."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest

from stzlab import plot
from stzlab.cli import main
from stzlab.testing import synthetic

#: file names a lab writes, each an error or a different text when parsed as mathtext
ODD = [
    "run$1$.csv",
    "p$655^x.csv",
    "a_$\\frac{1}{$b.csv",
    "cost $5 and $\\alpha.csv",
    "x$_{$$}.csv",
    "back\\slash$^$.csv",
]


@pytest.mark.parametrize("name", ODD)
def test_titles_are_drawn_as_written(name):
    import matplotlib.pyplot as plt

    fig, axes = plot.subplots(1, 1)
    ax = axes[0, 0]
    text = plot.plain_title(ax, f"{name}: 3 slip event(s)")
    sup = plot.plain_title(fig, name)
    fig.canvas.draw()  # mathtext would parse (and fail) here
    assert text.get_text() == f"{name}: 3 slip event(s)" and sup.get_text() == name
    assert ax.get_title() == f"{name}: 3 slip event(s)"
    plt.close(fig)


def _catalogue():
    return pd.DataFrame(
        {
            "t_onset": [1.0, 2.0, 3.0],
            "t_end": [1.1, 2.1, 3.1],
            "recurrence": [np.nan, 1.0, 1.0],
            "stress_drop": [0.1, 0.12, 0.11],
            "duration": [0.1, 0.1, 0.1],
            "shear_stress_peak": [1.0, 1.0, 1.0],
            "shear_stress_trough": [0.9, 0.88, 0.89],
        }
    )


@pytest.mark.parametrize("name", ODD[:3])
def test_every_record_figure_takes_an_odd_name(name):
    import matplotlib.pyplot as plt

    table = pd.DataFrame({"time": np.linspace(0, 4, 50), "shear_stress": np.linspace(0.9, 1.0, 50)})
    for fig in (plot.events_figure(table, _catalogue(), title=name), plot.catalogue_figure(_catalogue(), title=name)):
        fig.canvas.draw()
        titles = [ax.get_title() for ax in fig.axes] + [fig._suptitle.get_text() if fig._suptitle else ""]
        assert name in titles
        plt.close(fig)
    ax = plot.regime_map(
        pd.DataFrame({"v": [1.0, 2.0], "p": [5.0, 8.0], "regime": ["steady", "periodic"], "recurrence": [np.nan, 3.0]}),
        "v",
        "p",
        title=name,
    )
    ax.figure.canvas.draw()
    assert ax.get_title() == name
    plt.close(ax.figure)


@pytest.mark.parametrize("name", ["rec$1$.csv", "a$^b$_c.csv"])
def test_events_plot_of_a_record_with_dollars_in_its_name(tmp_path, name, capsys):
    path = tmp_path / name
    synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=20.0)).table.to_csv(path, index=False)
    png = tmp_path / "events.png"
    assert main(["events", str(path), "--plot", str(png)]) == 0, capsys.readouterr().err
    assert png.stat().st_size > 1000 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_report_of_a_record_with_mathtext_in_its_name(tmp_path):
    import json
    import subprocess
    import sys

    path = tmp_path / "p$655^x_$\\frac{1}{$.csv"
    synthetic.generate(synthetic.Shape(duration=60.0, rate_hz=20.0)).table.to_csv(path, index=False)
    proc = subprocess.run(
        [sys.executable, "-m", "stzlab", "report", str(path), "--no-fit", "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "r" / f"{path.stem}.json").read_text())
    assert doc["record"]["file"] == str(path) and doc["summary"]["n_events"] > 0
