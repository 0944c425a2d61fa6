"""fitting.stz_waveform's covariance of the mean cycle: calibrated against synthetic truth (the
chi-square of the true set against its own noisy record is about its degrees of freedom) and
against a known generating covariance (white noise, plus a strong low-rank signal)."""

import math

import numpy as np
import pytest

from stzlab.fitting import stz_objective, stz_waveform
from stzlab.fitting.stz_record import n_residuals, record_of, without_thickness
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params

NOISE_MPA = 2e-3
N_VARIED = 4  # the default varied set's size (stz_defaults.DEFAULT_VARY)


@pytest.fixture(scope="module")
def truth_and_clean_table():
    """The glass-beads-8mpa set at 8 MPa and 5.81 µm/s, 300 s at 10 Hz, by the project's simulate path."""
    truth = load_params("glass-beads-8mpa")
    load = constant_rate(velocity=5.81, normal_stress=8.0, duration=300.0)
    return truth, simulate(truth, load, dt=0.1).table()


def noisy_record(table, seed):
    tb = table.copy()
    tb["shear_stress"] += np.random.default_rng(seed).normal(0.0, NOISE_MPA, len(tb))
    tb["mu"] = tb["shear_stress"] / tb["normal_stress"]
    return without_thickness(record_of(tb[["time", "shear_stress", "normal_stress", "lp_disp", "mu"]], waveform=True))


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_the_true_set_scores_its_degrees_of_freedom_on_its_own_noisy_record(truth_and_clean_table, seed):
    """chi-square of the truth (no fit) within dof ± 3 sqrt(2 dof) (81 ± 38). With the noise
    added to the cycles' sample covariance a second time (the objective before) seeds 3 and 4
    scored 35 and 32, below the band; then 85-110, and 65-94 with the sampling-phase covariance
    and the interpolated-noise floor (stz_waveform)."""
    truth, table = truth_and_clean_table
    rec = noisy_record(table, seed)
    r = stz_objective.trial_residual(truth, rec)
    assert not stz_objective.is_failed(r) and len(r) == n_residuals(rec)
    dof = len(r) - N_VARIED
    band = (dof - 3 * math.sqrt(2 * dof), dof + 3 * math.sqrt(2 * dof))
    chi2 = stz_objective.chisqr(r)
    assert band[0] < chi2 < band[1], (chi2, band)
    k = len(rec.target.stack.tau)
    stats = r[k:]
    assert np.all(np.abs(stats) < 4), stats  # the statistics' errors are their real scatter, not 100 times it


def test_white_noise_cycles_give_the_noise_variance_on_every_grid_point():
    """29 cycles of 80 points of white noise (sample covariance of rank 28): the covariance is
    full rank and close to sigma^2 I, the generating covariance."""
    sigma = 0.01
    x = np.random.default_rng(0).normal(0.0, sigma, (29, 80))
    c = stz_waveform.cycle_covariance(x)
    w = np.linalg.eigvalsh(c)
    assert np.linalg.matrix_rank(np.cov(x, rowvar=False)) == 28 and w.min() > 0
    assert np.mean(np.diag(c)) == pytest.approx(sigma**2, rel=0.1)
    assert w.max() < 5 * sigma**2  # no noise component left above the Marchenko-Pastur edge (7.0 sigma^2)


def test_a_strong_timing_mode_is_kept_and_the_noise_bulk_is_not_inflated_by_it():
    """White noise plus one shape (unit vector u) of amplitude a >> sigma per cycle: the
    covariance keeps a^2 along u and sigma^2 across it."""
    rng = np.random.default_rng(1)
    sigma, a, m = 0.01, 0.2, 80
    u = np.sin(np.linspace(0, np.pi, m))
    u /= np.linalg.norm(u)
    x = rng.normal(0.0, sigma, (29, m)) + np.outer(rng.normal(0.0, a, 29), u)
    c = stz_waveform.cycle_covariance(x)
    along = float(u @ c @ u)
    assert along == pytest.approx(a**2, rel=0.5)  # a 29-sample variance: about 26 % scatter
    v = np.zeros(m)
    v[10], v[11] = 1 / math.sqrt(2), -1 / math.sqrt(2)
    v -= (v @ u) * u
    v /= np.linalg.norm(v)
    assert float(v @ c @ v) == pytest.approx(sigma**2, rel=0.3)


def test_cycles_without_scatter_give_a_positive_definite_covariance_at_the_noise_floor():
    """Identical cycles (a noise-free record): the bulk is the floor, 2/3 of the noise
    variance, and the Cholesky factor exists."""
    x = np.tile(np.sin(np.linspace(0, 3, 80)), (20, 1))
    c = stz_waveform.cycle_covariance(x, noise=1e-3)
    np.linalg.cholesky(c)
    assert np.allclose(np.linalg.eigvalsh(c), stz_waveform.NOISE_FLOOR * 1e-6)
