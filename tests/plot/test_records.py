"""Pictures of one record (stzlab.plot.records) and ``--plot`` on events, fit rsf, fit stz:
what is drawn (lines, markers, residuals, bands, labels), checked under Agg, not only that a
file appears."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from stzlab import events, plot  # noqa: E402
from stzlab.cli import main  # noqa: E402
from stzlab.fitting import rsf  # noqa: E402
from stzlab.fitting.overlay import overlay  # noqa: E402
from stzlab.fitting.steps import window_from_table  # noqa: E402
from stzlab.integrate import simulate  # noqa: E402
from stzlab.loading import constant_rate  # noqa: E402
from stzlab.model.presets import load_params  # noqa: E402
from stzlab.testing import synthetic  # noqa: E402
from tests.fitting.test_rsf_fit import TRUE  # noqa: E402
from tests.fitting.test_rsf_fit import synthetic as rsf_record

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def beads():
    """300 s of glass-bead-like stick-slip at 10 Hz with known events (testing.synthetic), and its catalogue."""
    rec = synthetic.generate("glass_beads")
    return rec, events.detect(rec.table)


@pytest.fixture(scope="module")
def stz_record():
    """100 s of STZ stick-slip (paper-calibrated preset, 5 µm/s, 8 MPa, 50 Hz): the model is its own truth."""
    params = load_params("paper-calibrated")
    tb = simulate(params, constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0), dt=0.02).table()
    return params, tb


def _by_gid(ax, gid):
    return [a for a in ax.get_children() if a.get_gid() == gid]


def _axes(fig, label):
    (ax,) = [a for a in fig.axes if a.get_label() == label]
    return ax


def test_events_figure_marks_every_event_and_draws_the_record(beads):
    rec, cat = beads
    fig = plot.events_figure(rec.table, cat)
    ax = _axes(fig, "record")
    (line,) = _by_gid(ax, "record")
    np.testing.assert_array_equal(line.get_xdata(), rec.table.time)  # short record: every sample
    np.testing.assert_array_equal(line.get_ydata(), rec.table.shear_stress)
    counts = cat.event_class.value_counts()
    assert set(counts.index) == {"fast", "slow"}  # the record has one small, slow event
    for cls, n in counts.items():
        (peaks,) = _by_gid(ax, f"peaks-{cls}")
        (troughs,) = _by_gid(ax, f"troughs-{cls}")
        assert len(peaks.get_xdata()) == len(troughs.get_xdata()) == n
    peaks = np.concatenate([_by_gid(ax, f"peaks-{c}")[0].get_xdata() for c in counts.index])
    assert len(peaks) == len(cat) == len(rec.truth)  # one marker per event of the known truth
    # each peak marker sits at a true onset (within one 10 Hz sample)
    assert np.max(np.min(np.abs(np.sort(peaks)[:, None] - rec.truth.t_onset.to_numpy()[None, :]), axis=1)) <= 0.11
    assert ax.get_xlabel() == "time t [s]" and ax.get_ylabel() == "shear stress [MPa]"
    hist = _axes(fig, "recurrence")
    assert sum(p.get_height() for p in hist.patches) == np.isfinite(cat.recurrence).sum() == len(cat) - 1
    assert "[s]" in hist.get_xlabel()
    drop = _axes(fig, "drop")
    assert sum(p.get_height() for p in drop.patches) == len(cat) and "[MPa]" in drop.get_xlabel()


def test_envelope_keeps_every_extremum_of_a_long_record():
    t = np.linspace(0.0, 100.0, 1_000_001)
    y = np.sin(t) + np.where(np.arange(t.size) == 123_457, -5.0, 0.0)  # one deep single-sample drop
    te, ye = plot.records.envelope(t, y)
    assert len(te) <= plot.records.MAX_POINTS + 2 and np.all(np.diff(te) > 0)
    assert ye.min() == y.min() == -5.0 + np.sin(t[123_457]) and ye.max() == y.max()


def test_rsf_figure_draws_data_fit_and_their_difference():
    tables = [rsf_record("aging", n=301), rsf_record("aging", n=301, seed=1, t_shift=500.0)]
    wins = [window_from_table(tb, rows=(0, len(tb)), source=f"w{i}") for i, tb in enumerate(tables)]
    res = rsf.fit_rsf(wins, stiffness=TRUE["k"])
    fig = plot.rsf_fit_figure(res.curves(), titles=["a", "b"])
    for i, tb in enumerate(tables):
        top, bottom = _axes(fig, f"fit-{i}"), _axes(fig, f"residual-{i}")
        (data,), (fit,), (resid,) = _by_gid(top, "data"), _by_gid(top, "fit"), _by_gid(bottom, "residual")
        np.testing.assert_array_equal(data.get_xdata(), tb.lp_disp)  # friction vs load-point displacement
        np.testing.assert_array_equal(data.get_ydata(), tb.mu)
        np.testing.assert_allclose(resid.get_ydata(), data.get_ydata() - fit.get_ydata(), atol=1e-15)
        assert np.std(resid.get_ydata()) < 1.5e-4 * 2  # the fit is at the data's noise (2e-4)
        assert top.get_ylabel() == "friction μ [–]" and bottom.get_xlabel() == "load-point displacement [µm]"


def test_overlay_of_a_record_with_its_own_model_aligns_it(stz_record):
    params, tb = stz_record
    later = tb.assign(time=tb.time + 7.3)  # the same record started 7.3 s later on the lab clock
    ov = overlay(later, params)
    assert ov.shift == pytest.approx(7.3, abs=0.021)  # within one sample
    assert len(ov.record_events) >= 5
    for column, value in ov.statistics["record"].items():
        assert ov.statistics["model"][column] == pytest.approx(value, rel=1e-2), column
    fig = plot.stz_fit_figure(ov.record, ov.model, ov.record_events, ov.model_events, ov.bands, ov.shift)
    ax = _axes(fig, "overlay")
    (rec_line,), (model_line,) = _by_gid(ax, "record"), _by_gid(ax, "model")
    np.testing.assert_array_equal(rec_line.get_ydata(), later.shear_stress)
    np.testing.assert_array_equal(model_line.get_xdata(), ov.model.time)
    assert ov.model.time.min() >= later.time.min() and ov.model.time.max() <= later.time.max()
    late = events.late(events.detect(later))
    for column in ("shear_stress_peak", "shear_stress_trough", "stress_drop", "recurrence"):
        panel = _axes(fig, column)
        (rec,), (mod,) = _by_gid(panel, "record"), _by_gid(panel, "model")
        np.testing.assert_allclose(rec.get_ydata(), late[column])
        assert len(mod.get_xdata()) == len(ov.model_events)
        (band,) = _by_gid(panel, "band")
        lo, hi = band.get_extents().y0, band.get_extents().y1  # display units: compare via data transform
        inv = panel.transData.inverted()
        lo, hi = inv.transform((0, lo))[1], inv.transform((0, hi))[1]
        v = late[column].to_numpy()
        assert lo == pytest.approx(v.mean() - v.std(ddof=1), rel=1e-6, abs=1e-9)
        assert hi == pytest.approx(v.mean() + v.std(ddof=1), rel=1e-6, abs=1e-9)
        assert "[" in panel.get_ylabel()


def _is_png(path):
    img = plt.imread(path)
    return path.read_bytes()[:8] == PNG_MAGIC and img.shape[0] > 100 and img.shape[1] > 100


def test_cli_events_plot(beads, tmp_path, capsys):
    rec, cat = beads
    csv = rec.to_csv(tmp_path / "beads.csv")
    fig = tmp_path / "events.png"
    assert main(["events", str(csv), "--normal-stress", "8", "--plot", str(fig)]) == 0
    assert _is_png(fig)
    assert main(["events", str(csv), "--plot", str(csv)]) == 2  # never over an input
    assert "same file as the input" in capsys.readouterr().err
    assert main(["events", str(csv), "--plot", str(tmp_path / "events.txt")]) == 2
    assert not (tmp_path / "events.txt").exists()
    grouped = tmp_path / "grouped.png"
    assert main(["events", "--group-by", "normal_stress", str(csv), str(csv), "--plot", str(grouped)]) == 2
    assert "--plot draws one record's events" in capsys.readouterr().err and not grouped.exists()


def test_cli_events_plot_of_a_stepped_record(tmp_path):
    stepped = synthetic.generate("stepped")
    csv = tmp_path / "stepped.csv"
    stepped.table.to_csv(csv, index=False)
    fig = tmp_path / "stepped.png"
    assert main(["events", str(csv), "--segment-by", "normal_stress", "--plot", str(fig)]) == 0
    assert _is_png(fig)


def test_cli_fit_rsf_plot(tmp_path, capsys):
    csv = tmp_path / "step.csv"
    rsf_record("slip", n=301).to_csv(csv, index=False)
    fig = tmp_path / "rsf.png"
    args = ["fit", "rsf", str(csv), "--law", "slip", "--stiffness", "2e-3", "--rows", "0:301"]
    assert main([*args, "--plot", str(fig)]) == 0 and _is_png(fig)
    failed = tmp_path / "failed.png"
    assert main([*args, "--max-nfev", "2", "--plot", str(failed)]) == 2  # no convergence: nothing written
    assert not failed.exists() and "did not converge" in capsys.readouterr().err


def test_cli_fit_stz_plot(stz_record, tmp_path):
    _, tb = stz_record
    csv = tmp_path / "stz.csv"
    tb.to_csv(csv, index=False)
    fig = tmp_path / "stz.png"
    assert (
        main(
            [
                "fit",
                "stz",
                str(csv),
                "--vary",
                "mu2",
                "--params",
                "paper-calibrated",
                "--max-nfev",
                "40",
                "--plot",
                str(fig),
            ]
        )
        == 0
    )
    assert _is_png(fig)


def test_overlay_of_a_model_that_slides_steadily_has_no_model_events(stz_record):
    _, tb = stz_record
    ov = overlay(tb, load_params("table1"))  # Table 1 as printed slides stably at 8 MPa (README)
    assert ov.shift == 0.0 and len(ov.model_events) == 0 and len(ov.record_events) >= 5
    assert all(np.isnan(v) for v in ov.statistics["model"].values())
    fig = plot.stz_fit_figure(ov.record, ov.model, ov.record_events, ov.model_events, ov.bands, ov.shift)
    (mod,) = _by_gid(_axes(fig, "recurrence"), "model")
    assert len(mod.get_xdata()) == 0


def test_a_narrow_histogram_labels_its_ticks_with_the_values_not_an_offset():
    """Recurrences within 1e-6 s of 2.7402 s: each tick label reads as a value near 2.7402
    (matplotlib's default offset would print "1e-6+2.7402" and ticks like "0.2")."""
    import pandas as pd

    values = 2.7402 + np.linspace(0.0, 1e-6, 12)
    fig, ax = plt.subplots()
    plot.event_histogram(pd.DataFrame({"recurrence": values}), "recurrence", ax=ax)
    fig.canvas.draw()
    assert ax.xaxis.get_offset_text().get_text() == ""
    labels = [t.get_text().replace("\u2212", "-") for t in ax.get_xticklabels() if t.get_text()]
    assert labels and all(abs(float(s) - 2.7402) < 1e-5 for s in labels), labels


def test_an_event_statistic_panel_labels_its_values_not_an_offset():
    """A model's recurrences equal to within 1e-6 s (the panels of ``fit stz --plot``): the
    value axis prints values near 2.7402, no offset label."""
    import pandas as pd

    model = pd.DataFrame({"recurrence": 2.7402 + np.linspace(0.0, 1e-6, 6)})
    fig, ax = plt.subplots()
    plot.event_statistic(model.iloc[:0], model, "recurrence", ax=ax)
    fig.canvas.draw()
    assert ax.yaxis.get_offset_text().get_text() == ""
    labels = [t.get_text().replace("\u2212", "-") for t in ax.get_yticklabels() if t.get_text()]
    assert labels and all(abs(float(s) - 2.7402) < 1e-5 for s in labels), labels


def test_an_event_statistic_panel_of_one_value_opens_its_axis():
    """A model's recurrences equal to 2e-10 of their size (22.91 s, a periodic run): the axis
    spans 1e-3 of the value (ticks a person reads, not 14-digit rounding errors); values that
    differ by 5e-9 of their size keep the axis matplotlib gives them (FLAT_AGREEMENT 1e-9)."""
    import pandas as pd

    for spread, opened in ((2e-10 * 22.91, True), (5e-9 * 22.91, False)):
        model = pd.DataFrame({"recurrence": 22.91 + np.linspace(0.0, spread, 5)})
        fig, ax = plt.subplots()
        plot.event_statistic(model.iloc[:0], model, "recurrence", ax=ax)
        lo, hi = ax.get_ylim()
        assert (hi - lo >= 0.999e-3 * 22.91) == opened, (spread, lo, hi)
        plt.close(fig)
