"""fitting.stz_waveform: the stacked cycle against an analytic record (known stick shape,
known onsets), and the residual count a record gives the waveform objective."""

import math

import numpy as np
import pandas as pd
import pytest

from stzlab import events
from stzlab.fitting import stz_waveform as W
from stzlab.fitting.stz_record import n_residuals, record_of

PERIOD, DROP, DT, P = 10.0, 0.6, 0.1, 8.0
TAU_C = 6.0  # time constant of the curved stick [s]


def stick(t_since):
    """Analytic stick: a saturating rise whose rate falls from DROP/TAU_C/(1-e^-P/TAU_C) at the
    slip to e^(-PERIOD/TAU_C) of it before the next slip; exactly DROP over one period."""
    return DROP * (1 - np.exp(-t_since / TAU_C)) / (1 - math.exp(-PERIOD / TAU_C))


def analytic_table(n_cycles=12, noise=0.0, seed=0):
    """A sawtooth record with the curved stick above, instantaneous slips every PERIOD s
    (the first at PERIOD - 3 s), sampled every DT s; lp_disp at 5 µm/s; normal stress P."""
    t = np.arange(0.0, n_cycles * PERIOD, DT)
    phase = np.mod(t - (PERIOD - 3.0), PERIOD)
    s = 3.0 + stick(phase) + np.random.default_rng(seed).normal(0, noise, t.size)
    return pd.DataFrame({"time": t, "shear_stress": s, "normal_stress": P, "lp_disp": 5.0 * t, "mu": s / P})


def test_the_stack_is_the_analytic_cycle_and_sees_the_stick_curvature():
    tb = analytic_table()
    cat = events.detect(tb)
    tau = W.cycle_grid(PERIOD, DT)
    st = W.stack(tb.time.to_numpy(), tb.shear_stress.to_numpy(), W.onsets(cat), tau)
    # the detector's onset is the last sample before the drop: time since the previous slip = PERIOD - phase jitter
    onset_phase = float(np.mod(W.onsets(cat)[0] - (PERIOD - 3.0), PERIOD))
    truth = 3.0 + stick(np.mod(tau + onset_phase, PERIOD))
    away = np.abs(np.mod(tau + onset_phase, PERIOD)) > 2 * DT  # interpolation across the drop smears one sample
    away &= np.abs(np.mod(tau + onset_phase, PERIOD) - PERIOD) > 2 * DT
    assert np.max(np.abs(st.mean - truth)[away]) < 1e-3
    c = W.stick_curvature(st)

    # analytic slopes of the mean over the two windows: d/dt stick = DROP/TAU_C e^{-t/TAU_C}/(1-e^{-P/TAU_C})
    def slope(lo, hi):
        a, b = lo * PERIOD, hi * PERIOD
        return (stick(np.array(b)) - stick(np.array(a))) / (b - a)

    ratio = slope(*W.EARLY_STICK) / slope(*W.LATE_STICK)
    assert c["ratio"] == pytest.approx(ratio, rel=0.05) and ratio > 1.5  # a curved stick, not a ramp


def test_a_straight_ramp_has_curvature_one():
    t = np.arange(0.0, 120.0, DT)
    phase = np.mod(t - 7.0, PERIOD)
    s = 3.0 + DROP * phase / PERIOD
    tb = pd.DataFrame({"time": t, "shear_stress": s, "normal_stress": P, "lp_disp": 5.0 * t})
    st = W.stack(t, s, W.onsets(events.detect(tb)), W.cycle_grid(PERIOD, DT))
    assert W.stick_curvature(st)["ratio"] == pytest.approx(1.0, abs=0.02)


def test_residual_count_is_the_grid_plus_the_statistics_and_the_stderr_is_the_scatter_over_sqrt_n():
    tb = analytic_table(noise=2e-3, seed=4)
    rec = record_of(tb, waveform=True)
    n_grid = min(W.GRID_POINTS, math.floor(rec.stats["recurrence"] / DT))
    assert len(rec.target.stack.tau) == n_grid
    assert n_residuals(rec) == n_grid + len(rec.stats) == n_grid + 5
    st = rec.target.stack
    assert np.allclose(rec.target.stderr, np.maximum(st.scatter, rec.sigma) / math.sqrt(st.n))
    assert st.n >= len(events.late(rec.catalogue)) - 2  # every whole late cycle is stacked
    assert n_residuals(record_of(tb)) == 5  # the statistics alone


def test_too_few_whole_cycles_to_stack_is_refused():
    from stzlab.errors import FitError

    tb = analytic_table(n_cycles=4)
    with pytest.raises(FitError, match="whole late cycles"):
        record_of(tb, waveform=True)


@pytest.mark.slow
def test_the_default_fit_recovers_the_identifiable_combinations_of_a_known_set():
    """Synthetic truth: the glass-beads-8mpa set at 8 MPa and 5.81 µm/s, 300 s at 10 Hz with
    2 kPa noise, fitted from Table 1 with the default set. The varied axes (mu1 - mu2, mu2,
    G0, log r0) come back within 3 standard errors of the truth (four axes: at 2 each, one in
    six such fits would fail by chance; mu2 came back at 2.1 with the cycles' own covariance), with tens of residuals per
    parameter, and the fit's record-side curvature is the record's."""
    from stzlab.fitting.stz import fit_stz
    from stzlab.fitting.stz_defaults import DEFAULT_VARY
    from stzlab.integrate import simulate
    from stzlab.loading import constant_rate
    from stzlab.model.presets import load_params

    truth = load_params("glass-beads-8mpa")
    tb = simulate(truth, constant_rate(velocity=5.81, normal_stress=8.0, duration=300.0), dt=0.1).table()
    tb["shear_stress"] += np.random.default_rng(3).normal(0.0, 2e-3, len(tb))
    fit = fit_stz(tb, load_params("table1"))
    doc = fit.to_json()
    assert list(fit.values) == list(DEFAULT_VARY) and doc["n_varied"] == 4
    assert doc["n_residuals"] >= 60 and doc["dof"] == doc["n_residuals"] - 4
    axes = fit.lmfit.params
    for axis, true in (
        ("mu_low", truth.mu1 - truth.mu2),
        ("mu2", truth.mu2),
        ("G0", truth.G0),
        ("log_r0", math.log(truth.r0)),
    ):
        err = axes[axis].stderr
        assert err is not None and abs(axes[axis].value - true) < 3 * err, (axis, axes[axis].value, true, err)
    assert not doc["model_rejected"] and doc["stderr_meaningful"], doc["redchi"]  # the truth is a model that fits
    c = doc["stick_curvature"]
    assert c["model"]["ratio"] == pytest.approx(c["record"]["ratio"], rel=0.05)


def test_the_cycle_grid_reaches_the_pre_failure_softening_before_the_onset():
    """docs/rsf.md §5: the stacked cycle is read from 15 % of the median recurrence before the
    onset (PRE_FRACTION; the end of the previous stick, where pre-failure softening shows) to
    85 % after it. For a 10 s recurrence the grid covers the last second before the onset
    (softening 0.1 recurrence long) and the stick to 8 s after it; a share of 0.015 would
    start 0.15 s before the onset, one of 1.5 end before it."""
    grid = W.cycle_grid(10.0, 0.01)
    assert grid[0] <= -1.0 and grid[-1] >= 8.0
    assert grid[-1] - grid[0] < 10.0  # one recurrence, not two cycles
