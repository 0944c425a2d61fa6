"""plot.stz_checks and fitting.overlay.cycle_overlay: the picture of --plot-checks draws the
record's and the model's stacked cycles on one grid (the model of the record's own set
lies on the record's mean) and one friction bar per run."""

import numpy as np

from stzlab.fitting.overlay import cycle_overlay
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params


def test_cycle_overlay_of_the_records_own_set_and_the_checks_figure(tmp_path):
    from stzlab import plot
    from stzlab.plot.stz_checks import stz_checks_figure

    params = load_params("glass-beads-8mpa")
    tb = simulate(params, constant_rate(velocity=5.81, normal_stress=8.0, duration=150.0), dt=0.1).table()
    cyc = cycle_overlay(tb, params)
    assert cyc.model is not None and np.array_equal(cyc.model.tau, cyc.record.tau)
    # the stick lies on the record's (the slip itself may move by a sample between the two runs)
    stick = (cyc.record.tau > 0.5) & (cyc.record.tau < cyc.record.tau[-1] - 0.5)
    assert np.max(np.abs(cyc.model.mean - cyc.record.mean)[stick]) < 0.01
    runs = [{"label": "v +15%", "regime": "steady sliding", "mu_min": 0.43, "mu_max": 0.43, "recurrence": None}]
    plot.use_agg()
    fig = stz_checks_figure(cyc.record, cyc.stderr, cyc.model, runs, cyc.fitted, title="t")
    a, b = fig.axes
    assert len(a.lines) >= 2 and len(b.get_xticklabels()) == 2
    plot.save_and_close(fig, tmp_path / "c.png")
    assert (tmp_path / "c.png").stat().st_size > 1000
