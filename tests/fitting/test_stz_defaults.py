"""`stzlab fit stz RECORD` from its defaults (issue 23): default parameters, the global stage,
the same detector on both sides, identifiability flags, refusals; on independent records
made by stzlab.testing.synthetic (not by the STZ model we fit)."""

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from stzlab import events
from stzlab.data import read
from stzlab.errors import FitError
from stzlab.fitting import stz, stz_search
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.params import STZParams, names
from stzlab.model.presets import load_params
from stzlab.model.ranges import table1_class
from stzlab.testing import synthetic

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
P655 = os.path.join(ROOT, "data", "p655", "p655intact100l")
SHAPE = synthetic.SHAPES["glass_beads_catalogued"]  # 8 MPa, 5.81 µm/s, the PSU record's catalogued statistics


def psu_csv(path, rec, junk_normal=True, thickness=False):
    """A record as a lab's pandas writes it: index column, Penn State names, mu from the
    applied stress, NormStress junk (1e-6..3e-3, not a stress) unless junk_normal=False."""
    tb = rec.table
    sn = tb["normal_stress"].to_numpy()
    if junk_normal:
        sn = 10 ** np.random.default_rng(3).uniform(-6, np.log10(3e-3), sn.size)
    frame = pd.DataFrame(
        {
            "LP_Disp": tb["lp_disp"],
            "Shr_stress": tb["shear_stress"],
            "NormStress": sn,
            "Time": tb["time"],
            "mu": tb["shear_stress"] / rec.shape.normal_stress,
        }
    )
    if thickness:
        frame["LayerThick"] = tb["layer_thickness"]
    frame.to_csv(path)
    return path


def truth_statistics(rec):
    """Late-event truth of a synthetic record (its own noise-free catalogue, not our detector):
    mean recurrence [s], Δμ, μ at the peak and the trough."""
    tr = rec.truth[rec.truth.kind == "large"].iloc[1:]
    p = rec.shape.normal_stress
    return {
        "recurrence": float(np.diff(rec.truth[rec.truth.kind == "large"].t_onset.to_numpy())[1:].mean()),
        "mu_drop": float(tr.stress_drop.mean() / p),
        "mu_peak": float(tr.shear_stress_peak.mean() / p),
        "mu_trough": float((tr.shear_stress_peak - tr.stress_drop).mean() / p),
    }


def reproduces(params, rec, loading_rate, p=None):
    """The acceptance of issue 23: the best set run at the record's loading reproduces the
    record's truth (Δμ 15 %, μ levels 0.02, recurrence 10 %, stick loading rate 25 %)."""
    p = p or rec.shape.normal_stress
    sim = simulate(params, constant_rate(velocity=rec.shape.velocity, normal_stress=p, duration=300.0), dt=0.1)
    st = stz.catalogue_statistics(events.detect(sim.table()))
    truth = truth_statistics(rec)
    assert st["mu_drop"] == pytest.approx(truth["mu_drop"], rel=0.15)
    assert abs(st["mu_peak"] - truth["mu_peak"]) < 0.02 and abs(st["mu_trough"] - truth["mu_trough"]) < 0.02
    assert st["recurrence"] == pytest.approx(truth["recurrence"], rel=0.10)
    assert st["loading_rate"] == pytest.approx(loading_rate, rel=0.25)


def changes_only_b_and_r0(params):
    """Table 1's B class and r0 changed, and eq (18)'s h1 (the layer's thickness scale, not in
    Table 1) when a thickness drop set it; r untouched."""
    table1 = STZParams()
    changed = [n for n in names() if getattr(params, n) != getattr(table1, n)]
    assert all(table1_class(n) == "B" or n in ("r0", "h1") for n in changed), changed
    assert params.r == table1.r


def test_default_parameters_are_table1_b_class_plus_r0():
    for stats in ({"mu_peak": 0.4}, {"mu_peak": 0.4, "thickness_drop": 12.0}):
        vary = stz_search.default_vary(stats)
        assert {"mu1", "r0"} <= set(vary) and "r" not in vary
        assert all(table1_class(n) == "B" or n == "r0" for n in vary), vary
    assert stz_search.default_vary({"thickness_drop": 12.0}) == stz_search.default_vary({})  # h1 takes it


def test_model_side_uses_the_lab_detector_on_the_model_table():
    """A record that is the model's own table, sampled as the model side samples it: the
    residual at the true parameters is zero. The model-native catalogue gives other peaks
    and troughs (exact crossings, not samples), so this fails if the two sides differ."""
    truth = load_params("paper-calibrated")
    tb = simulate(truth, constant_rate(velocity=5.81, normal_stress=8.0, duration=200.0), dt=0.1).table()
    record = stz.record_of(tb)
    r = stz.residual_of(stz.model_statistics(truth, record), record)
    model = stz.model_statistics(truth, record)
    native = events.late_statistics(
        events.native_catalogue(
            simulate(truth, constant_rate(velocity=5.81, normal_stress=8.0, duration=record.span), dt=0.1)
        )
    )
    # the native catalogue's exact extrema differ from the sampled ones by a sampling effect
    # (docs/architecture.md: one definition per value); the model side must show none of it
    assert abs(model["mu_peak"] - native["mu_peak"]) > 10 * abs(model["mu_peak"] - record.stats["mu_peak"])
    assert np.all(np.abs(r) < 0.3), dict(zip(sorted(record.stats), r))  # ... and the fit uses the record's


def test_junk_normal_stress_column_is_refused_with_the_fix(tmp_path):
    rec = synthetic.generate(dataclasses.replace(SHAPE, duration=60.0))
    tb = read(psu_csv(tmp_path / "junk.csv", rec))
    with pytest.raises(FitError, match="not the applied stress.*--normal-stress"):
        stz.fit_stz(tb)
    record = stz.record_of(tb, normal_stress=7.98)  # the applied stress given: the column is ignored
    assert record.p == 7.98 and record.velocity == pytest.approx(5.81, rel=1e-3)
    assert record.stats["mu_peak"] == pytest.approx(truth_statistics(rec)["mu_peak"], abs=0.01)


def test_records_without_stick_slip_exit_2_in_one_line(tmp_path):
    """The bundled p655 (velocity steps, 2 slip events): raw (no shear stress) and reduced."""
    reduced = tmp_path / "p655.parquet"
    env = dict(os.environ, PYTHONPATH=ROOT)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "stzlab",
            "reduce",
            P655,
            "--recipe",
            os.path.join(ROOT, "data", "p655", "p655_recipe.toml"),
            "--out",
            str(reduced),
        ],
        check=True,
        capture_output=True,
        env=env,
    )
    for path, what in ((P655, "missing required column"), (reduced, "slip event")):
        proc = subprocess.run(
            [sys.executable, "-m", "stzlab", "fit", "stz", str(path), "--out", str(tmp_path / "b.json")],
            capture_output=True,
            text=True,
            env=env,
        )
        assert proc.returncode == 2 and what in proc.stderr.splitlines()[-1], proc.stderr
        assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()[-1:]) == 1
        assert not (tmp_path / "b.json").exists()


def test_a_parameter_the_record_cannot_see_is_flagged():
    """chi4 enters only through G/p = G0 - G1 min(chi, chi4) (eq (7)); with chi4 = 0.235 the
    cycles' chi stays below it, so the record cannot constrain it (no derivative there)."""
    truth = load_params("paper-calibrated").replace(chi4=0.235)
    tb = simulate(truth, constant_rate(velocity=5.81, normal_stress=8.0, duration=120.0), dt=0.1).table()
    assert float(tb.chi.max()) < truth.chi4 - 0.02
    fit = stz.fit_stz(tb, truth.replace(mu2=truth.mu2 * 1.02), ["mu2", "chi4"], max_nfev=15)
    assert "chi4" in fit.details.unconstrained and "mu2" not in fit.details.unconstrained, fit.details.unconstrained
    assert fit.to_json()["unconstrained"] == fit.details.unconstrained
    assert "[[Not constrained by the record]]" in fit.report()


def test_short_fit_from_a_stick_slipping_start_meets_the_acceptance():
    """Fast end-to-end: a 150 s independent record (synthetic, 10 Hz, catalogued glass-bead
    statistics); the start is the shipped glass-beads-8mpa set with mu1 and mu2 moved 10 %.
    The statistics alone (the events objective): this kinematic shape is no STZ cycle, and the
    waveform objective trades its peak against its shape (issue 28)."""
    rec = synthetic.generate(dataclasses.replace(SHAPE, duration=150.0))
    start = load_params("glass-beads-8mpa")
    start = start.replace(mu1=start.mu1 * 1.1, mu2=start.mu2 * 0.9)
    fit = stz.fit_stz(rec.table, start, ["mu1", "mu2"], max_nfev=40, objective="events")  # issue 23's objective
    reproduces(fit.details.params, rec, loading_rate=float(events.detect(rec.table).loading_slope.iloc[1:].mean()))
    changes_only_b_and_r0(fit.details.params)


@pytest.mark.slow
def test_default_fit_on_a_10hz_pandas_csv_with_junk_normal_stress(tmp_path):
    rec = synthetic.generate(SHAPE)
    tb = read(psu_csv(tmp_path / "rec.csv", rec))
    fit = stz.fit_stz(tb, normal_stress=7.98)
    assert fit.success
    reproduces(
        fit.details.params, rec, loading_rate=float(events.detect(rec.table).loading_slope.iloc[1:].mean()), p=7.98
    )
    changes_only_b_and_r0(fit.details.params)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["1khz", "thickness"])
def test_default_cli_fit_on_independent_records(tmp_path, kind):
    """1 kHz: the catalogued glass-bead statistics; thickness: mu 0.50-0.55, Δμ 0.05, 10 s
    recurrence and a layer-thickness column (its drop sets eq (18)'s h1 after the fit)."""
    shape = (
        dataclasses.replace(SHAPE, rate_hz=1000.0, source_hz=None)
        if kind == "1khz"
        else dataclasses.replace(SHAPE, trough=4.0, drop=0.4, recurrence=10.0, seed=5)
    )
    rec = synthetic.generate(shape)
    path = psu_csv(tmp_path / "rec.csv", rec, junk_normal=False, thickness=kind == "thickness")
    out = tmp_path / "best.json"
    proc = subprocess.run(
        [sys.executable, "-m", "stzlab", "fit", "stz", str(path), "--out", str(out), "--json"],
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=ROOT),
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert list(doc["params"]) == list(stz_search.DEFAULT_VARY)
    assert ("derived" in doc) == (kind == "thickness")  # the thickness drop sets eq (18)'s h1
    params = load_params(str(out))
    reproduces(params, rec, loading_rate=float(events.detect(rec.table).loading_slope.iloc[1:].mean()))
    changes_only_b_and_r0(params)
    assert "unconstrained" in doc and doc["loading"]["normal_stress"] == pytest.approx(8.0, rel=0.01)
    if kind == "thickness":
        truth = rec.truth[rec.truth.kind == "large"].thickness_drop.iloc[1:].mean()
        assert doc["statistics"]["thickness_drop"]["model"] == pytest.approx(truth, rel=0.15)


@pytest.mark.slow
def test_emcee_posterior_agrees_with_the_least_squares_uncertainty():
    """For one well-constrained parameter the posterior is about Gaussian: its median lies
    within 2 standard errors of the least-squares value and its 16-84 % half-width is the
    standard error to within a factor 2."""
    pytest.importorskip("emcee")
    rec = synthetic.generate(dataclasses.replace(SHAPE, duration=150.0))
    fit = stz.fit_stz(rec.table, load_params("glass-beads-8mpa"), ["mu1"], max_nfev=200, emcee_steps=40)
    q, err = fit.details.posterior["mu1"], fit.stderr["mu1"]
    assert abs(q["median"] - fit.values["mu1"]) < 2 * err
    assert 0.5 < (q["q84"] - q["q16"]) / 2 / err < 2.0, (q, err)
    assert "[[Posterior]]" in fit.report() and fit.to_json()["posterior"]["mu1"] == q


def test_a_thickness_drop_sets_h1_in_closed_form_and_does_not_pull_the_dynamics():
    """eq (18): h = h0 + h1 chi, so the thickness drop is h1 times the compactivity drop. A
    record whose layer thins 1 µm per event (a thin layer, not the paper's 12 µm) must not pull
    mu, recurrence or loading rate: h1 takes it, and the model's drop then equals the record's."""
    truth = load_params("paper-calibrated")
    tb = simulate(truth, constant_rate(velocity=5.0, normal_stress=8.0, duration=200.0), dt=0.1).table()
    record = stz.record_of(tb)
    scale = 1.0 / record.stats["thickness_drop"]  # make the record's drop 1 µm
    thin = tb.assign(
        layer_thickness=tb.layer_thickness.iloc[0] + (tb.layer_thickness - tb.layer_thickness.iloc[0]) * scale
    )
    full = stz.record_of(thin)
    assert full.stats["thickness_drop"] == pytest.approx(1.0, rel=1e-6)
    best, derived, _ = stz.h1_of(truth, full, stz.model_statistics(truth, full))
    assert derived["h1"]["value"] == pytest.approx(truth.h1 * scale, rel=1e-3)  # the closed form is exact
    model = stz.model_statistics(best, full)
    assert model["thickness_drop"] == pytest.approx(1.0, rel=1e-3)
    assert model["recurrence"] == pytest.approx(stz.model_statistics(truth, full)["recurrence"], rel=1e-9)
    assert "thickness_drop" not in stz.without_thickness(full).stats
